"""Frame rate and memory of `refrender serve`: a script, not a test.

    python tools/bench_serve.py [--sizes 256,512,800] [--views 12] [--frame 0]
    python tools/bench_serve.py --rss [--sizes 128,192,...,800] [--repeat 2] [--cache-mib 256]
    python tools/bench_serve.py --browser [--sizes 256,512] [--seconds 10]

A view change (a new yaw, as a drag makes) re-runs the final and animated passes on the
cached G-buffer and encodes the PNG. Per size, after a warm-up request that renders the
G-buffer: render_ms (Scene.render), png_ms (the app's PNG encoding), app_fps (whole
requests through refrender.web.app.App.handle, no socket) and http_fps (the same requests
through the HTTP server on loopback, urllib as the client); rgba_ms and the rgba_ fps the same
with format=rgba, the raw pixels the page asks for while dragging. Medians over --views
different yaws. Prints one JSON object, with the load average before and after.

With --browser, the page itself in Chromium (tests/browser.py's, driven by Playwright) on a
`refrender serve` subprocess: per size, --seconds of dragging (the mouse held down on the view
and moved in many small steps, as fast as Playwright sends them: STEPS pointer
events a call), then images_per_s (images
drawn per second, the page's data-rendered count), page_counter (the median of the header's
own "N images/s" readings), moves_per_s, and per image, medians from the page's Resource
Timing: queue_ms (fetch to request sent), server_ms (request sent to first byte: render and
encoding), transfer_ms, draw_ms (last byte to drawn) and cycle_ms (fetch to drawn), and how
many requests opened a new connection (keep-alive: 0).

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


# before the page's script: keep every Resource Timing entry, note when each image is drawn
BROWSER_INIT = """
performance.setResourceTimingBufferSize(100000);
window.benchDrawn = [];
document.addEventListener('DOMContentLoaded', () => new MutationObserver(() => window.benchDrawn.push(performance.now()))
  .observe(document.body, {attributes: true, attributeFilter: ['data-rendered']}));
