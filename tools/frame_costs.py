"""What one frame costs at each size, serially: the figures docs/distributed.md's model
rests on; a script, not a test. Prints one JSON object.

    PYTHONPATH=. python tools/frame_costs.py [--sizes 64,256,512,1024] [--repeat 5]

Per size, with the default config in this process (the pipeline on all cores, numba's
cache warm after a first warm-up frame): static_s (the G-buffer pass, once per size and
config: the median of --repeat fresh passes), frame_s (one frame with the G-buffer
cached: the final and animated passes, frames 1, 2, ... so that the animation steps;
median), png_s (encoding that frame as refrender render writes it: RGB, zlib level 6;
median) and png_bytes. Also the assets' build (assets_s, once per config) and the
machine's load average before and after."""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time


def median_time(repeat: int, fn) -> float:
    times = []
    for k in range(repeat):
        t = time.perf_counter()
        fn(k)
        times.append(time.perf_counter() - t)
    return round(statistics.median(times), 4)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--sizes", default="64,256,512,1024", help="image sizes in pixels (default 64,256,512,1024)")
    p.add_argument("--repeat", type=int, default=5, help="timed runs per figure, for the median (default 5)")
    args = p.parse_args(argv)
    from refrender.scene.config import load_config
    from refrender.scene.frame import passes
    from refrender.scene.generate.assets import build_assets
    from refrender.scene.output import png_bytes, window_image
    from refrender.scene.render import Scene

    load_start = os.getloadavg()[0]
    cfg = load_config()
    t = time.perf_counter()
    assets = build_assets(cfg)
    assets_s = round(time.perf_counter() - t, 3)
    scene = Scene(cfg, assets)
    out = []
    for size in (int(s) for s in args.sizes.split(",")):
        scene.render(0, size=size)                                   # warm-up: loads the kernels
        static_s = median_time(args.repeat, lambda k: passes.gbuffer_pass(scene, size))
        frame_s = median_time(args.repeat, lambda k: scene.render(1 + k, size=size))
        image = window_image(scene.render(0, size=size))
        png_s = median_time(args.repeat, lambda k: png_bytes(image))
        out.append({"size": size, "static_s": static_s, "frame_s": frame_s, "png_s": png_s,
                    "png_bytes": len(png_bytes(image))})
    print(json.dumps({"cores": os.cpu_count(), "assets_s": assets_s, "sizes": out,
                      "load_average_start": load_start, "load_average_end": os.getloadavg()[0]}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
