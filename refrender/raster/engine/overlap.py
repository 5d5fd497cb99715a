"""A draw's tile stage running while this thread prepares the next draw (speed only).

GL 4.3 §2.1 lets commands finish later than they are issued, so long as every effect is
as if each had finished before the next began; llvmpipe bins a whole frame's draws and
rasterizes them on its threads while the application goes on. refrender keeps that
freedom for one stage, behind ``with overlapped():`` (off by default):

- a draw's tile stage (coverage, fragment shading, the per-fragment operations: usually
  the longest stage) starts on the pool's threads (engine/threads.start_items) and the
  draw returns; this thread goes on with the next command, typically the next draw's
  vertex shading, primitive assembly, clipping, set-up and binning, which read only that
  draw's own inputs;
- the pending stage is finished (this thread takes part: Items.join) before anything that
  could see or change its pixels: the next draw's tile stage; a draw whose textures,
  attributes or uniforms share memory with the pending stage's attachments (before its
  vertex stage); a framebuffer clear or read-back, a texture upload; ``finish()``; and the
  end of the block;
- a draw with a pixel trace runs to its end before it returns (its records are its
  result).

At most one stage is pending and stages start in submission order, so each pixel sees
its fragments in primitive order and the bytes are those of running every draw to its
end before the next (the goldens and tests/raster/test_overlap.py compare). Inside the
block, the caller's own reads and writes of attachments and textures belong after
``finish()``. An error in a pending stage is raised by the call that finishes it. The
pending stage and the block belong to the calling thread: two threads drawing at once
(into different framebuffers: the raster API is not shared safely otherwise) each order
only their own draws.
"""

from __future__ import annotations

import threading
from contextlib import contextmanager

import numpy as np

from refrender.raster.engine.threads import start_items


class _State(threading.local):
    """Per calling thread (two threads drawing at once each order their own draws)."""
    pending = None       # the Items of the stage under way, or None
    writes: tuple = ()   # the arrays it writes (attachments)
    depth = 0            # how many overlapped() blocks are open


_state = _State()


@contextmanager
def overlapped():
    """Within the block, draws return once their tile stage has started (module docstring);
    leaving the outermost block finishes it (an inner one leaves it to the outer block)."""
    _state.depth += 1
    try:
        yield
    finally:
        _state.depth -= 1
        if _state.depth == 0:
            finish()


def pending() -> bool:
    """Whether a tile stage of this thread is under way."""
    return _state.pending is not None


def finish() -> None:
    """The pending tile stage, if any, to its end (glFinish)."""
    items, _state.pending, _state.writes = _state.pending, None, ()
    if items is not None:
        items.join()


def finish_if_sharing(arrays) -> None:
    """finish() when one of `arrays` may share memory with the pending stage's attachments."""
    if _state.pending is not None and any(np.may_share_memory(a, w) for a in arrays for w in _state.writes):
        finish()


def run_items(kernel, n_items: int, args: tuple, writes: tuple, wait: bool = False) -> None:
    """A tile stage, kernel(counters, n_items, *args) as engine/threads.parallel_items runs
    it, after the pending one; inside overlapped() (unless wait) it is left pending."""
    finish()
    items = start_items(kernel, n_items, *args)
    if _state.depth and not wait and items.futures:
        _state.pending, _state.writes = items, tuple(writes)
    else:   # on one thread nothing would run meanwhile: the tiles now, while their data is cached
        items.join()
