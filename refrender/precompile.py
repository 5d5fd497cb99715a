"""On a cold kernel cache, a second process compiles half of the scene's programs.

numba compiles one function at a time in a process (its compiler holds a global lock), so
without a helper the first render on a fresh machine compiles on one core before its
first pixel, for longer than with one (docs/performance.md, "Current figures"). When the cache holds fewer tile kernels
than the scene has programs and the process may use two cores or more, ``refrender
render`` and ``refrender animate`` start a helper, ``python -m refrender.precompile``,
with the scene's config and camera on its stdin, and share the work:

- the command starts the helper as soon as it has the config (before check_scene, whose
  generators it compiles meanwhile), builds the assets and renders the static pass
  (programs sea, sand, rock), then draws the seaweed once over a throwaway framebuffer
  (program seaweed);
- the helper draws, at frame 0, the final pass and then the bubbles and the rays, from the
  command's camera and from six views along the axes, into throwaway framebuffers over a
  G-buffer of zeros (programs final, bubble, ray). It generates no texture: it samples
  1-texel stand-ins of the same formats and parameters (``stand_in_textures``), which
  give the kernels the same types, so it does not compile the asset generators the
  command compiles at the same time;
- both save what they compile into numba's disk cache (locked against exactly this:
  refrender/jitcache.py), and the command waits for the helper before its own final pass,
  whose kernels it then loads from the cache.

Nothing the command writes depends on the helper: the machine code is the same whichever
process compiles it, a kernel the helper did not reach (a program none of its views shows)
is compiled by the command when it first needs it, and a helper that cannot start, fails
or runs past ``HELPER_TIMEOUT_S`` is stopped and ignored. The helper prints one line per
function and per program it compiles, which the command's compile notice counts
(refrender/compile_notice.py), and it exits when the command does. ``REFRENDER_COMPILE_HELPER=0`` turns it off.
"""

from __future__ import annotations

import os
import pickle
import subprocess
import sys
import threading
from contextlib import contextmanager

from refrender.compile_notice import SCENE_PROGRAMS, cached_tile_kernels

HELPER_TIMEOUT_S = 600.0      # far beyond a cold compile (a minute or two); a stuck helper is stopped
HELPER_SIZE = 64              # the helper's framebuffers, pixels (big enough to cover bubbles)
DONE = "compiled"             # the helper's line for each program compiled (its tile kernel)
FUNCTION = "function"         # and for each other function compiled


def _cores() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def wanted() -> bool:
    """Whether a command that renders whole frames should start the helper now."""
    return (os.environ.get("REFRENDER_COMPILE_HELPER", "1") != "0" and _cores() >= 2
            and cached_tile_kernels() < SCENE_PROGRAMS)


class Helper:
    """The helper process, from the command's side."""

    def __init__(self, cfg, yaw: float, pitch: float):
        self.proc = subprocess.Popen([sys.executable, "-m", "refrender.precompile"], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
        self.reader = threading.Thread(target=self._read, daemon=True)
        self.reader.start()
        try:
            self.proc.stdin.write(pickle.dumps((cfg, float(yaw), float(pitch))).hex())
            self.proc.stdin.close()
        except OSError:    # the helper died at once: the command compiles everything itself
            pass

    def _read(self):
        from refrender.compile_notice import function_compiled_elsewhere, program_compiled_elsewhere

        for line in self.proc.stdout:
            if line.strip() == DONE:
                program_compiled_elsewhere()
            elif line.strip() == FUNCTION:
                function_compiled_elsewhere()

    def own_share(self, scene, gbuffer, yaw: float, pitch: float) -> None:
        """The command's part after its static pass: the seaweed program, drawn once over a
        throwaway framebuffer of the final pass's format."""
        from refrender import raster as gl
        from refrender.scene.frame import passes

        fb = gl.Framebuffer(gbuffer.size, gbuffer.size, colors=[gl.RGBA8], depth=None)
        passes.animated_pass(scene, fb, gbuffer, 0, yaw, pitch, objects=("seaweed",))

    def wait(self) -> None:
        """Until the helper has finished (its kernels are then in the cache)."""
        try:
            self.proc.wait(timeout=HELPER_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            self.close()
        self.reader.join()

    def close(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()


class _NoHelper:
    def own_share(self, scene, gbuffer, yaw, pitch):
        pass

    def wait(self):
        pass


@contextmanager
def compile_helper(cfg, yaw: float = 0.0, pitch: float = 0.0, start: bool = True):
    """``with compile_helper(cfg, yaw, pitch) as helper:`` build the scene and its G-buffer,
    then ``helper.own_share(scene, gbuffer, yaw, pitch)`` and ``helper.wait()`` before the
    first final pass. Without a helper (start=False, a warm cache, one core,
    REFRENDER_COMPILE_HELPER=0) both do nothing. Enter it as early as the config is known:
    the helper's work is the longer of the two."""
    helper = _NoHelper()
    if start and wanted():
        try:
            helper = Helper(cfg, yaw, pitch)
        except OSError:   # no interpreter to start (an embedded Python): compile in this process
            pass
    try:
        yield helper
    finally:
        if isinstance(helper, Helper):
            helper.close()


# --- the helper process ----------------------------------------------------------------------

AXIS_VIEWS = ((0.0, 0.0), (90.0, 0.0), (180.0, 0.0), (-90.0, 0.0), (0.0, 90.0), (0.0, -90.0))


def _exit_with_parent() -> None:
    parent = os.getppid()

    def watch():
        import time

        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(0)

    threading.Thread(target=watch, daemon=True).start()


def _report_programs() -> None:
    from numba.core import event

    from refrender.compile_notice import is_tile_kernel

    class Listener(event.Listener):
        def on_start(self, ev):
            pass

        def on_end(self, ev):
            print(DONE if is_tile_kernel(ev.data["dispatcher"]) else FUNCTION, flush=True)

    event.register("numba:compile", Listener())


def main() -> int:
    cfg, yaw, pitch = pickle.loads(bytes.fromhex(sys.stdin.read()))
    _exit_with_parent()
    _report_programs()
    from refrender import raster as gl
    from refrender.scene.frame import passes
    from refrender.scene.generate import assets as A
    from refrender.scene.render import Scene

    # Stand-in textures: the command generates the real ones (and compiles the generators);
    # the kernels only need their types. The buffers these draws read are the real ones
    # (numpy, milliseconds), so the bubbles and rays land where they are and reach the tiles.
    buffers = {"full_screen_quad": A.FULL_SCREEN_QUAD, **A.particle_buffers(cfg)}
    scene = Scene(cfg, A.Assets(config=cfg, textures=A.stand_in_textures(cfg), buffers=buffers))
    gbuffer = passes.GBuffer(HELPER_SIZE)
    fb, _ = passes.final_pass(scene, gbuffer, 0, yaw, pitch, HELPER_SIZE)
    for view_yaw, view_pitch in ((yaw, pitch), *AXIS_VIEWS):
        fb = gl.Framebuffer(HELPER_SIZE, HELPER_SIZE, colors=[gl.RGBA8], depth=None)
        passes.animated_pass(scene, fb, gbuffer, 0, view_yaw, view_pitch, objects=("bubbles", "rays"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
