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

Timed this way the stages run one after another: each draw's tile stage is run to its
end inside the draw (raster.overlapped() would otherwise leave it running while the
next draw is set up, and its time would land in whichever stage finishes it). The
pass as it runs, overlapped and not instrumented, is `overlapped_s`, timed in the same
rounds.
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
          "run_items": "tiles"}


def _instrument(acc):
    """Wrap the stage functions refrender.raster.draw calls, adding their time to acc;
    returns a function that takes the wrappers out again."""
    from refrender.raster import draw
    from refrender.raster.engine import overlap

    def timed(fn, stage):
        def run(*args, **kw):
            if stage == "tiles":
                kw["wait"] = True             # to its end here: its own time
            t = time.perf_counter()
            try:
                return fn(*args, **kw)
            finally:
                acc[stage] += time.perf_counter() - t
        return run

    saved = {}
    for name, stage in STAGES.items():
        owner = overlap if name == "run_items" else draw
        saved[name] = (owner, getattr(owner, name))
        setattr(owner, name, timed(getattr(owner, name), stage))
    return lambda: [setattr(owner, name, fn) for name, (owner, fn) in saved.items()]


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
    runs = defaultdict(list)
    for k in range(args.repeat):
        frame = 10 + k
        for instrumented in (True, False):
            remove = _instrument(acc) if instrumented else None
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
                if instrumented:
                    row = dict(acc, total=total)
                    row["other"] = total - sum(acc.values())
                    runs[name].append(row)
                else:
                    runs[name][-1]["overlapped_s"] = total
            if remove:
                remove()
    result = {"size": args.size, "repeat": args.repeat, "numba_threads": numba.get_num_threads(),
              "load_average_start": round(load_start, 2), "passes": {}}
    for name, rows in runs.items():
        keys = sorted({k for r in rows for k in r} - {"overlapped_s"}, key=lambda k: (k == "total", k == "other", k))
        med = {k: statistics.median(r.get(k, 0.0) for r in rows) for k in keys}
        result["passes"][name] = {"seconds": {k: round(v, 4) for k, v in med.items()},
                                  "share": {k: round(v / med["total"], 3) for k, v in med.items() if k != "total"},
                                  "overlapped_s": round(statistics.median(r["overlapped_s"] for r in rows), 4)}
    result["load_average_end"] = round(os.getloadavg()[0], 2)
    print(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
