"""The figures a user reads in the docs, measured on this machine: a script, not a test.

    python tools/user_figures.py [--size N] [--warm-runs 3] [--one-process] [--suite] [--fast-tier]

Prints one JSON object (progress goes to stderr):
- machine: CPU model, physical cores, os.cpu_count(), the cores this process may use,
  RAM, OS, Python, numba and llvmlite versions, refrender's git commit (with "+dirty"
  when the work tree has changes), the 1-minute load average at the start and the end,
  and the UTC time of the run;
- first_render: ``refrender render`` with an empty numba cache (REFRENDER_CACHE_DIR in
  a new temporary folder, as on a fresh machine): wall seconds, and the peak resident
  memory of the command's process tree (the command and its compile helper,
  refrender/precompile.py): ``peak_rss_tree_mib``, the largest sum over the tree, polled
  from /proc every 0.05 s, and ``peak_rss_largest_process_mib``, the largest single
  process (wait4's rusage, exact);
- first_render_one_process (with ``--one-process``): the same with the helper turned off
  (REFRENDER_COMPILE_HELPER=0), in a second empty cache: what one process compiling alone
  takes (a Dask worker's warm-up; a one-core machine);
- warm_render: the same command again with the cache the first run wrote, ``--warm-runs``
  times: the median, the range and the largest peak RSS;
- tests: ``python -m pytest --collect-only -q``'s count (``collected``) and its summary line;
- suite (with ``--suite`` only: it takes about ten minutes on two cores): the README's
  ``python -m pytest -n auto --maxprocesses 4``, its wall seconds, exit status, summary
  line and the peak RSS of its largest process (a pytest-xdist worker), with the numba
  cache the user has (REFRENDER_CACHE_DIR or ~/.cache/refrender; say which state it is in);
- fast_tier (with ``--fast-tier`` only): the same for ``python -m pytest -n 2 -m "not slow"``,
  the README's edit-loop tier.

docs/performance.md ("Current figures") quotes its output, and every other place that
gives one of these figures points there. Times move with the machine's load: take the
figures on an idle machine, or say it was not.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import re
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from datetime import datetime, timezone
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PAGE = 4096 if not hasattr(os, "sysconf") else os.sysconf("SC_PAGE_SIZE")
MIB = 1024.0 * 1024.0


def say(message: str) -> None:
    print(f"user_figures: {message}", file=sys.stderr, flush=True)


# --- the machine ---------------------------------------------------------------------------------

def _cpuinfo() -> tuple[str, int | None]:
    """The CPU's model name and its physical core count (distinct physical id / core id pairs)."""
    model, cores, physical = platform.processor() or platform.machine(), set(), None
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        return model, None
    for block in text.split("\n\n"):
        fields = dict(line.split(":", 1) for line in block.splitlines() if ":" in line)
        fields = {k.strip(): v.strip() for k, v in fields.items()}
        if "model name" in fields:
            model = fields["model name"]
        if "core id" in fields:
            physical = fields.get("physical id", "0")
            cores.add((physical, fields["core id"]))
    return model, len(cores) or None


def _ram_gib() -> float | None:
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemTotal:"):
                return round(int(line.split()[1]) / 1024.0 / 1024.0, 1)
    except OSError:
        pass
    return None


def _version(package: str) -> str | None:
    from importlib import metadata

    try:
        return metadata.version(package)
    except metadata.PackageNotFoundError:
        return None


def _git_commit() -> str | None:
    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True,
                                check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=ROOT,
                               capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return None
    return commit + ("+dirty" if dirty else "")


def _load() -> float | None:
    return round(os.getloadavg()[0], 2) if hasattr(os, "getloadavg") else None


def machine() -> dict:
    model, cores = _cpuinfo()
    usable = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return {"cpu_model": model, "physical_cores": cores, "os_cpu_count": os.cpu_count(), "usable_cores": usable,
            "ram_gib": _ram_gib(), "os": platform.platform(), "python": platform.python_version(),
            "numba": _version("numba"), "llvmlite": _version("llvmlite"), "refrender_commit": _git_commit()}


