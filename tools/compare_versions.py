"""Two or more checkouts of refrender timed on the same pass, interleaved: a script, not a test.

    python tools/compare_versions.py DIR [DIR ...] [--pass seaweed] [--size 800] [--rounds 40]
                                     [--restarts 2]

This machine's speed moves by up to half from one minute to the next (docs/performance.md),
so times of two code versions taken in different minutes cannot be compared. This script
starts one warm worker process per checkout (DIR: the root of a refrender checkout, e.g. a
`git worktree add --detach /tmp/old HEAD~1`; each worker imports refrender from there, with
its own kernel cache), then asks them in turn, round after round (the order reversed every
other round), to render one pass and report its wall time. Each round's times are taken
within a second of each other, so the ratio of a version's time to the first DIR's time in
the same round is little affected by the machine's drift. A process can also be slower
than another for its whole life (seen here: the same code 0.031 s in one worker and 0.020 s
in the next), so the workers are started afresh --restarts times, --rounds rounds each.
Prints one JSON object: per checkout the median and minimum seconds, the median and
quartiles of the per-round ratio to the first DIR over all rounds, and that median for each
set of workers (if these disagree, a process effect is at work: restart more).

--pass: static (the G-buffer), final, animated (all animated objects) or a comma-separated
list of animated objects (seaweed, bubbles, rays). The thread count is numba's
(NUMBA_NUM_THREADS, inherited by the workers).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

WORKER = r"""
import sys, time
from refrender.scene.config import load_config
from refrender.scene.frame import passes
from refrender.scene.render import Scene
what, size = sys.argv[1], int(sys.argv[2])
scene = Scene(load_config().replace(winSize=size))
scene.render(frame=0)                                   # compiles (or loads) every program
g, _ = passes.gbuffer_pass(scene, size)
fb, _ = passes.final_pass(scene, g, 10, 0.0, -10.0, size)
objects = passes.ANIMATED_OBJECTS if what == "animated" else tuple(what.split(","))
print("ready", flush=True)
for k, _ in enumerate(sys.stdin):
    t = time.perf_counter()
    if what == "static":
        passes.gbuffer_pass(scene, size)
    elif what == "final":
        passes.final_pass(scene, g, 10 + k % 3, 0.0, -10.0, size)
    else:
        passes.animated_pass(scene, fb, g, 10 + k % 3, 0.0, -10.0, objects=objects)
    print(time.perf_counter() - t, flush=True)
"""


def _worker(root: Path, what: str, size: int, cache: Path) -> subprocess.Popen:
    env = dict(os.environ, PYTHONPATH=str(root), REFRENDER_CACHE_DIR=str(cache))
    proc = subprocess.Popen([sys.executable, "-c", WORKER, what, str(size)], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True, env=env, cwd=root)
    if proc.stdout.readline().strip() != "ready":
        raise SystemExit(f"compare_versions: the worker for {root} did not start (run it by hand to see why)")
    return proc


def _rounds(roots: list[Path], what: str, size: int, rounds: int, cache_root: Path) -> list[list[float]]:
    """One set of fresh workers, `rounds` rounds: the seconds of each checkout's passes."""
    workers = [_worker(r, what, size, cache_root / f"v{i}") for i, r in enumerate(roots)]
    times = [[] for _ in roots]
    for r in range(rounds):
        order = range(len(roots)) if r % 2 == 0 else reversed(range(len(roots)))
        for i in order:
            workers[i].stdin.write("go\n")
            workers[i].stdin.flush()
            times[i].append(float(workers[i].stdout.readline()))
    for w in workers:
        w.stdin.close()
        w.wait()
    return times


def compare(roots: list[Path], what: str, size: int, rounds: int, restarts: int = 2) -> dict:
    cache_root = Path(os.environ.get("REFRENDER_CACHE_DIR", Path(tempfile.gettempdir()) / "refrender-compare"))
    sets = [_rounds(roots, what, size, rounds, cache_root) for _ in range(restarts)]
    out = {"pass": what, "size": size, "rounds": rounds, "restarts": restarts,
           "threads": os.environ.get("NUMBA_NUM_THREADS", "default"), "versions": []}
    for i, root in enumerate(roots):
        ts = [t for times in sets for t in times[i]]
        per_set = [sorted(t / b for t, b in zip(times[i], times[0])) for times in sets]
        ratios = sorted(r for rs in per_set for r in rs)
        out["versions"].append({"checkout": str(root), "median_s": round(statistics.median(ts), 5),
                                "min_s": round(min(ts), 5),
                                "ratio_to_first": {"median": round(statistics.median(ratios), 3),
                                                   "q1": round(ratios[len(ratios) // 4], 3),
                                                   "q3": round(ratios[(3 * len(ratios)) // 4], 3),
                                                   "median_per_restart": [round(statistics.median(rs), 3)
                                                                          for rs in per_set]}})
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("checkouts", nargs="+", type=Path, help="refrender checkout roots; the first is the reference")
    p.add_argument("--pass", dest="what", default="seaweed",
                   help="static, final, animated, or animated objects, comma-separated (default seaweed)")
    p.add_argument("--size", type=int, default=800)
    p.add_argument("--rounds", type=int, default=40, help="rounds per set of workers (default 40)")
    p.add_argument("--restarts", type=int, default=2, help="sets of fresh workers (default 2)")
    args = p.parse_args(argv)
    if args.rounds < 1 or args.restarts < 1:
        p.error("--rounds and --restarts must be at least 1")
    for root in args.checkouts:
        if not (root / "refrender" / "__init__.py").is_file():
            p.error(f"{root}: not a refrender checkout (no refrender/__init__.py)")
    print(json.dumps(compare([r.resolve() for r in args.checkouts], args.what, args.size, args.rounds, args.restarts),
                     indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