"""
STEPS = 4   # pointer events per Playwright call: one call a round trip, about 30 a second here
TIMINGS = """performance.getEntriesByType('resource').filter(e => e.name.includes('api/image'))
  .map(e => [e.startTime, e.requestStart, e.responseStart, e.responseEnd, e.connectEnd > e.connectStart])"""


def drag(page, seconds: float) -> dict:
    """Drag the view for `seconds` (module doc): the rates and the per-image medians."""
    box = page.locator("#view").bounding_box()
    cx, cy = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    page.mouse.move(cx, cy)
    page.mouse.down()
    page.evaluate("performance.clearResourceTimings(); window.benchDrawn = []")
    first, start, moves, counter = int(page.evaluate("document.body.dataset.rendered")), time.perf_counter(), 0, []
    while time.perf_counter() - start < seconds:
        moves += 1
        phase = moves % 100 / 50   # back and forth 150 px, 6 px a call in STEPS events, a little up and down
        page.mouse.move(cx + 150 * (phase - 1 if phase < 1 else 1 - phase), cy + 20 * (moves % 10 / 5 - 1),
                        steps=STEPS)
        if moves % 10 == 0:
            counter.append(float(page.evaluate("document.getElementById('status').textContent")
                                 .split("px")[-1].split()[0]))
    last, took = int(page.evaluate("document.body.dataset.rendered")), time.perf_counter() - start
    entries, drawn = page.evaluate(TIMINGS), page.evaluate("window.benchDrawn")
    page.mouse.up()
    rows = [(e, next(d for d in drawn if d >= e[3])) for e in entries if drawn and drawn[-1] >= e[3]]

    def ms(values):
        return round(statistics.median(values), 1) if values else None

    return {"images_per_s": round((last - first) / took, 1), "page_counter": ms(counter),
            "moves_per_s": round(moves * STEPS / took, 1), "requests": len(entries),
            "new_connections": sum(e[4] for e in entries), "queue_ms": ms([e[1] - e[0] for e, _ in rows]),
            "server_ms": ms([e[2] - e[1] for e, _ in rows]), "transfer_ms": ms([e[3] - e[2] for e, _ in rows]),
            "draw_ms": ms([d - e[3] for e, d in rows]), "cycle_ms": ms([d - e[0] for e, d in rows])}


def browser_bench(sizes: list[int], seconds: float, config: str | None, cache_mib: int | None) -> dict:
    """The page in Chromium on a `refrender serve` subprocess, dragged at each size (module doc)."""
    import subprocess
    import sys

    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))   # this checkout's refrender serves
    sys.path.insert(0, os.path.join(root, "tests"))
    from browser import ARGS, find_browser
    from playwright.sync_api import sync_playwright

    command = [sys.executable, "-m", "refrender", "serve", "--port", "0"] + (["--config", config] if config else []) \
        + (["--cache-mib", str(cache_mib)] if cache_mib else [])
    server = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True,
                              cwd=root)
    out = {"load_average_start": os.getloadavg()[0], "cpus": os.cpu_count(), "sizes": {}}
    try:
        url = server.stdout.readline().split()[2]   # "refrender serve: http://127.0.0.1:PORT/ (Ctrl-C ...)"
        with sync_playwright() as playwright:
            chromium = playwright.chromium.launch(executable_path=find_browser(), args=ARGS)
            context = chromium.new_context(viewport={"width": 1280, "height": 900})
            context.add_init_script(BROWSER_INIT)
            page = context.new_page()
            page.goto(url)
            for size in sizes:
                page.select_option("#size", str(size))
                page.wait_for_function(f"document.body.dataset.size === '{size}'", timeout=120000)
                page.wait_for_timeout(1500)   # the G-buffer of the size, and a first image
                out["sizes"][size] = drag(page, seconds)
            chromium.close()
    finally:
        server.terminate()
        server.wait()
    out["load_average_end"] = os.getloadavg()[0]
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default=None, help="comma-separated (default 256,512,800; with --rss 128 to 800 "
                    "in steps of 64)")
    ap.add_argument("--views", type=int, default=12)
    ap.add_argument("--frame", type=int, default=0)
    ap.add_argument("--rss", action="store_true", help="measure memory under a sweep of sizes, not speed")
    ap.add_argument("--repeat", type=int, default=2, help="with --rss: sweeps (default 2)")
    ap.add_argument("--cache-mib", type=int, default=None, help="the cache's budget (default: serve's, 256)")
    ap.add_argument("--config", default=None, help="scene config file (default: the shipped default)")
    ap.add_argument("--browser", action="store_true", help="drag the page in Chromium instead (module doc)")
    ap.add_argument("--seconds", type=float, default=10.0, help="with --browser: of dragging per size (default 10)")
    args = ap.parse_args()
    sizes = [int(s) for s in (args.sizes or ("128,192,256,320,384,448,512,576,640,704,768,800" if args.rss
                                              else "256,512" if args.browser else "256,512,800")).split(",")]
    if args.browser:   # the page on a server of its own: nothing of refrender in this process
        print(json.dumps(browser_bench(sizes, args.seconds, args.config, args.cache_mib), indent=1))
        return
    from refrender.scene.config import load_config   # first: refrender points numba at its cache (jitcache)
    from refrender.web.app import CACHE_MIB, App, png, rgba
    from refrender.web.server import make_server

    import numba

    app = App(load_config(args.config), cache_bytes=(args.cache_mib or CACHE_MIB) << 20)
    if args.rss:
        print(json.dumps(rss_sweep(app, sizes, args.repeat)))
        return
    server = make_server(app, "127.0.0.1", 0)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    base = f"http://127.0.0.1:{server.server_address[1]}"
    out = {"load_average_start": os.getloadavg()[0], "numba_threads": numba.get_num_threads(), "sizes": {}}
    for size in sizes:
        def target(k, size=size, extra=""):
            return (f"/api/image?view=frame&frame={args.frame}&size={size}&yaw={(k * 7.25) % 360 - 180:.2f}"
                    f"&pitch=-10{extra}")
        warm = time.perf_counter()
        assert app.handle("GET", target(0))[0] == 200
        warm_s = time.perf_counter() - warm
        image = app.scene.render(args.frame, 10.0, -10.0, size)[..., :3]   # the app sends RGB
        render_s = median_s(lambda k: app.scene.render(args.frame, k * 7.25 - 180, -10.0, size), args.views)
        png_s = median_s(lambda k: png(image), args.views)
        app_s = median_s(lambda k: app.handle("GET", target(k + 1)), args.views)
        http_s = median_s(lambda k: urllib.request.urlopen(base + target(k + 2)).read(), args.views)
        rgba_s = median_s(lambda k: rgba(image), args.views)
        app_rgba_s = median_s(lambda k: app.handle("GET", target(k + 3, extra="&format=rgba")), args.views)
        http_rgba_s = median_s(lambda k: urllib.request.urlopen(base + target(k + 4, extra="&format=rgba")).read(),
                               args.views)
        out["sizes"][size] = {"first_request_s": round(warm_s, 2), "render_ms": round(render_s * 1e3, 1),
                              "png_ms": round(png_s * 1e3, 1), "app_fps": round(1 / app_s, 1),
                              "http_fps": round(1 / http_s, 1), "rgba_ms": round(rgba_s * 1e3, 2),
                              "app_fps_rgba": round(1 / app_rgba_s, 1), "http_fps_rgba": round(1 / http_rgba_s, 1)}
    server.shutdown()
    out["load_average_end"] = os.getloadavg()[0]
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