# --- one command, timed, with its process tree's memory --------------------------------------------

def _parents() -> dict[int, int]:
    """pid -> parent pid of every process /proc shows now."""
    out = {}
    for entry in os.scandir("/proc"):
        if entry.name.isdigit():
            try:
                stat = Path(entry.path, "stat").read_text()
            except OSError:
                continue
            out[int(entry.name)] = int(stat[stat.rindex(")") + 2:].split()[1])   # the comm may hold spaces
    return out


def _rss_bytes(pid: int) -> int:
    try:
        return int(Path(f"/proc/{pid}/statm").read_text().split()[1]) * PAGE
    except (OSError, IndexError, ValueError):
        return 0


def tree_rss_bytes(root: int) -> int:
    """The resident memory of root and all its descendants now."""
    parents = _parents()
    children: dict[int, list[int]] = {}
    for pid, ppid in parents.items():
        children.setdefault(ppid, []).append(pid)
    total, todo = 0, [root]
    while todo:
        pid = todo.pop()
        total += _rss_bytes(pid)
        todo.extend(children.get(pid, ()))
    return total


def measure(cmd: list[str], env: dict, cwd: Path, poll_s: float = 0.05) -> dict:
    """Run cmd; its wall seconds, exit status, the peak of its process tree's resident memory
    (polled) and the peak of its largest process (wait4: the command's own rusage covers the
    children it has waited for, such as the compile helper)."""
    start = time.perf_counter()
    proc = subprocess.Popen(cmd, env=env, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    output = []
    reader = threading.Thread(target=lambda: output.append(proc.stdout.read()), daemon=True)
    reader.start()
    peak_tree = 0
    can_poll = Path("/proc/self/statm").exists()
    while True:
        pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
        if pid:
            break
        if can_poll:
            peak_tree = max(peak_tree, tree_rss_bytes(proc.pid))
        time.sleep(poll_s)
    wall = time.perf_counter() - start
    proc.returncode = os.waitstatus_to_exitcode(status)
    reader.join()
    largest = usage.ru_maxrss * 1024     # KiB on Linux
    return {"wall_s": round(wall, 2), "exit_status": proc.returncode,
            "peak_rss_tree_mib": round(max(peak_tree, largest) / MIB) if can_poll else None,
            "peak_rss_largest_process_mib": round(largest / MIB),
            "last_line": _summary(b"".join(output).decode(errors="replace"))}


def _summary(text: str) -> str:
    """The last non-empty line of a command's output, without pytest's ==== rules."""
    lines = [line.strip("= ") for line in text.strip().splitlines() if line.strip()]
    return lines[-1] if lines else ""


def _env(**changes) -> dict:
    env = dict(os.environ)
    env.pop("NUMBA_CACHE_DIR", None)       # refrender names it from REFRENDER_CACHE_DIR
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(ROOT), env.get("PYTHONPATH")) if p)
    env.update(changes)
    return env


def render_command(size: int | None, out: Path) -> list[str]:
    cmd = [sys.executable, "-m", "refrender", "render", "-q", "-o", str(out)]
    return cmd + (["--size", str(size)] if size else [])


def shown(cmd: list[str]) -> str:
    """cmd as a user types it (python for sys.executable, the temporary paths named)."""
    words = ["python" if w == sys.executable else w for w in cmd]
    return " ".join("OUT.png" if w.endswith(".png") else w for w in words)


