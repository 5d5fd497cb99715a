"""On a cold kernel cache, a pool of processes compiles the scene's programs side by side.

numba compiles one function at a time in a process (its compiler holds a global lock), so
without help the first render on a fresh machine compiles on one core before its first
pixel (docs/performance.md, "Warming the cache"). When the cache holds fewer tile kernels
than the scene has programs and the process may use two cores or more, ``refrender
render`` and ``refrender animate`` start a **compile pool**: up to (usable cores - 1)
helpers, each ``python -m refrender.precompile`` with the scene's config, the camera and
its share of the programs on its stdin, beside the command itself. ``refrender warm``
(refrender/commands/warm.py) starts the same pool with ``--jobs`` processes.

The shares (``partition``): the nine programs of refrender.scene.shaders.programs
(``PROGRAMS``) go longest first, each to the process where it would finish earliest, by
what each adds to a process's cold compile (``COMPILE_S``, measured; every process also
pays ``SHARED_S`` once, the stages all programs call); the command starts with the asset
generators' time (``GENERATORS_S``: it builds the real assets, and only it compiles the
generators). On two cores the helper gets final, ray, sand and sea and the command the
generators, seaweed, bubble, fish, snow and rock (tests/test_precompile.py checks it is no
worse balanced than the single helper's fixed final, bubble and ray); on ten or more
every program has a process of its own. The partition depends on the process count
only, never on timing, so two runs share alike.

- the command starts the pool as soon as it has the config (before check_scene, whose
  generators it compiles meanwhile), builds the assets, then draws its own share once
  over throwaway framebuffers of ``HELPER_SIZE`` (``Pool.own_share``), and waits for the
  helpers before its first real pass, whose kernels it then loads from the cache;
- a helper draws its share with stand-in assets (``stand_in_assets``: 1-texel textures and
  small meshes of the real formats and dtypes, which give the kernels the real types, so
  it does not compile the asset generators): the static programs into a throwaway
  G-buffer, the final pass over a G-buffer of zeros, the animated programs from the
  command's camera and six views along the axes (``draw_program``);
- every process saves what it compiles into numba's disk cache (locked against exactly
  this: refrender/jitcache.py).

Nothing the command writes depends on the pool: the machine code is the same whichever
process compiles it, a kernel a helper did not reach (a program none of its views shows)
is compiled by the command when it first needs it, and a helper that cannot start, fails
or runs past ``HELPER_TIMEOUT_S`` is stopped and ignored (the command compiles what it
missed). Each helper prints one line per function and per program it compiles, which
the command's compile notice counts (refrender/compile_notice.py), and it exits when the
command does. ``REFRENDER_COMPILE_HELPER=0`` turns the pool off (one process).
"""

from __future__ import annotations

import os
import pickle
import subprocess
import sys
import threading
import time
from contextlib import contextmanager

from refrender.compile_notice import cached_tile_kernels

HELPER_TIMEOUT_S = 600.0      # far beyond a cold compile (a minute or two); a stuck helper is stopped
HELPER_SIZE = 64              # the throwaway framebuffers, pixels (big enough to cover bubbles)
DONE = "compiled"             # a helper's line for each program compiled (its tile kernel)
FUNCTION = "function"         # and for each other function compiled

# The scene's programs and what each adds to a process's cold compile, in seconds: PROGRAMS
# and COMPILE_S are read from refrender.scene.shaders.programs (each program's compile_s,
# measured there with tools/bench_cold_start.py --programs) when first used (module
# __getattr__, compile_costs), so the pool's start pays that import (0.18 s) and a new program
# is one row there. SHARED_S is what every process compiles once, with its first program (the
# vertex stage, clipping, set-up, samplers, GLSL built-ins): sea's 20.9 s in the same run
# less sea's own part. GENERATORS_S: check_scene and build_assets at the default config,
# alone in a fresh process (7.0 s), which only the command compiles.
SHARED_S = 16.6
GENERATORS_S = 7.0


def compile_costs() -> dict:
    """COMPILE_S: program name -> its compile_s, in the scene's program order."""
    from refrender.scene.shaders.programs import SCENE_PROGRAMS

    return {name: p.compile_s for name, p in SCENE_PROGRAMS.items()}


