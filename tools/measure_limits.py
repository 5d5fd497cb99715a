"""Measure what one unit of each bounded quantity costs: a script, not a test.

    python tools/measure_limits.py [--only CASE ...] [--size 32] [--repeats 3]

docs/config.md ("What a render costs") and the combined limits are derived from these
figures: refrender/scene/config/limits.py holds them (COSTS, STEP_US, ROCKS_FULL) and
generates the table and the limits' texts from them. Each case runs in a fresh process (so
its peak RSS is its own) that builds the scene for a config and renders one frame at
--size (or builds the assets, or simulates); a case scales one quantity over its base
config (the small baseline, or its own) and reports the extra peak memory and time per
unit. Imports and the numba cache's load happen before the clock starts; every run is
repeated --repeats times and the smallest time and memory count (the least disturbed).

Prints one JSON object (progress goes to stderr):
- machine: as tools/user_figures.py prints it, with the load average before and after;
- cases: {case: {units, seconds, base_seconds, rss_mib, bytes_per_unit, us_per_unit}};
- costs: for each COSTS unit (and the simulation step's three terms, and the 1000-rock
  placement), the measured figure beside the one limits.py states, and their ratio
  (stated / measured): the docs' figures are true here when the ratios are near 1.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from user_figures import machine  # noqa: E402  (tools/ is not a package)

STEPS = 2000  # simulation steps a "simulate" case runs
SIM_STEP_STEPS = 20000  # and the bare step's case: its whole time is the signal (about 0.6 s)

# The baseline: every count small, so that a case's figures are its quantity's own.
BASE = dict(bGenNum=1, bubblesPerGen=1, raysNum=1, rocksNum=0, sClustersNum=0, sandGrid=8,
            texSize=16, textureWHD=8, swTexSize=8, sHeight=8.0, swObj=1, bubbleTexSize=4,
            rayTexSize=2, rockGrid=2, pointsNum=8)
SEAWEED_TALL = dict(swTexSize=2048, sHeight=4096.0, swObj=100)

# case: (changes to BASE, units of the quantity it scales, what is timed ("render", "assets" or
# "simulate"), the COSTS unit it measures (or a STEP_US term), which of bytes/us it measures,
# and its own base config when the baseline would leave another quantity in the difference).
CASES = {
    "bubble": (dict(bGenNum=200, bubblesPerGen=1000), 200 * 1000, "render", "bubble", "bytes us", None),
    "ray": (dict(raysNum=100000), 100000, "render", "ray", "bytes us", None),
    "seaweed_bundle": (dict(sClustersNum=40, swNum=250), 40 * 250, "render", "seaweed bundle", "bytes us", None),
    "rock_triangle": (dict(rocksNum=8, rockGrid=256), 8 * 2 * 256 * 256, "render", "static triangle", "bytes us",
                      None),
    "sand_triangle": (dict(sandGrid=1024), 2 * 1024 * 1024, "render", "static triangle", "bytes us", None),
    "texel_2d": (dict(texSize=2048), 3 * 2048 * 2048, "render", "texel 2D", "bytes us", None),
    "bubble_texel": (dict(bubbleTexSize=1024), 1024 ** 2, "render", "bubble texel", "bytes us", None),
    "ray_texel": (dict(rayTexSize=1024), 1024 ** 2, "render", "ray texel", "bytes us", None),
    "texel_3d": (dict(textureWHD=160), 160 ** 3, "render", "texel 3D", "bytes us", None),
    "seaweed_texel": (dict(swTexSize=2048, sHeight=4096.0, swObj=64), 2048 * 4096, "render", "seaweed texel",
                      "bytes us", None),
    # strands 4096 texels tall and one texel wide, against one strand: the strand rows' own arrays
    "strand_row": (dict(swTexSize=8, sHeight=4096.0, swObj=4000), 3999 * 4096, "render", "strand row", "bytes us",
                   dict(swTexSize=8, sHeight=4096.0, swObj=1)),
    # 100 strands 1025 texels wide against 2 wide, in the same texture: the painting alone
    "strand_texel": (dict(SEAWEED_TALL, sWidth=1024.0), 100 * 4096 * (1025 - 2), "render", "strand texel", "us",
                     dict(SEAWEED_TALL, sWidth=1.0)),
    "gbuffer_texel": (dict(winSize=1024), 6 * 1024 * 1024, "render", "G-buffer texel", "bytes us", None),
    "rock_pair": (dict(rocksNum=1000, rockSize=0.5, srFog=3000.0), 1000 * 999 // 2, "assets", "rock pair", "us",
                  None),
    # 30 rocks, then every try of 22 seaweed centres and bundles fails (swQuadWidth is huge)
    "placement_try": (dict(rocksNum=30, sClustersNum=2, swNum=10, swQuadWidth=1e30), 22 * 2000, "assets",
                      "placement try", "us", dict(rocksNum=30)),
    "sim_step": (dict(), SIM_STEP_STEPS, "simulate", "step", "us", None),
    "sim_bubble": (dict(bubblesPerGen=10000), 9999 * 2000, "simulate", "step per bubble", "us", None),
    "sim_ray": (dict(raysNum=100000), 99999 * 2000, "simulate", "step per ray", "us", None),
    # a current on (frame/currents.py): per bubble, against a current on one bubble; less sim_bubble's
    # figure, what the current adds (limits.CURRENT_STEP_US)
    "sim_bubble_current": (dict(bubblesPerGen=10000, currentSpeed=1.0), 9999 * 2000, "simulate",
                           "step per bubble with a current", "us", dict(currentSpeed=1.0)),
    # the keyword limit rocksNum=1000 where that many just fit (1.25 fits 966): the whole placement
    "rocks_1000_full": (dict(rocksNum=1000, rockSize=1.2), 1, "assets", "1000 rocks that just fit", "us",
                        dict(rocksNum=0, rockSize=1.2)),
}

CHILD = r"""
import json, resource, sys, time
from refrender.scene.config import Config
from refrender.scene.frame.animation import Animation
from refrender.scene.generate.assets import build_assets
from refrender.scene.render import Scene
cfg = Config(**json.loads(sys.argv[1]))
what, size, steps = sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
Scene(Config(**{"winSize": 8, "rocksNum": 0, "sClustersNum": 0})).render(frame=0)  # load the compiled pipeline
t = time.perf_counter()
if what == "simulate":
    assets = build_assets(cfg)
    t = time.perf_counter()
    Animation(cfg, assets).at(steps)
