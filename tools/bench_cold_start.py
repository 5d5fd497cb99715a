"""The cold start on one core and on two, and what each program costs to compile: a script,
not a test.

    python tools/bench_cold_start.py [--repeat 2] [--size 64] [--cores 0 0,1] [--no-warm]
    python tools/bench_cold_start.py --programs [--cores 0]

Default: ``--repeat`` times, for each CPU list of ``--cores`` in turn (``taskset -c LIST``,
interleaved), with a new empty REFRENDER_CACHE_DIR each time (a fresh machine's cache),
the wall seconds of

- ``refrender render --size N -o x.png`` (its compile pool: refrender/precompile.py), and
- ``refrender warm`` (every program and the asset generators, --jobs = the usable cores),

each with ``uptime``'s load averages before and after (the machine may have other work:
the figures move with it) and the CPU seconds the run got (``cpu_s``, the command's and
its helpers' user + system time; ``cores_used`` = cpu_s / wall_s: below the cores it
was given where other work took them), and ``process_cpu_s``, each process's own CPU
seconds (polled from /proc every 0.1 s, largest first): the largest is the critical
path the run would take with a free core per process. Prints one JSON object: ``machine`` (tools/user_figures.py's),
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
from user_figures import _parents, machine  # noqa: E402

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


TICK = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100


def _tree(root: int) -> list[int]:
    """root and its descendants now (taskset execs the command in root's process)."""
    parents, found = _parents(), [root]
    for pid in found:
        found += [child for child, parent in parents.items() if parent == pid and child not in found]
    return found


def _cpu_s(pid: int) -> float:
    """User + system seconds of one process so far (/proc/PID/stat), 0 once it is gone."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return 0.0
    fields = stat[stat.rindex(")") + 2:].split()
    return (int(fields[11]) + int(fields[12])) / TICK


def _children_cpu_s() -> float:
    """User + system seconds of every child waited for so far (the command and its helpers:
    a helper is reaped by the command, whose own rusage then holds it)."""
    import resource

    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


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
        before, used = load(), _children_cpu_s()
        start = time.perf_counter()
        with tempfile.TemporaryFile("w+") as stdout, tempfile.TemporaryFile("w+") as stderr:
            proc = subprocess.Popen(["taskset", "-c", cores, *argv], cwd=out, env=_env(cache), stdout=stdout,
                                    stderr=stderr, text=True)
            per_process = {}
            while proc.poll() is None:
                for pid in _tree(proc.pid):
                    per_process[pid] = max(per_process.get(pid, 0.0), _cpu_s(pid))
                time.sleep(0.1)
            wall = time.perf_counter() - start
            stdout.seek(0), stderr.seek(0)
            out_text, err_text = stdout.read(), stderr.read()
        cpu = _children_cpu_s() - used
        result = {"wall_s": round(wall, 2), "cpu_s": round(cpu, 2), "cores_used": round(cpu / wall, 2),
                  "process_cpu_s": sorted((round(v, 1) for v in per_process.values() if v >= 0.5), reverse=True),
                  "load_before": before, "load_after": load(), "rc": proc.returncode,
                  "stdout": out_text.strip().splitlines()[-1:]}
        if proc.returncode:
            result["stderr"] = err_text.strip().splitlines()[-3:]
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
            runs = {cores: [] for cores in cpu_lists}
            for _ in range(args.repeat):      # interleaved: each CPU list sees the same stretch of load
                for cores in cpu_lists:
                    runs[cores].append(timed(argv, cores))
                    print(f"{name} taskset -c {cores}: {runs[cores][-1]}", file=sys.stderr, flush=True)
            for cores in cpu_lists:
                report[name][f"taskset -c {cores}"] = {
                    "runs": runs[cores], "median_s": round(statistics.median(r["wall_s"] for r in runs[cores]), 2)}
        report["ratio"] = {name: round(report[name][f"taskset -c {cpu_lists[-1]}"]["median_s"]
                                       / report[name][f"taskset -c {cpu_lists[0]}"]["median_s"], 3)
                           for name in commands}
    report["utc_end"] = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    print(json.dumps(report, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