def __getattr__(name: str):
    """PROGRAMS (the scene's program names, in its order) and COMPILE_S, read when first used."""
    if name == "PROGRAMS":
        return tuple(compile_costs())
    if name == "COMPILE_S":
        return compile_costs()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _cores() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def usable_cores() -> int:
    """The cores this process may run on (its affinity: ``taskset -c 0,1`` gives 2)."""
    return max(1, _cores())


def enabled() -> bool:
    return os.environ.get("REFRENDER_COMPILE_HELPER", "1") != "0"


def wanted() -> bool:
    """Whether a command that renders whole frames should start the pool now."""
    return enabled() and _cores() >= 2 and cached_tile_kernels() < len(compile_costs())


def partition(costs: dict, processes: int, pinned: float = 0.0, setup: float = 0.0) -> list[tuple[str, ...]]:
    """Split the jobs of ``costs`` (name -> seconds) over ``processes`` processes, the
    command first (it starts with ``pinned`` seconds of its own): longest first, each to the
    process where it would finish earliest (the lowest index on a tie; equal costs go in
    name order). A process pays ``setup`` once, with its first job (the functions every
    program calls, which each process compiles for itself). Deterministic: the same
    arguments give the same shares. Returns one tuple of names per process, in the order it
    compiles them (longest first); a process may get none."""
    if processes < 1:
        raise ValueError(f"processes={processes}: expected at least 1")
    loads = [float(pinned)] + [0.0] * (processes - 1)
    shares: list[list[str]] = [[] for _ in range(processes)]
    for name in sorted(costs, key=lambda n: (-costs[n], n)):
        def finish(i):
            return loads[i] + (0.0 if shares[i] else setup) + costs[name]

        k = min(range(processes), key=lambda i: (finish(i), i))
        loads[k] = finish(k)
        shares[k].append(name)
    return [tuple(s) for s in shares]


def shares(processes: int) -> list[tuple[str, ...]]:
    """The pool's shares for ``processes`` processes (the command's first): the programs by
    COMPILE_S, each process paying SHARED_S once, the command starting with GENERATORS_S.
    More processes than programs + 1 would get nothing: the pool is never larger."""
    costs = compile_costs()
    return partition(costs, max(1, min(processes, len(costs) + 1)), pinned=GENERATORS_S, setup=SHARED_S)