def renders(size: int | None, warm_runs: int, one_process: bool) -> dict:
    with tempfile.TemporaryDirectory(prefix="user-figures-") as tmp:
        tmp = Path(tmp)
        env = _env(REFRENDER_CACHE_DIR=str(tmp / "cache"))
        cmd = render_command(size, tmp / "out.png")
        say(f"first render, empty numba cache: {shown(cmd)} (a minute or more)")
        first = measure(cmd, env, tmp)
        say(f"  {first['wall_s']} s, {first['peak_rss_tree_mib']} MiB")
        warm = []
        for k in range(warm_runs):
            warm.append(measure(cmd, env, tmp))
            say(f"warm render {k + 1}/{warm_runs}: {warm[-1]['wall_s']} s")
        alone = None
        if one_process:
            say("first render in one process (REFRENDER_COMPILE_HELPER=0), another empty cache")
            alone = measure(cmd, _env(REFRENDER_CACHE_DIR=str(tmp / "cache-alone"), REFRENDER_COMPILE_HELPER="0"),
                            tmp)
            say(f"  {alone['wall_s']} s, {alone['peak_rss_tree_mib']} MiB")
    times = [w["wall_s"] for w in warm]
    extra = {"first_render_one_process": alone} if alone else {}
    return {
        "render_command": shown(cmd) + "   (REFRENDER_CACHE_DIR: a new empty folder for the first run)",
        "first_render": first,
        "warm_render": {"runs": warm_runs, "median_s": round(statistics.median(times), 2) if times else None,
                        "min_s": min(times, default=None), "max_s": max(times, default=None),
                        "peak_rss_tree_mib": max((w["peak_rss_tree_mib"] or 0 for w in warm), default=None),
                        "exit_status": max((w["exit_status"] for w in warm), default=None)},
        **extra,
    }


# --- the test suite --------------------------------------------------------------------------------

def collected_tests(text: str) -> int | None:
    """The count in pytest --collect-only -q's last line ('1150 tests collected in 9.8s')."""
    m = re.search(r"(\d+) tests? collected", _summary(text))
    return int(m.group(1)) if m else None


def test_count() -> dict:
    cmd = [sys.executable, "-m", "pytest", "--collect-only", "-q"]
    say(f"collecting the tests: {shown(cmd)}")
    r = subprocess.run(cmd, cwd=ROOT, env=_env(), capture_output=True, text=True)
    return {"tests": {"command": shown(cmd), "collected": collected_tests(r.stdout), "summary": _summary(r.stdout)}}


SUITE = ["-m", "pytest", "-n", "auto", "--maxprocesses", "4"]    # README.md's command
FAST_TIER = ["-m", "pytest", "-n", "2", "-m", "not slow"]         # README.md's edit-loop tier


def suite(args=SUITE, what="the whole suite (about ten minutes on two cores)") -> dict:
    cmd = [sys.executable, *args]
    say(f"{what}: {shown(cmd)}")
    result = measure(cmd, _env(), ROOT)
    cache = os.environ.get("REFRENDER_CACHE_DIR") or "~/.cache/refrender"
    return {"command": shown(cmd), "numba_cache": f"the user's ({cache})", **result}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--size", type=int, default=None, help="render size (default: the command's own, the config's winSize)")
    p.add_argument("--warm-runs", type=int, default=3, help="warm renders, for their median (default 3)")
    p.add_argument("--one-process", action="store_true",
                   help="also the first render without the compile helper (REFRENDER_COMPILE_HELPER=0, as a Dask "
                        "worker compiles): a few minutes more")
    p.add_argument("--suite", action="store_true", help="also time the whole test suite (about ten minutes)")
    p.add_argument("--fast-tier", action="store_true",
                   help="also time the tests not marked slow (README's edit loop; a minute with a warm cache)")
    args = p.parse_args(argv)
    result = {"date_utc": datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M"), "machine": machine(),
              "load_average_start": _load()}
    result.update(renders(args.size, args.warm_runs, args.one_process))
    result.update(test_count())
    if args.suite:
        result["suite"] = suite()
    if args.fast_tier:
        result["fast_tier"] = suite(FAST_TIER, "the tests not marked slow")
    result["load_average_end"] = _load()
    print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
