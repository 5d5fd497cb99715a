"""Where numba's on-disk cache lives, so that a cached kernel is never stale.

numba's cache checks only the source file a function is defined in: a cached
function that calls one in another file keeps the old callee after that file
changes. refrender therefore points numba's cache (``NUMBA_CACHE_DIR``) at a
folder named after a hash of all of refrender's source files: any edit selects
a fresh, empty cache, and compiled code from one version is never mixed with
another's. The folder is ``$REFRENDER_CACHE_DIR/numba/<hash>`` (default
``~/.cache/refrender``). A ``NUMBA_CACHE_DIR`` set by the user is left alone.

This runs when ``refrender`` is imported, before any numba function of it is
defined.
"""

from __future__ import annotations

import hashlib
import os
from functools import lru_cache
from pathlib import Path

PACKAGE_ROOT = Path(__file__).resolve().parent


def base_dir() -> Path:
    root = os.environ.get("REFRENDER_CACHE_DIR")
    return Path(root) if root else Path.home() / ".cache" / "refrender"


@lru_cache(maxsize=None)
def package_digest() -> str:
    """sha256 of every .py file of the refrender package (paths and contents)."""
    h = hashlib.sha256()
    for path in sorted(PACKAGE_ROOT.rglob("*.py")):
        h.update(str(path.relative_to(PACKAGE_ROOT)).encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def configure() -> None:
    if os.environ.get("NUMBA_CACHE_DIR"):
        return
    folder = base_dir() / "numba" / package_digest()[:16]
    os.environ["NUMBA_CACHE_DIR"] = str(folder)
    import sys

    config = sys.modules.get("numba.core.config")
    if config is not None:  # numba was imported first: tell it too
        config.CACHE_DIR = str(folder)


def quiet_inliner_checks() -> None:
    """Silence numba's NumbaIRAssumptionWarning "variable ... is not in scope".

    It is "an internal pedantic check" (numba's words) that fires when numba inlines the
    texture functions' fixed-point path (inline="always") into a shader, about the scope
    bookkeeping of the inlined variables; it says nothing about the compiled code, whose
    results the conformance tests, the llvmpipe cross-checks and the golden images check.
    Left alone it printed some fifty warnings on a first `refrender render`. Only that
    message is filtered; every other numba warning still shows.
    """
    import warnings

    from numba.core.errors import NumbaIRAssumptionWarning

    warnings.filterwarnings("ignore", message=r".*is not in scope", category=NumbaIRAssumptionWarning)
