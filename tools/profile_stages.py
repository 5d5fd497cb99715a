"""Per-stage profile of the scene's passes: a script, not a test.

    python tools/profile_stages.py [--size 800] [--repeat 5]

Times each pipeline stage that refrender.raster.draw runs for every draw of the
three passes (static G-buffer, final, animated), warm, summed over the pass's draws:
vertex (vertex shading), geometry (the geometry shader, points to strips),
assembly, clip (clipping and the viewport transform), setup (triangle set-up and
culling), bin (tile binning), tiles (coverage, depth test, fragment shading and
writes, on threads: one kernel, so these are not split further here), and
other (what the pass spends outside those stages: uniform packing, Python per draw,
clears). Prints one JSON object: per pass, the median over --repeat of each stage's
seconds and its share of the pass, with the size, thread count and load average.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time
from collections import defaultdict

STAGES = {"shade_vertices": "vertex", "run_geometry": "geometry", "assemble_instances": "assembly",
          "clip_and_project": "clip", "setup_triangles": "setup", "bin_triangles": "bin",
          "parallel_items": "tiles"}


def _instrument(acc):
    """Wrap the stage functions refrender.raster.draw calls, adding their time to acc."""
    from refrender.raster import draw

    def timed(fn, stage):
        def run(*args, **kw):
            t = time.perf_counter()
            try:
                return fn(*args, **kw)
            finally:
                acc[stage] += time.perf_counter() - t
        return run

    for name, stage in STAGES.items():
        setattr(draw, name, timed(getattr(draw, name), stage))


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--size", type=int, default=800)
    p.add_argument("--repeat", type=int, default=5)
    args = p.parse_args(argv)
    import numba

    from refrender.scene.config import load_config
    from refrender.scene.frame import passes
    from refrender.scene.render import Scene

    load_start = os.getloadavg()[0]
    scene = Scene(load_config().replace(winSize=args.size))
    scene.render(frame=0)                                   # warm-up: everything compiled
    acc = defaultdict(float)
    _instrument(acc)
    runs = defaultdict(list)
    for k in range(args.repeat):
        frame = 10 + k
        for name, fn in (("static", lambda: passes.gbuffer_pass(scene, args.size)),
                         ("final", lambda: passes.final_pass(scene, g, frame, 0.0, -10.0, args.size)),
                         ("animated", lambda: passes.animated_pass(scene, fb, g, frame, 0.0, -10.0))):
            acc.clear()
            t = time.perf_counter()
            out = fn()
            total = time.perf_counter() - t
            if name == "static":
                g = out[0]
            elif name == "final":
                fb = out[0]
            row = dict(acc, total=total)
            row["other"] = total - sum(acc.values())
            runs[name].append(row)
    result = {"size": args.size, "repeat": args.repeat, "numba_threads": numba.get_num_threads(),
              "load_average_start": round(load_start, 2), "passes": {}}
    for name, rows in runs.items():
        keys = sorted({k for r in rows for k in r}, key=lambda k: (k == "total", k == "other", k))
        med = {k: statistics.median(r.get(k, 0.0) for r in rows) for k in keys}
        result["passes"][name] = {"seconds": {k: round(v, 4) for k, v in med.items()},
                                  "share": {k: round(v / med["total"], 3) for k, v in med.items() if k != "total"}}
    result["load_average_end"] = round(os.getloadavg()[0], 2)
    print(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
