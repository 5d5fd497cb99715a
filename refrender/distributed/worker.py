"""What runs in a worker process besides the tasks themselves: who it is, its Scenes, warming.

- ``identity()``: the refrender version and source digest this process runs, and the
  versions of the libraries that make the bytes (numpy, numba, pillow, zlib), compared
  with the client's on connect and again by every task, so that a worker that joins later
  with other code is refused too (``check_identity``).
- ``cached_scene(config_text)``: one Scene per config (winSize included) in the process,
  the SCENES_KEPT most recently used: a worker builds a config's assets and static pass
  once, however many of its frames or items it renders.
- ``warm()``: load (or compile) the pipeline's numba kernels once per process, so that the
  first task does not pay for it; numba's disk cache (refrender.jitcache) is shared by the
  workers of one machine.
"""

from __future__ import annotations

import os
from collections import OrderedDict

from refrender.errors import UserError

SCENES_KEPT = 2  # Scenes per worker: a 4096 px G-buffer alone takes about 3 GB
_SCENES: OrderedDict = OrderedDict()  # config digest -> Scene
_WARMED = False


# What must be the same in every worker as in the client for byte-identical outputs: the code,
# the libraries that compute pixels, and the PNG encoder (workers encode frames).
SAME = ("refrender", "source_digest", "numpy", "numba", "pillow", "zlib")


def identity() -> dict:
    """SAME of this process, with where numba's disk cache is, the pipeline's threads and the pid."""
    import numba
    import numpy
    import PIL
    from PIL import features

    import refrender
    from refrender import provenance

    return {"refrender": refrender.__version__, "source_digest": provenance.source_digest(),
            "numpy": numpy.__version__, "numba": numba.__version__, "pillow": PIL.__version__,
            "zlib": features.version("zlib") or "", "numba_cache": os.environ.get("NUMBA_CACHE_DIR", ""),
            "pipeline_threads": numba.get_num_threads(), "pid": os.getpid()}


class WorkerMismatch(UserError):
    """A worker runs another refrender than the client (version, sources or libraries)."""


def _described(who: dict) -> str:
    return (f"refrender {who['refrender']} (source digest {who['source_digest'][:12]}, numpy {who['numpy']}, "
            f"numba {who['numba']}, pillow {who['pillow']}, zlib {who['zlib']})")


def mismatch(where: str, worker: dict, client: dict) -> str | None:
    """The message for a worker whose identity differs from the client's, else None."""
    if all(worker.get(k) == client.get(k) for k in SAME):
        return None
    differ = ", ".join(k for k in SAME if worker.get(k) != client.get(k))
    return (f"worker {where} runs {_described(worker)}, the client {_described(client)}: {differ} differ; "
            "install the same on every worker (outputs would not be byte-identical)")


def check_identity(client: dict) -> None:
    """WorkerMismatch unless this process runs the client's refrender (called by every task)."""
    problem = mismatch(_address(), identity(), client)
    if problem:
        raise WorkerMismatch(problem)


def _address() -> str:
    try:
        from distributed import get_worker

        return get_worker().address
    except (ImportError, ValueError):
        return f"process {os.getpid()}"


def cached_scene(config_text: str, digest: str):
    """The Scene for a config given as its canonical text, built on first use in this process."""
    from refrender.scene.config import parse_config
    from refrender.scene.render import Scene

    if digest in _SCENES:
        _SCENES.move_to_end(digest)
        return _SCENES[digest]
    cfg = parse_config(config_text, "<config sent by the client>")
    if cfg.digest() != digest:
        raise UserError(f"the config sent by the client parses to digest {cfg.digest()[:12]}, "
                        f"expected {digest[:12]}")
    while len(_SCENES) >= SCENES_KEPT:
        _SCENES.popitem(last=False)
    _SCENES[digest] = Scene(cfg)
    return _SCENES[digest]


def warm() -> dict:
    """Render one pixel of the default scene (the kernels load from numba's disk cache or are
    compiled into it), once per process; the process's identity."""
    global _WARMED
    if not _WARMED:
        from refrender.scene.config import load_config
        from refrender.scene.render import Scene

        Scene(load_config().replace(winSize=1)).render(frame=0)
        _WARMED = True
    return identity()
