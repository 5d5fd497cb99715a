"""A word on stderr while numba compiles the pipeline, and never on a warm run.

A fresh machine (or a new refrender version: refrender/jitcache.py) has an empty
kernel cache, and the first command spends a minute or more in numba before its
first pixel. numba announces each compilation that the disk cache could not
serve ("numba:compile" events fire only on a cache miss), so listening to them
tells exactly when to speak: at the first miss, one line

    compiling the pipeline (first run only, cached afterwards): 0/7 programs

and the count again each time a program's tile kernel (the last and largest of
its kernels) is compiled. A warm run loads everything from the cache, no event
fires, and nothing is printed. Programs compiled by the compile helper's process
(refrender/precompile.py) are counted too: it reports each one, and
``program_compiled_elsewhere`` adds it to the count.
"""

from __future__ import annotations

import sys
import threading
from contextlib import contextmanager

MESSAGE = "compiling the pipeline (first run only, cached afterwards)"
SCENE_PROGRAMS = 7  # the scene's programs (refrender.scene.shaders.programs; tests/test_compile_notice.py checks)
TILE_KERNEL = "shade_tiles_"   # engine/specialize.bind names a program's tile kernel module so


def is_tile_kernel(dispatcher) -> bool:
    """Whether a numba dispatcher is a program's tile kernel (its last and largest kernel)."""
    py = getattr(dispatcher, "py_func", None)
    module = getattr(py, "__module__", "") or ""
    return module.rsplit(".", 1)[-1].startswith(TILE_KERNEL)


class _Counter:
    """Counts the programs compiled and speaks (the listener below feeds it numba's events;
    the compile helper's reader thread, program_compiled_elsewhere)."""

    def __init__(self, programs: int, stream):
        self.programs, self.stream = programs, stream
        self.done, self.spoken = 0, False
        self._lock = threading.Lock()

    def started(self):
        with self._lock:
            if not self.spoken:
                self.spoken = True
                self._say()

    def ended(self, dispatcher):
        if is_tile_kernel(dispatcher):
            self.program_compiled()

    def program_compiled(self):
        self.started()
        with self._lock:
            if self.done < self.programs:
                self.done += 1
                self._say()

    def _say(self):
        tty = getattr(self.stream, "isatty", lambda: False)()
        clear = "\r\x1b[2K" if tty else ""      # a progress bar may be drawn on this line
        self.stream.write(f"{clear}{MESSAGE}: {self.done}/{self.programs} programs\n")
        self.stream.flush()


@contextmanager
def compile_notice(programs: int = SCENE_PROGRAMS, enabled: bool = True, stream=None):
    """Within the block, say on ``stream`` (stderr) when numba compiles, with a count out of
    ``programs`` (the scene has seven: refrender.scene.shaders.programs)."""
    if not enabled:
        yield None
        return
    from numba.core import event

    counter = _Counter(programs, stream or sys.stderr)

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
    """Count one program compiled by another process for this command (refrender/precompile.py)."""
    counter = _active
    if counter is not None:
        counter.program_compiled()