class Helper:
    """One helper process, from the command's side."""

    def __init__(self, cfg, yaw: float, pitch: float, programs):
        self.programs = tuple(programs)
        self.proc = subprocess.Popen([sys.executable, "-m", "refrender.precompile"], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
        self.reader = threading.Thread(target=self._read, daemon=True)
        self.reader.start()
        try:
            self.proc.stdin.write(pickle.dumps((cfg, float(yaw), float(pitch), self.programs)).hex())
            self.proc.stdin.close()
        except OSError:    # the helper died at once: the command compiles its share itself
            pass

    def _read(self):
        from refrender.compile_notice import function_compiled_elsewhere, program_compiled_elsewhere

        for line in self.proc.stdout:
            if line.strip() == DONE:
                program_compiled_elsewhere()
            elif line.strip() == FUNCTION:
                function_compiled_elsewhere()

    def wait(self, deadline: float) -> None:
        """Until the helper has finished (its kernels are then in the cache), or until
        ``deadline`` (time.monotonic), when it is stopped."""
        try:
            self.proc.wait(timeout=max(0.0, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            self.close()
        self.reader.join()

    def close(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()


class Pool:
    """The command's side of the pool: its own share and its helpers."""

    def __init__(self, cfg, yaw: float, pitch: float, processes: int):
        self.yaw, self.pitch = float(yaw), float(pitch)
        own, *theirs = shares(processes)
        self.own, self.helpers = own, []
        for share in theirs:
            if not share:
                continue
            try:
                self.helpers.append(Helper(cfg, yaw, pitch, share))
            except OSError:   # no interpreter to start (an embedded Python): the command compiles it
                break

    def own_share(self, scene) -> None:
        """Draw the command's share of the programs over throwaway framebuffers of
        HELPER_SIZE, with the command's scene (its real assets) and camera."""
        for name in self.own:
            draw_program(scene, name, self.yaw, self.pitch)

    def wait(self) -> None:
        """Until every helper has finished or been stopped (HELPER_TIMEOUT_S from now)."""
        deadline = time.monotonic() + HELPER_TIMEOUT_S
        for helper in self.helpers:
            helper.wait(deadline)

    def close(self) -> None:
        for helper in self.helpers:
            helper.close()


class _NoPool:
    own, helpers = (), []

    def own_share(self, scene):
        pass

    def wait(self):
        pass

    def close(self):
        pass


@contextmanager
def compile_pool(cfg, yaw: float = 0.0, pitch: float = 0.0, start: bool = True, processes: int | None = None):
    """``with compile_pool(cfg, yaw, pitch) as pool:`` build the scene, then
    ``pool.own_share(scene)`` and ``pool.wait()`` before the first pass. Without a pool
    (start=False, a warm cache, one core, REFRENDER_COMPILE_HELPER=0) both do nothing.
    ``processes``: the pool's size, the command included (default: the usable cores; for
    ``refrender warm``, which starts it whatever the cache holds, its --jobs). Enter it as
    early as the config is known."""
    pool = _NoPool()
    if start and (wanted() if processes is None else enabled()):
        count = usable_cores() if processes is None else processes
        if count >= 2:
            pool = Pool(cfg, yaw, pitch, count)
    try:
        yield pool
    finally:
        pool.close()


# --- what each process draws -------------------------------------------------------------------

AXIS_VIEWS = ((0.0, 0.0), (90.0, 0.0), (180.0, 0.0), (-90.0, 0.0), (0.0, 90.0), (0.0, -90.0))


def stand_in_scene(cfg):
    """The scene over stand-in assets (refrender.scene.generate.assets.stand_in_assets)."""
    from refrender.scene.generate.assets import stand_in_assets
    from refrender.scene.render import Scene

    return Scene(cfg, stand_in_assets(cfg))


def draw_program(scene, name: str, yaw: float = 0.0, pitch: float = 0.0, size: int = HELPER_SIZE) -> None:
    """Draw the draws of one program of the scene over throwaway framebuffers of ``size``, as
    the passes draw them (the same calls, so the same kernels): a static program into a
    G-buffer of its own, the final pass over a G-buffer of zeros, an animated program over
    one from the camera (yaw, pitch) and from six views along the axes (so that bubbles and
    rays reach the tiles wherever they are)."""
    from refrender import raster as gl
    from refrender.scene.frame import passes

    (draw,) = [d for d in passes.DRAWS if d.program == name]
    scene = _with_object_on(scene, draw)
    if draw.pass_name == "static":
        passes.gbuffer_pass(scene, size, objects=(draw.object,))
    elif draw.pass_name == "final":
        passes.final_pass(scene, passes.GBuffer(size), 0, yaw, pitch, size)
    else:
        gbuffer = passes.GBuffer(size)
        for view_yaw, view_pitch in ((yaw, pitch), *AXIS_VIEWS):
            fb = gl.Framebuffer(size, size, colors=[gl.RGBA8], depth=None)
            passes.animated_pass(scene, fb, gbuffer, 0, view_yaw, view_pitch, objects=(draw.object,))


STAND_IN_OBJECTS = 64   # flakes or fish drawn to compile the program of an object its config turns off


def _with_object_on(scene, draw):
    """``scene``, or, where the draw's object is off in its config (its row's ``enabled_by``
    keyword is 0: marine snow and fish by default), a view of it with STAND_IN_OBJECTS of them, so
    that its program compiles as every other does (a kernel is cached whatever the config,
    and a cache missing one would start the pool at every run)."""
    import copy
    import dataclasses

    from refrender.scene.frame.animation import Animation
    from refrender.scene.generate.assets import particle_starts

    if draw.enabled_by is None or getattr(scene.cfg, draw.enabled_by):
        return scene
    cfg = scene.cfg.replace(**{draw.enabled_by: STAND_IN_OBJECTS})
    view = copy.copy(scene)
    view.cfg = cfg
    view.assets = dataclasses.replace(scene.assets, config=cfg, buffers={**scene.assets.buffers,
                                                                         **particle_starts(cfg)})
    view.animation = Animation(cfg, view.assets)
    return view


# --- the helper process ----------------------------------------------------------------------

def _exit_with_parent() -> None:
    parent = os.getppid()

    def watch():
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
    cfg, yaw, pitch, programs = pickle.loads(bytes.fromhex(sys.stdin.read()))
    _exit_with_parent()
    _report_programs()
    scene = stand_in_scene(cfg)
    for name in programs:
        draw_program(scene, name, yaw, pitch)
    return 0


if __name__ == "__main__":
    sys.exit(main())
