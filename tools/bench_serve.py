"""Frame rate of `refrender serve` for a view change: a script, not a test.

    python tools/bench_serve.py [--sizes 256,512,800] [--views 12] [--frame 0]

A view change (a new yaw, as a drag makes) re-runs the final and animated passes on the
cached G-buffer and encodes the PNG. Per size, after a warm-up request that renders the
G-buffer: render_ms (Scene.render), png_ms (the app's PNG encoding), app_fps (whole
requests through refrender.web.app.App.handle, no socket) and http_fps (the same requests
through the HTTP server on loopback, urllib as the client). Medians over --views
different yaws. Prints one JSON object, with the load average before and after.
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


def main() -> None:
    import numba

    from refrender.scene.config import load_config
    from refrender.web.app import App, png
    from refrender.web.server import make_server

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="256,512,800")
    ap.add_argument("--views", type=int, default=12)
    ap.add_argument("--frame", type=int, default=0)
    args = ap.parse_args()
    app = App(load_config())
    server = make_server(app, "127.0.0.1", 0)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    base = f"http://127.0.0.1:{server.server_address[1]}"
    out = {"load_average_start": os.getloadavg()[0], "numba_threads": numba.get_num_threads(), "sizes": {}}
    for size in (int(s) for s in args.sizes.split(",")):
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
