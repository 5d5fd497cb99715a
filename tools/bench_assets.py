"""Benchmark of the asset generators; prints JSON.

    python tools/bench_assets.py            (refrender installed, or PYTHONPATH=.)

Times (seconds, wall clock, best of --repeat warm runs after one warm-up that
also loads or compiles the numba cache):
- build_assets for the default config, and for textureWHD=128, pointsNum=70;
- the 128^3 caustics texture alone with the k-d tree (the < 1 s target);
- the brute-force loop on a smaller cube, extrapolated to 128^3 by the texel count
  (both loops are linear in texels for a fixed pointsNum);
- for comparison, the plain use of the tree: cKDTree.query(k=2) for every texel
  centre (what refrender does instead: one tree query per 8^3 block, then numba).
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np


def best_of(repeat, fn):
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def query_every_texel(whd: int, count: int) -> None:
    from scipy.spatial import cKDTree

    from refrender.scene.generate import voronoi
    points = voronoi.voronoi_points(np.random.default_rng(1), count, whd)
    c = np.arange(whd) + 0.5
    k, j, i = np.meshgrid(c, c, c, indexing="ij")
    cKDTree(points, boxsize=whd).query(np.stack([i.ravel(), j.ravel(), k.ravel()], axis=1), k=2, workers=-1)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--brute-whd", type=int, default=64, help="cube edge for the brute-force timing")
    args = parser.parse_args()

    start = time.perf_counter()
    from refrender.scene.generate.assets import build_assets
    from refrender.scene.config import Config
    from refrender.scene.generate import voronoi
    cfg = Config()
    build_assets(cfg)
    first = time.perf_counter() - start

    big = cfg.replace(textureWHD=128, pointsNum=70)
    build_assets(big)
    rng = lambda: np.random.default_rng(1)  # noqa: E731
    voronoi.caustics_texture(rng(), 8, 70, brute=True)
    small = args.brute_whd
    brute = best_of(args.repeat, lambda: voronoi.caustics_texture(rng(), small, 70, brute=True))
    kd_small = best_of(args.repeat, lambda: voronoi.caustics_texture(rng(), small, 70))
    result = {
        "cpus": os.cpu_count(),
        "numba_threads": int(os.environ.get("NUMBA_NUM_THREADS", os.cpu_count())),
        "first_build_default_s (imports + numba cache load or compile)": round(first, 3),
        "build_assets_default_s": round(best_of(args.repeat, lambda: build_assets(cfg)), 3),
        "build_assets_whd128_points70_s": round(best_of(args.repeat, lambda: build_assets(big)), 3),
        "voronoi_128_kdtree_s": round(best_of(args.repeat, lambda: voronoi.caustics_texture(rng(), 128, 70)), 3),
        f"voronoi_{small}_kdtree_s": round(kd_small, 4),
        f"voronoi_{small}_brute_s": round(brute, 4),
        "voronoi_128_brute_extrapolated_s": round(brute * (128 / small) ** 3, 3),
        "voronoi_128_kdtree_query_every_texel_s": round(best_of(args.repeat, lambda: query_every_texel(128, 70)), 3),
    }
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
