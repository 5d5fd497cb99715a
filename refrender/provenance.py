"""What an exported file needs to say so that anyone can reproduce it: refrender's version,
a digest of its sources, the full effective config and the render's parameters."""

from __future__ import annotations

import hashlib
import platform
from functools import lru_cache
from pathlib import Path

PACKAGE_ROOT = Path(__file__).resolve().parent
SOURCE_SUFFIXES = (".py", ".vert", ".geom", ".frag", ".glsl", ".cfg")


@lru_cache(maxsize=None)
def source_digest() -> str:
    """sha256 of every source file of the package (paths and contents): the Python code,
    the GLSL twins and the default config, everything an output depends on."""
    h = hashlib.sha256()
    for path in sorted(p for p in PACKAGE_ROOT.rglob("*") if p.suffix in SOURCE_SUFFIXES):
        h.update(str(path.relative_to(PACKAGE_ROOT).as_posix()).encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def config_dict(cfg) -> dict:
    """Every keyword of the effective config with its value (JSON-able)."""
    return {k: (list(v) if isinstance(v, tuple) else v) for k, v in cfg.items()}


def provenance(cfg=None, **params) -> dict:
    """{"refrender", "source_digest", "python", "numpy", "numba", "config", "config_digest",
    **params}: params name the render (size, frame, yaw, pitch, ...)."""
    import numba
    import numpy

    from refrender import __version__

    out = {"refrender": __version__, "source_digest": source_digest(), "python": platform.python_version(),
           "numpy": numpy.__version__, "numba": numba.__version__}
    if cfg is not None:
        out["config"] = config_dict(cfg)
        out["config_digest"] = cfg.digest()
    out.update(params)
    return out
