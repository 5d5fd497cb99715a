"""Benchmark of the skybox (issue 4 deliverable 7): a script, not a test.

    python tools/bench_scene.py [--size 800] [--repeat 3] [--skip-cli]

Prints one JSON object:
- cli_cold_s: `refrender render` in a fresh process with an empty numba cache
  (NUMBA_CACHE_DIR in a temporary folder): JIT compilation included;
- cli_warm_s: the same command again, with the cache the first run wrote;
- cli_peak_rss_mib: the larger peak resident memory of those two processes;
- static_pass_s: the G-buffer (six faces, sea + sand + rocks), in-process, after warm-up;
- frame_s: one animated frame (final pass + rays + bubbles + seaweed), in-process,
  after warm-up, the G-buffer already made (median of --repeat);
- final_pass_s / animated_pass_s: the two parts of frame_s.
Targets (issue 4, 2-core machine): frame_s <= 0.25, static_pass_s <= 1, cli_cold_s <= 30.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time


def _cli(size: int, cache_dir: str, out: str) -> tuple[float, float]:
    env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir)
    cmd = [sys.executable, "-m", "refrender", "render", "--size", str(size), "-q", "-o", out]
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    t = time.perf_counter()
    subprocess.run(cmd, env=env, check=True, stdout=subprocess.DEVNULL)
    elapsed = time.perf_counter() - t
    peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    return elapsed, max(peak, before) / 1024.0


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--size", type=int, default=800)
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--skip-cli", action="store_true", help="only the in-process timings")
    args = p.parse_args(argv)
    result = {"size": args.size, "numba_threads": None}
    if not args.skip_cli:
        with tempfile.TemporaryDirectory() as tmp:
            out = os.path.join(tmp, "u.png")
            cold, rss1 = _cli(args.size, os.path.join(tmp, "cache"), out)
            warm, rss2 = _cli(args.size, os.path.join(tmp, "cache"), out)
        result.update(cli_cold_s=round(cold, 3), cli_warm_s=round(warm, 3),
                      cli_peak_rss_mib=round(max(rss1, rss2), 1))

    import numba

    from refrender.scene import passes
    from refrender.scene.config import load_config
    from refrender.scene.render import Scene

    result["numba_threads"] = numba.get_num_threads()
    cfg = load_config().replace(winSize=args.size)
    t = time.perf_counter()
    scene = Scene(cfg)
    result["assets_s"] = round(time.perf_counter() - t, 3)
    scene.render(frame=0)  # warm-up: compiles every program
    statics, finals, animated = [], [], []
    for _ in range(args.repeat):
        t = time.perf_counter()
        g, _ = passes.gbuffer_pass(scene, args.size)
        statics.append(time.perf_counter() - t)
    g = scene.gbuffer()
    for k in range(args.repeat):
        t = time.perf_counter()
        fb, _ = passes.final_pass(scene, g, 10 + k, 0.0, -10.0, args.size)
        t1 = time.perf_counter()
        passes.animated_pass(scene, fb, g, 10 + k, 0.0, -10.0)
        t2 = time.perf_counter()
        finals.append(t1 - t)
        animated.append(t2 - t1)
    frames = [a + b for a, b in zip(finals, animated)]
    result.update(static_pass_s=round(statistics.median(statics), 4),
                  final_pass_s=round(statistics.median(finals), 4),
                  animated_pass_s=round(statistics.median(animated), 4),
                  frame_s=round(statistics.median(frames), 4),
                  targets={"frame_s": 0.25, "static_pass_s": 1.0, "cli_cold_s": 30.0})
    print(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
