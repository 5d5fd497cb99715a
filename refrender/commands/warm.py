"""``refrender warm``: compile everything a command can use into the kernel cache, on every core."""

from __future__ import annotations

import argparse

from refrender.errors import UserError

HELP = "compile the pipeline into the kernel cache, on every core (a CI job's step before its tests)"

DESCRIPTION = """\
Compile everything a first 'refrender render' or 'refrender animate' compiles,
then exit: the scene's nine programs (sea, sand, rock, final, seaweed, bubble,
ray, fish, snow: compiled over a few stand-ins where the config has none) and the
asset generators, into the kernel cache ('refrender cache path':
~/.cache/refrender, or $REFRENDER_CACHE_DIR). numba compiles one function at a
time in a process, so the work is split over --jobs processes, this one and
helpers, each with a share of the programs balanced by their measured compile
times (refrender/precompile.py), with the compile notice's progress line on
stderr. Later commands load the machine code from the cache and start at once.

With a warm cache it says so in one line and exits. It is what a CI job runs
before its tests (docs/golden.md, "Keeping the kernel cache in CI"), or an image
build before it ships. The cache is per refrender version, Python, numba and CPU
('refrender cache key'); the images do not depend on which process compiled what.
"""

EPILOG = """\
examples:
  refrender warm                           # on every usable core
  refrender warm --jobs 2 -q               # two processes, no progress line
  refrender warm --config my.cfg           # the config a later render will use
  REFRENDER_CACHE_DIR=.cache/refrender refrender warm   # into a CI cache folder
"""

MAX_JOBS = 64


def add_parser(subparsers) -> None:
    from refrender.precompile import usable_cores

    p = subparsers.add_parser("warm", help=HELP, description=DESCRIPTION, epilog=EPILOG,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--config", metavar="FILE", help="scene config file, as 'refrender render' takes it (default: "
                   "the shipped default); the kernels are the same for every config that draws every "
                   "object (one without rocks, say, leaves the rock program out)")
    p.add_argument("--jobs", type=int, default=None, metavar="N",
                   help=f"processes compiling at once, 1 to {MAX_JOBS}, this one included (default: the usable "
                        f"cores, {usable_cores()} here; more than ten gain nothing: nine programs and the "
                        "generators)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress line (the compile notice)")
    p.set_defaults(run=run)


def run(args) -> int:
    from refrender import precompile
    from refrender.compile_notice import cached_tile_kernels, compile_notice
    from refrender.jitcache import base_dir
    from refrender.scene.config import load_config
    from refrender.scene.config.limits import check_scene
    from refrender.scene.render import Scene

    jobs = precompile.usable_cores() if args.jobs is None else args.jobs
    if not 1 <= jobs <= MAX_JOBS:
        raise UserError(f"--jobs {args.jobs}: expected 1 to {MAX_JOBS} processes")
    cfg = load_config(args.config)
    # All the tile kernels cached: load everything in this process (seconds), compiling
    # whatever an interrupted run left out; else the pool, then the same pass to fill gaps.
    pool_size = jobs if cached_tile_kernels() < len(precompile.PROGRAMS) else 1
    compiled = _Compiled()
    with compiled, precompile.compile_pool(cfg, processes=pool_size) as pool:
        check_scene(cfg)
        scene = Scene(cfg)
        pool.own_share(scene)
        pool.wait()
        for name in precompile.PROGRAMS:     # the helpers' shares: loaded from the cache, or
            if name not in pool.own:         # compiled here where a helper failed
                precompile.draw_program(scene, name)
    where = base_dir().absolute()
    if compiled.count or pool.helpers:
        processes = len(pool.helpers) + 1
        print(f"{where}: the pipeline is compiled ({processes} process{'es' if processes > 1 else ''})")
    else:
        print(f"{where}: the kernel cache is warm already, nothing to compile")
    return 0


class _Compiled:
    """Counts this process's compiles (numba's events: a cache miss each)."""

    def __init__(self):
        self.count = 0

    def __enter__(self):
        from numba.core import event

        counter = self

        class Listener(event.Listener):
            def on_start(self, ev):
                pass

            def on_end(self, ev):
                counter.count += 1

        self.listener = Listener()
        event.register("numba:compile", self.listener)
        return self

    def __exit__(self, *exc):
        from numba.core import event

        event.unregister("numba:compile", self.listener)
        return False
