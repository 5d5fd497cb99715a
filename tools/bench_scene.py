"""Benchmark of the skybox: a script, not a test.

    python tools/bench_scene.py [--size 800] [--repeat 3] [--skip-cli] [--cold-one-process] [--config FILE]

Prints one JSON object:
- cli_cold_s: `refrender render` in a fresh process with an empty numba cache
  (NUMBA_CACHE_DIR in a temporary folder): JIT compilation included, shared with its
  compile helper process (refrender/precompile.py) where the machine has two cores;
- cli_cold_one_process_s (with --cold-one-process): the same with the helper turned off
  (REFRENDER_COMPILE_HELPER=0), in a second empty cache;
- cli_warm_s: the same command again, with the cache the first run wrote;
- cli_cold_peak_rss_mib, cli_peak_rss_mib: the peak resident memory of the cold and of
  the warm process (numba's compiler, LLVM, holds a few hundred MiB while it works; for
  the cold run, the larger of the command's and its helper's: wait4's rusage);
- passes: per pass (static_pass_s: the G-buffer, six faces, sea + sand + rocks;
  final_pass_s; animated_pass_s: rays + bubbles + seaweed; frame_s: final + animated,
  the G-buffer already made), refrender's time (refrender_s), the shipped GLSL port's
  time on this machine's GL (port_llvmpipe_s: refrender.port.scene.ScenePort, each pass
  ended by glFinish, no read-back) and refrender_s / port_llvmpipe_s (ratio). Both sides
  run the same frames, interleaved, after a warm-up; medians of --repeat;
- config: the passes' config file (--config; the CLI runs use the shipped one);
- gl_renderer, gl_version, numba_threads, llvmpipe_threads (LP_NUM_THREADS, else
  llvmpipe's default, the CPU count), load_average_start / _end (1 minute).
Targets (docs/performance.md, 2-core machine): every pass at or below the port on llvmpipe (ratio <= 1),
cli_cold_s <= 15.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time


def _cli(size: int, cache_dir: str, out: str, **extra_env) -> tuple[float, float]:
    """(seconds, peak resident MiB) of one `refrender render` process (wait4's rusage: its
    own, or its compile helper's where that is larger)."""
    env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir, **extra_env)
    cmd = [sys.executable, "-m", "refrender", "render", "--size", str(size), "-q", "-o", out]
    t = time.perf_counter()
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL)
    _, status, usage = os.wait4(proc.pid, 0)
    elapsed = time.perf_counter() - t
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode:
        raise SystemExit(f"bench_scene: {' '.join(cmd)} exited {proc.returncode}")
    return elapsed, usage.ru_maxrss / 1024.0


def _median(xs):
    return round(statistics.median(xs), 4)


def _time(fn):
    t = time.perf_counter()
    out = fn()
    return time.perf_counter() - t, out


def _refrender_passes(scene, size, frame):
    """(static, final, animated) seconds of one refrender frame."""
    from refrender.scene.frame import passes

    ts, (g, _) = _time(lambda: passes.gbuffer_pass(scene, size))
    tf, (fb, _) = _time(lambda: passes.final_pass(scene, g, frame, 0.0, -10.0, size))
    ta, _ = _time(lambda: passes.animated_pass(scene, fb, g, frame, 0.0, -10.0))
    return ts, tf, ta


def _port_passes(port, size, frame):
    """(static, final, animated) seconds of one frame of the shipped GLSL port, each ended by
    glFinish (the G-buffer stays in GL: no read-back is timed, as refrender's stays in memory)."""
    finish = port.twin.finish
    ts, g = _time(lambda: (port.static_pass(size, read_back=False), finish())[0])
    tf, fb = _time(lambda: (port.final_pass(g, frame, 0.0, -10.0, size), finish())[0])
    ta, _ = _time(lambda: (port.animated_pass(fb, g, frame, 0.0, -10.0), finish()))
    return ts, tf, ta


def passes_in_process(size: int, repeat: int, config=None) -> dict:
    """refrender and the GLSL port on llvmpipe, the same passes interleaved, medians
    (config: a config file, default the shipped one)."""
    import numba

    from refrender.port.scene import ScenePort
    from refrender.port.twin import GLTwin
    from refrender.scene.config import load_config
    from refrender.scene.render import Scene

    cfg = load_config(config).replace(winSize=size)
    t_assets, scene = _time(lambda: Scene(cfg))
    twin = GLTwin()
    port = ScenePort(scene.assets, twin)
    scene.render(frame=0)                       # warm-up: numba compiles every program
    port.frame(port.static_pass(size), 0)       # warm-up: GL compiles every program
    times = {"refrender": [], "port": []}
    for k in range(repeat):
        times["refrender"].append(_refrender_passes(scene, size, 10 + k))
        times["port"].append(_port_passes(port, size, 10 + k))
    out = {"assets_s": round(t_assets, 3), "gl_renderer": twin.renderer, "gl_version": twin.version,
           "numba_threads": numba.get_num_threads(), "llvmpipe_threads": os.environ.get("LP_NUM_THREADS",
                                                                                         f"default ({os.cpu_count()})")}
    table = {}
    for side, rows in times.items():
        static, final, animated = zip(*rows)
        table[side] = {"static_pass_s": _median(static), "final_pass_s": _median(final),
                       "animated_pass_s": _median(animated),
                       "frame_s": _median([f + a for f, a in zip(final, animated)])}
    out["passes"] = {name: {"refrender_s": table["refrender"][name], "port_llvmpipe_s": table["port"][name],
                            "ratio": round(table["refrender"][name] / max(table["port"][name], 1e-9), 2)}
                     for name in table["refrender"]}
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--size", type=int, default=800)
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--skip-cli", action="store_true", help="only the in-process timings")
    p.add_argument("--config", default=None, metavar="FILE",
                   help="the passes with this config (e.g. examples/extended.cfg); default: the shipped one")
    p.add_argument("--cold-one-process", action="store_true",
                   help="also the cold CLI run without the compile helper (a minute more)")
    args = p.parse_args(argv)
    result = {"size": args.size, "repeat": args.repeat, "config": args.config or "default",
              "load_average_start": os.getloadavg()[0]}
    if not args.skip_cli:
        with tempfile.TemporaryDirectory() as tmp:
            out = os.path.join(tmp, "u.png")
            cold, rss1 = _cli(args.size, os.path.join(tmp, "cache"), out)
            warm, rss2 = _cli(args.size, os.path.join(tmp, "cache"), out)
            result.update(cli_cold_s=round(cold, 3), cli_warm_s=round(warm, 3),
                          cli_cold_peak_rss_mib=round(rss1, 1), cli_peak_rss_mib=round(rss2, 1))
            if args.cold_one_process:
                alone, rss3 = _cli(args.size, os.path.join(tmp, "cache-one-process"), out,
                                   REFRENDER_COMPILE_HELPER="0")
                result.update(cli_cold_one_process_s=round(alone, 3),
                              cli_cold_one_process_peak_rss_mib=round(rss3, 1))
    result.update(passes_in_process(args.size, args.repeat, args.config))
    result["load_average_end"] = os.getloadavg()[0]
    result["targets"] = {"ratio_per_pass": 1.0, "cli_cold_s": 15.0, "cli_peak_rss_mib (warm)": 400.0}
    print(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
