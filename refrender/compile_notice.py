"""A word on stderr while numba compiles the pipeline, and never on a warm run.

A fresh machine has an empty kernel cache, and the first command compiles for under a
minute to two on two cores (docs/performance.md, "Current figures") before its first
pixel; after an edit of refrender's compiled sources it compiles what depends on the
edited files (refrender/jitcache.py), seconds for one program's shaders. numba announces each
compilation that the disk cache could not serve ("numba:compile" events fire only on
a cache miss), so listening to them tells exactly when to speak: at the first miss,
one line

    compiling the pipeline (cached for later runs): 0/9 programs, 0 functions, 0 s

and the line again each time a program's tile kernel (the last and largest of its
kernels) is compiled, and otherwise every ``UPDATE_S`` seconds while functions go on
compiling: the count of functions is every compile the command causes, its helpers'
included, and the seconds run from the first. The programs counted are those the
command may compile less the tile kernels the cache holds already; where that leaves
none (the tile kernels are cached and only other functions are not: a cache that an
earlier, interrupted run filled in part), the line gives the functions and seconds only. A warm run loads everything from
the cache, no event fires, and nothing is printed. Each helper of the compile pool
(refrender/precompile.py) reports each function and program it compiles, and
``function_compiled_elsewhere`` / ``program_compiled_elsewhere`` add them to the count.
"""

from __future__ import annotations

import sys
import threading
import time
from contextlib import contextmanager

MESSAGE = "compiling the pipeline (cached for later runs)"   # also after an edit of the compiled sources
TILE_KERNEL = "shade_tiles_"   # engine/specialize.bind names a program's tile kernel module so


def is_tile_kernel(dispatcher) -> bool:
    """Whether a numba dispatcher is a program's tile kernel (its last and largest kernel)."""
    py = getattr(dispatcher, "py_func", None)
    module = getattr(py, "__module__", "") or ""
    return module.rsplit(".", 1)[-1].startswith(TILE_KERNEL)


UPDATE_S = 10.0   # between two lines while compiling goes on without a program finished


def cached_tile_kernels() -> int:
    """How many tile kernels of the current sources numba's cache folder holds (an index
    file per kernel). The folder holds the units of several versions (refrender/jitcache.py),
    so a tile kernel counts only where every unit its generated module binds is current
    (jitcache.cached_kernels): after an edit of one program's shaders, that program is not
    counted as cached. The modules are generated under the cache folder
    (refrender/raster/engine/specialize.py), so this does not depend on where refrender is
    installed."""
    from refrender.jitcache import cached_kernels

    return cached_kernels(TILE_KERNEL)


class _Counter:
    """Counts the functions and programs compiled and speaks (the listener below feeds it
    numba's events; the compile pool's reader threads, the *_compiled_elsewhere calls).
    ``programs`` is what the command may compile (a count, or a function that gives it, called
    at the first compile); those already in the cache then are taken off (numba loads them
    without a compile event)."""

    def __init__(self, programs: int, stream, clock=time.monotonic):
        self.programs, self.stream, self.clock = programs, stream, clock
        self.done = self.functions = 0
        self.spoken, self.started_at, self.said_at = False, 0.0, 0.0
        self._lock = threading.Lock()

    def started(self):
        with self._lock:
            if not self.spoken:
                # The cache is read at the first compile only (a warm run pays nothing). That
                # comes before the compile helper saves a tile kernel, since the helper reports
                # every function it compiles and a kernel's callees compile (and are reported)
                # before it; only a kernel whose callees were all cached could be saved (numba
                # saves after the event) before this read, which would then count it as cached:
                # a program count off by one, nothing else.
                self.spoken = True
                programs = self.programs() if callable(self.programs) else self.programs
                self.programs = max(programs - cached_tile_kernels(), 0)
                self.started_at = self.clock()
                self._say()

    def ended(self, dispatcher):
        self.function_compiled(program=is_tile_kernel(dispatcher))

    def function_compiled(self, program: bool = False):
        self.started()
        with self._lock:
            self.functions += 1
            if program and self.done < self.programs:
                self.done += 1
                self._say()
            elif self.clock() - self.said_at >= UPDATE_S:
                self._say()

    def _say(self):
        now = self.clock()
        self.said_at = now
        tty = getattr(self.stream, "isatty", lambda: False)()
        clear = "\r\x1b[2K" if tty else ""      # a progress bar may be drawn on this line
        programs = f"{self.done}/{self.programs} programs, " if self.programs else ""
        functions = f"{self.functions} function{'' if self.functions == 1 else 's'}"
        self.stream.write(f"{clear}{MESSAGE}: {programs}{functions}, {now - self.started_at:.0f} s\n")
        self.stream.flush()


@contextmanager
def compile_notice(programs=0, enabled: bool = True, stream=None, clock=time.monotonic):
    """Within the block, say on ``stream`` (stderr) when numba compiles, with a count out of
    ``programs`` (an int, or a function giving it at the first compile: the CLI's counts the
    scene's programs, refrender.scene.shaders.programs, which this layer may not import) less those cached,
    the functions compiled and the seconds since the first (``clock``: display only)."""
    if not enabled:
        yield None
        return
    from numba.core import event

    counter = _Counter(programs, stream or sys.stderr, clock)

    class Listener(event.Listener):
        def on_start(self, ev):
            counter.started()

        def on_end(self, ev):
            counter.ended(ev.data["dispatcher"])

    global _active
    listener = Listener()
    event.register("numba:compile", listener)
    _active = counter
    try:
        yield counter
    finally:
        _active = None
        event.unregister("numba:compile", listener)


_active: _Counter | None = None


def program_compiled_elsewhere() -> None:
    """Count one program (its tile kernel, a function too) compiled by another process for
    this command (refrender/precompile.py)."""
    counter = _active
    if counter is not None:
        counter.function_compiled(program=True)


def function_compiled_elsewhere() -> None:
    """Count one function other than a tile kernel compiled by another process for this command."""
    counter = _active
    if counter is not None:
        counter.function_compiled()
