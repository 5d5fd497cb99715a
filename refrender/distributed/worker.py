"""What runs in a worker process besides the tasks themselves: who it is, its Scenes, warming.

- ``identity()``: the refrender version and source digest this process runs (and where
  numba's disk cache is), compared with the client's on connect and again by every task,
  so that a worker that joins later with other code is refused too (``check_identity``).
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


def identity() -> dict:
    """{"refrender", "source_digest", "numba_cache", "pipeline_threads", "pid"} of this process."""
    import numba

    import refrender
    from refrender import provenance

    return {"refrender": refrender.__version__, "source_digest": provenance.source_digest(),
            "numba_cache": os.environ.get("NUMBA_CACHE_DIR", ""), "pipeline_threads": numba.get_num_threads(),
            "pid": os.getpid()}


class WorkerMismatch(UserError):
    """A worker runs another refrender than the client (version or sources)."""


def mismatch(where: str, worker: dict, client: dict) -> str | None:
    """The message for a worker whose identity differs from the client's, else None."""
    if (worker["refrender"], worker["source_digest"]) == (client["refrender"], client["source_digest"]):
        return None
    return (f"worker {where} runs refrender {worker['refrender']} (source digest "
            f"{worker['source_digest'][:12]}), the client {client['refrender']} (source digest "
            f"{client['source_digest'][:12]}): install the same refrender on every worker "
            "(frames would not be byte-identical)")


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
