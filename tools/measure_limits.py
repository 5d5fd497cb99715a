"""Measure what one unit of each bounded quantity costs: a script, not a test.

    python tools/measure_limits.py [--only NAME ...] [--size 32]

docs/config.md's combined limits (refrender/scene/config/limits.py) are derived from these
figures. Each case runs in a fresh process (so peak RSS is its own) that builds the
scene for a config and renders one frame at --size; a case scales one quantity over
the small baseline config and reports the extra peak memory and time per unit.
Prints one JSON object: {case: {units, rss_mib, seconds, bytes_per_unit, us_per_unit}}.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys

# The baseline: every count small, so that a case's figures are its quantity's own.
BASE = dict(bGenNum=1, bubblesPerGen=1, raysNum=1, rocksNum=0, sClustersNum=0, sandGrid=8,
            texSize=16, textureWHD=8, swTexSize=8, sHeight=8.0, swObj=1, bubbleTexSize=4,
            rayTexSize=2, rockGrid=2, pointsNum=8)

# case: (changes to BASE, units of the quantity it scales, what is timed: "render" or "simulate")
CASES = {
    "bubble": (dict(bGenNum=200, bubblesPerGen=1000), 200 * 1000, "render"),
    "ray": (dict(raysNum=100000), 100000, "render"),
    "seaweed_bundle": (dict(sClustersNum=40, swNum=250), 40 * 250, "render"),
    "rock_triangle": (dict(rocksNum=8, rockGrid=256), 8 * 2 * 256 * 256, "render"),
    "sand_triangle": (dict(sandGrid=1024), 2 * 1024 * 1024, "render"),
    "texel_2d": (dict(texSize=2048), 3 * 2048 * 2048, "render"),
    "bubble_texel": (dict(bubbleTexSize=1024), 1024 ** 2, "render"),   # the keywords' limit is 1024
    "ray_texel": (dict(rayTexSize=1024), 1024 ** 2, "render"),
    "texel_3d": (dict(textureWHD=160), 160 ** 3, "render"),
    "seaweed_texel": (dict(swTexSize=2048, sHeight=4096.0, swObj=64), 2048 * 4096, "render"),
    "strand_row": (dict(swTexSize=8, sHeight=4096.0, swObj=4000), 4000 * 4096, "render"),
    "strand_texel": (dict(swTexSize=2048, sHeight=4096.0, swObj=100, sWidth=1024.0), 100 * 4096 * 1024, "render"),
    "gbuffer_texel": (dict(winSize=1024), 6 * 1024 * 1024, "render"),
    "rock_placement_near_full": (dict(rocksNum=75, rockGrid=24), 75 * 75 // 2, "assets"),
    "placement_try": (dict(rocksNum=30, sClustersNum=2, swNum=10, swQuadWidth=1e30), 22 * 2000, "assets"),
    "rock_placement": (dict(rocksNum=1000, rockSize=0.5, srFog=3000.0), 1000 * 1000 // 2, "assets"),  # rocksNum <= 1000
    "sim_bubble_step": (dict(bubblesPerGen=10000), 10000 * 200, "simulate"),
    "sim_ray_step": (dict(raysNum=100000), 100000 * 200, "simulate"),
    "sim_step": (dict(), 2000, "simulate"),
}

CHILD = r"""
import json, resource, sys, time
from refrender.scene.config import Config
cfg = Config(**json.loads(sys.argv[1]))
what, size, steps = sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
t = time.perf_counter()
if what == "simulate":
    from refrender.scene.frame.animation import Animation
    from refrender.scene.generate.assets import build_assets
    assets = build_assets(cfg)
    t = time.perf_counter()
    Animation(cfg, assets).at(steps)
elif what == "assets":
    from refrender.scene.generate.assets import build_assets
    build_assets(cfg)
else:
    from refrender.scene.render import Scene
    Scene(cfg).render(frame=0, size=None if "winSize" in json.loads(sys.argv[1]) else size)
print(json.dumps({"seconds": time.perf_counter() - t,
                  "rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0}))
"""


def run_case(changes: dict, what: str, size: int, steps: int) -> dict:
    cfg = dict(BASE, **changes)
    out = subprocess.run([sys.executable, "-c", CHILD, json.dumps(cfg), what, str(size), str(steps)],
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--only", nargs="*", default=None, metavar="CASE", help=f"cases among {', '.join(CASES)}")
    p.add_argument("--size", type=int, default=32)
    args = p.parse_args(argv)
    names = args.only or list(CASES)
    result = {}
    baselines = {}
    for name in names:
        changes, units, what = CASES[name]
        steps = 2000 if name == "sim_step" else 200
        if what not in baselines:
            baselines[what] = run_case({}, what, args.size, steps)
        base, got = baselines[what], run_case(changes, what, args.size, steps)
        extra_rss = max(0.0, got["rss_mib"] - base["rss_mib"])
        extra_s = max(0.0, got["seconds"] - (0.0 if name == "sim_step" else base["seconds"]))
        result[name] = {"units": units, "rss_mib": round(got["rss_mib"], 1), "seconds": round(got["seconds"], 3),
                        "bytes_per_unit": round(extra_rss * 2 ** 20 / units, 2),
                        "us_per_unit": round(extra_s * 1e6 / units, 4)}
        print(name, result[name], file=sys.stderr, flush=True)
    result["baseline"] = baselines
    print(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