elif what == "assets":
    build_assets(cfg)
else:
    Scene(cfg).render(frame=0, size=None if "winSize" in json.loads(sys.argv[1]) else size)
print(json.dumps({"seconds": time.perf_counter() - t,
                  "rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0}))
"""


def run_once(cfg: dict, what: str, size: int, steps: int = STEPS) -> dict:
    out = subprocess.run([sys.executable, "-c", CHILD, json.dumps(cfg), what, str(size), str(steps)],
                         capture_output=True, text=True)
    if out.returncode != 0:
        raise SystemExit(f"measure_limits: a case failed ({json.dumps(cfg)}):\n{out.stderr.strip()}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def run_best(cfg: dict, what: str, size: int, repeats: int, steps: int = STEPS) -> dict:
    """The smallest time and peak memory of ``repeats`` runs."""
    runs = [run_once(cfg, what, size, steps) for _ in range(repeats)]
    return {"seconds": min(r["seconds"] for r in runs), "rss_mib": min(r["rss_mib"] for r in runs)}


def stated() -> dict:
    """What limits.py states for each measured unit: {unit: (bytes or None, us)}."""
    from refrender.scene.config import limits
    out = {k: v for k, v in limits.COSTS.items()}
    fixed, per_bubble, per_ray = limits.STEP_US
    out.update({"step": (None, fixed), "step per bubble": (None, per_bubble), "step per ray": (None, per_ray),
                "step per bubble with a current": (None, per_bubble + limits.CURRENT_STEP_US),
                "1000 rocks that just fit": (None, limits.ROCKS_FULL_S * 1e6)})
    return out


def costs(cases: dict) -> dict:
    """Per unit: the largest measured bytes and us over its cases, beside the stated figures."""
    said = stated()
    out = {}
    for name, got in cases.items():
        unit, measures = CASES[name][3], CASES[name][4].split()
        row = out.setdefault(unit, {"cases": []})
        row["cases"].append(name)
        for key, field, index in (("bytes", "bytes_per_unit", 0), ("us", "us_per_unit", 1)):
            if key in measures:
                row[f"measured_{key}"] = max(row.get(f"measured_{key}", 0.0), got[field])
                stated_value = said[unit][index]
                row[f"stated_{key}"] = stated_value
                if stated_value is not None and row[f"measured_{key}"] > 0:
                    row[f"ratio_{key}"] = round(stated_value / row[f"measured_{key}"], 2)
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--only", nargs="*", default=None, metavar="CASE", help=f"cases among {', '.join(CASES)}")
    p.add_argument("--size", type=int, default=32, help="the frame size of the render cases (default 32)")
    p.add_argument("--repeats", type=int, default=3, help="runs of each config; the smallest figures count")
    args = p.parse_args(argv)
    names = args.only or list(CASES)
    unknown = [n for n in names if n not in CASES]
    if unknown:
        p.error(f"unknown case {unknown[0]}; expected one of {', '.join(CASES)}")
    head = dict(machine(), load_before=round(os.getloadavg()[0], 2), size=args.size, repeats=args.repeats)
    bases, cases = {}, {}
    for name in names:
        changes, units, what, _unit, _measures, own_base = CASES[name]
        base_cfg = dict(BASE, **(own_base or {}))
        key = (what, json.dumps(base_cfg, sort_keys=True))
        if key not in bases:
            bases[key] = run_best(base_cfg, what, args.size, args.repeats)
        steps = SIM_STEP_STEPS if name == "sim_step" else STEPS
        base, got = bases[key], run_best(dict(BASE, **changes), what, args.size, args.repeats, steps)
        subtract = 0.0 if name == "sim_step" else base["seconds"]  # sim_step: the whole step
        cases[name] = {"units": units, "seconds": round(got["seconds"], 4), "base_seconds": round(base["seconds"], 4),
                       "rss_mib": round(got["rss_mib"], 1),
                       "bytes_per_unit": round(max(0.0, got["rss_mib"] - base["rss_mib"]) * 2 ** 20 / units, 2),
                       "us_per_unit": round(max(0.0, got["seconds"] - subtract) * 1e6 / units, 4)}
        print(f"measure_limits: {name} {cases[name]}", file=sys.stderr, flush=True)
    head["load_after"] = round(os.getloadavg()[0], 2)
    print(json.dumps({"machine": head, "cases": cases, "costs": costs(cases)}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
