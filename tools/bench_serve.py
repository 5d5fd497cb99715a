"""Frame rate and memory of `refrender serve`: a script, not a test.

    python tools/bench_serve.py [--sizes 256,512,800] [--views 12] [--frame 0]
    python tools/bench_serve.py --rss [--sizes 128,192,...,800] [--repeat 2] [--cache-mib 256]

A view change (a new yaw, as a drag makes) re-runs the final and animated passes on the
cached G-buffer and encodes the PNG. Per size, after a warm-up request that renders the
G-buffer: render_ms (Scene.render), png_ms (the app's PNG encoding), app_fps (whole
requests through refrender.web.app.App.handle, no socket) and http_fps (the same requests
through the HTTP server on loopback, urllib as the client). Medians over --views
different yaws. Prints one JSON object, with the load average before and after.

With --rss, the process's resident memory instead (Linux, /proc/self/statm) under a sweep
of sizes through App.handle, `--repeat` times: rss_mib_start after the scene is built,
rss_mib_warm after one request at the largest size served, then per request the size, its
status, the RSS and the cache's MiB, and the peaks. The cache holds at most --cache-mib of
G-buffers.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import threading
import time
import urllib.request


def median_s(fn, n: int) -> float:
    times = []
    for k in range(n):
        t = time.perf_counter()
        fn(k)
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def rss_mib() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2 ** 20


def rss_sweep(app, sizes: list[int], repeat: int) -> dict:
    """The RSS while `app` serves `sizes` in order, `repeat` times (module doc)."""
    out = {"rss_mib_start": round(rss_mib(), 1), "cache_mib": app.cache.budget / 2 ** 20, "max_size": app.max_size}
    assert app.handle("GET", f"/api/image?size={min(max(sizes), app.max_size)}")[0] == 200
    out["rss_mib_warm"] = round(rss_mib(), 1)
    steps = []
    for _ in range(repeat):
        for size in sizes:
            status = app.handle("GET", f"/api/image?size={size}")[0]
            steps.append([size, status, round(rss_mib(), 1), round(app.cache.bytes / 2 ** 20, 1)])
    out["steps"] = steps
    out["rss_mib_peak"] = max(s[2] for s in steps)
    out["cache_mib_peak"] = max(s[3] for s in steps)
    return out


def main() -> None:
    from refrender.scene.config import load_config   # first: refrender points numba at its cache (jitcache)
    from refrender.web.app import CACHE_MIB, App, png
    from refrender.web.server import make_server

    import numba

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default=None, help="comma-separated (default 256,512,800; with --rss 128 to 800 "
                    "in steps of 64)")
    ap.add_argument("--views", type=int, default=12)
    ap.add_argument("--frame", type=int, default=0)
    ap.add_argument("--rss", action="store_true", help="measure memory under a sweep of sizes, not speed")
    ap.add_argument("--repeat", type=int, default=2, help="with --rss: sweeps (default 2)")
    ap.add_argument("--cache-mib", type=int, default=CACHE_MIB)
    ap.add_argument("--config", default=None, help="scene config file (default: the shipped default)")
    args = ap.parse_args()
    sizes = [int(s) for s in (args.sizes or ("128,192,256,320,384,448,512,576,640,704,768,800" if args.rss
                                              else "256,512,800")).split(",")]
    app = App(load_config(args.config), cache_bytes=args.cache_mib << 20)
    if args.rss:
        print(json.dumps(rss_sweep(app, sizes, args.repeat)))
        return
    server = make_server(app, "127.0.0.1", 0)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    base = f"http://127.0.0.1:{server.server_address[1]}"
    out = {"load_average_start": os.getloadavg()[0], "numba_threads": numba.get_num_threads(), "sizes": {}}
    for size in sizes:
        def target(k, size=size):
            return f"/api/image?view=frame&frame={args.frame}&size={size}&yaw={(k * 7.25) % 360 - 180:.2f}&pitch=-10"
        warm = time.perf_counter()
        assert app.handle("GET", target(0))[0] == 200
        warm_s = time.perf_counter() - warm
        image = app.scene.render(args.frame, 10.0, -10.0, size)[..., :3]   # the app sends RGB
        render_s = median_s(lambda k: app.scene.render(args.frame, k * 7.25 - 180, -10.0, size), args.views)
        png_s = median_s(lambda k: png(image), args.views)
        app_s = median_s(lambda k: app.handle("GET", target(k + 1)), args.views)
        http_s = median_s(lambda k: urllib.request.urlopen(base + target(k + 2)).read(), args.views)
        out["sizes"][size] = {"first_request_s": round(warm_s, 2), "render_ms": round(render_s * 1e3, 1),
                              "png_ms": round(png_s * 1e3, 1), "app_fps": round(1 / app_s, 1),
                              "http_fps": round(1 / http_s, 1)}
    server.shutdown()
    out["load_average_end"] = os.getloadavg()[0]
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
