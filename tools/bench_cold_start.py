"""The cold start on one core and on two, and what each program costs to compile: a script,
not a test.

    python tools/bench_cold_start.py [--repeat 2] [--size 64] [--cores 0 0,1] [--no-warm]
    python tools/bench_cold_start.py --programs [--cores 0]

Default: for each CPU list of ``--cores`` (``taskset -c LIST``), ``--repeat`` times, with
a new empty REFRENDER_CACHE_DIR each time (a fresh machine's cache), the wall seconds of

- ``refrender render --size N -o x.png`` (its compile pool: refrender/precompile.py), and
- ``refrender warm`` (every program and the asset generators, --jobs = the usable cores),

each with ``uptime``'s load averages before and after (the machine may have other work:
the figures move with it). Prints one JSON object: ``machine`` (tools/user_figures.py's),
per command and CPU list the runs, their median and loads, and ``ratio``: per command,
the median on the second CPU list over the median on the first (the issue's target for
two cores against one: at most 0.6).

``--programs``: for each of the scene's programs, a fresh process with an empty cache
imports refrender, builds the stand-in scene (refrender.precompile.stand_in_scene) and
times the draw of that one program (refrender.precompile.draw_program: its cold compile,
the shared raster functions it calls included); "generators" times check_scene and
build_assets at the default config; then one process draws all seven in order, and one
in the reverse order (each program's cost once the shared functions are compiled).
These are the figures behind refrender.precompile.COMPILE_S and GENERATORS_S.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TOOLS = Path(__file__).resolve().parent
ROOT = TOOLS.parent
sys.path.insert(0, str(TOOLS))
from user_figures import machine  # noqa: E402

PROGRAM_PROBE = """\
import json, sys, time
from refrender.scene.config import load_config
from refrender import precompile
cfg = load_config(None)
scene = None
seconds = {}
for name in sys.argv[1:]:
    if name == "generators":
        from refrender.scene.config.limits import check_scene
        from refrender.scene.render import Scene
        start = time.perf_counter()
        check_scene(cfg)
        Scene(cfg)
    else:
        scene = scene or precompile.stand_in_scene(cfg)
        start = time.perf_counter()
        precompile.draw_program(scene, name)
    seconds[name] = round(time.perf_counter() - start, 2)
print(json.dumps(seconds))
"""


def load() -> list[float]:
    return [round(x, 2) for x in os.getloadavg()]


def _env(cache: str) -> dict:
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env.update(REFRENDER_CACHE_DIR=cache, PYTHONPATH=str(ROOT), REFRENDER_PROGRESS="lines")
    env.pop("REFRENDER_COMPILE_HELPER", None)
    return env


def timed(argv: list[str], cores: str) -> dict:
    """argv under taskset -c cores with a new empty cache: wall seconds, loads, exit status."""
    cache = tempfile.mkdtemp(prefix="refrender-cold-")
    out = tempfile.mkdtemp(prefix="refrender-cold-out-")
    try:
        before = load()
        start = time.perf_counter()
        r = subprocess.run(["taskset", "-c", cores, *argv], cwd=out, env=_env(cache), capture_output=True,
                           text=True)
        wall = time.perf_counter() - start
        result = {"wall_s": round(wall, 2), "load_before": before, "load_after": load(), "rc": r.returncode,
                  "stdout": r.stdout.strip().splitlines()[-1:]}
        if r.returncode:
            result["stderr"] = r.stderr.strip().splitlines()[-3:]
        return result
    finally:
        shutil.rmtree(cache, ignore_errors=True)
        shutil.rmtree(out, ignore_errors=True)


def probe(cores: str, names) -> dict:
    """One fresh process with an empty cache drawing ``names`` in order: seconds each."""
    cache = tempfile.mkdtemp(prefix="refrender-program-")
    try:
        before = load()
        r = subprocess.run(["taskset", "-c", cores, sys.executable, "-c", PROGRAM_PROBE, *names], env=_env(cache),
                           capture_output=True, text=True, check=True)
        out = {"compile_s": json.loads(r.stdout.splitlines()[-1]), "load_before": before, "load_after": load()}
        print(f"{' '.join(names)}: {out}", file=sys.stderr, flush=True)
        return out
    finally:
        shutil.rmtree(cache, ignore_errors=True)


def programs(cores: str) -> dict:
    """Each program alone, then all of them in one process in the scene's order and in the
    reverse order (what one adds to a process that compiled the others: the shared raster
    functions are compiled once a process)."""
    from refrender.precompile import PROGRAMS

    alone = {name: probe(cores, [name]) for name in (*PROGRAMS, "generators")}
    return {"alone": alone, "in_order": probe(cores, list(PROGRAMS)), "reversed": probe(cores, list(PROGRAMS[::-1]))}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeat", type=int, default=2, help="runs per command and CPU list (default 2)")
    parser.add_argument("--size", type=int, default=64, help="the render's --size (default 64)")
    parser.add_argument("--cores", nargs="+", default=None, metavar="LIST",
                        help="taskset CPU lists, the baseline first (default: 0 0,1; with --programs: 0)")
    parser.add_argument("--no-warm", action="store_true", help="time the render only")
    parser.add_argument("--programs", action="store_true", help="each program's cold compile instead")
    args = parser.parse_args()
    report = {"machine": machine(), "utc_start": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
    if args.programs:
        cores = (args.cores or ["0"])[0]
        report["programs"] = {"cores": cores, "compile_s": programs(cores)}
    else:
        cpu_lists = args.cores or ["0", "0,1"]
        commands = {"render": [sys.executable, "-m", "refrender", "render", "--size", str(args.size), "-o", "x.png"]}
        if not args.no_warm:
            commands["warm"] = [sys.executable, "-m", "refrender", "warm"]
        for name, argv in commands.items():
            report[name] = {"command": " ".join(["refrender", *argv[3:]])}
            for cores in cpu_lists:
                runs = []
                for _ in range(args.repeat):
                    runs.append(timed(argv, cores))
                    print(f"{name} taskset -c {cores}: {runs[-1]}", file=sys.stderr, flush=True)
                report[name][f"taskset -c {cores}"] = {
                    "runs": runs, "median_s": round(statistics.median(r["wall_s"] for r in runs), 2)}
        report["ratio"] = {name: round(report[name][f"taskset -c {cpu_lists[-1]}"]["median_s"]
                                       / report[name][f"taskset -c {cpu_lists[0]}"]["median_s"], 3)
                           for name in commands}
    report["utc_end"] = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    print(json.dumps(report, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
