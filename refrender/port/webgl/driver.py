"""The WebGL2 port's Python driver: Chromium, headless, through Playwright, renders every
stage with port.js and the GLSL ES 3.00 files of shaders/ (docs/porting.md, "The WebGL2 port").

    arrays, gl_info, notes = webgl_stages(cfg, 48, frame=10, yaw=0, pitch=-15, select=layout.stages(),
                                          angle="gl-egl")

The page gets exactly the public formats: the asset bundle (assets.json + assets.npz, as
`refrender assets` writes them) and the frame's inputs (frame_K.json + frame_K.npz, as
`refrender port inputs` writes them), served from memory by a Playwright route on an
origin that does not resolve (http://refrender-port.invalid/): every request the page
makes is answered here or aborted, so nothing reaches any network. The page POSTs the
read-back (port.js packResult); depth arrives as the floats texelFetch returned, turned
into DEPTH24 integers by depth24_from_float.
"""

from __future__ import annotations

import json
import os
import re
import time
from importlib import resources
from types import SimpleNamespace
from urllib.parse import urlsplit

import numpy as np

from refrender.errors import UserError
from refrender.port.webgl import ANGLE_BACKENDS, ANGLE_FLAGS, BROWSER_ENV, CHROMIUM, DEFAULT_TIMEOUT

ORIGIN = "http://refrender-port.invalid"
BASE_FLAGS = ["--headless", "--no-sandbox", "--disable-background-networking", "--disable-component-update",
              "--disable-sync", "--no-first-run", "--disable-extensions", "--disable-default-apps"]
DEPTH24_MAX = 2 ** 24 - 1
_MIME = {".html": "text/html", ".js": "text/javascript", ".json": "application/json"}


def shipped_shaders() -> dict:
    """name -> text of the shipped GLSL ES 3.00 files (package data)."""
    folder = resources.files(__package__).joinpath("shaders")
    return {p.name: p.read_text(encoding="utf-8") for p in folder.iterdir() if p.is_file()}


def read_shaders(folder) -> dict:
    """The ES 3.00 files of a folder (what `refrender port shaders --backend webgl` writes), checked
    against the shipped names."""
    from pathlib import Path

    folder = Path(folder)
    out = {}
    for name in sorted(shipped_shaders()):
        path = folder / name
        try:
            out[name] = path.read_text(encoding="utf-8")
        except FileNotFoundError:
            raise UserError(f"{path}: no such GLSL ES file (the WebGL2 port needs "
                            f"{', '.join(sorted(shipped_shaders()))})") from None
        except (OSError, UnicodeDecodeError) as exc:
            raise UserError(f"{path}: cannot read it as UTF-8 text ({exc})") from None
    return out


def find_browser(explicit: str | None = None) -> str:
    """The Chromium to run: `explicit`, else $REFRENDER_BROWSER, else the first of CHROMIUM."""
    chosen = explicit or os.environ.get(BROWSER_ENV)
    if chosen:
        if not os.access(chosen, os.X_OK):
            raise UserError(f"{chosen}: not an executable Chromium (from {'--browser' if explicit else '$' + BROWSER_ENV})")
        return chosen
    for path in CHROMIUM:
        if os.access(path, os.X_OK):
            return path
    raise UserError(f"the WebGL2 port needs Chromium: none at {' or '.join(CHROMIUM)} (Debian: apt-get install "
                    f"chromium-headless-shell), or name one with --browser or ${BROWSER_ENV}")


def depth24_from_float(values, calibration_k=None, calibration_values=None):
    """DEPTH24 integers k from the floats texelFetch returned for a DEPTH_COMPONENT24 texture.

    With a calibration (texelFetch of known k, port.js depthCalibration), a value whose bits
    equal the calibrated value of exactly one k is that k: exact whatever the sampler's
    conversion is, as long as it is deterministic. Any other value d gives round(d * (2^24 - 1))
    in float64: exact when d is k / (2^24 - 1) correctly rounded to float32 (the float64
    product is exact, and within 0.5 of k: tests/port/test_webgl.py checks every k).
    Returns (k as uint32, {"calibrated": n, "rounded": n, "ambiguous": n}).
    """
    v = np.ascontiguousarray(values, np.float32)
    k = np.clip(np.rint(v.astype(np.float64) * float(DEPTH24_MAX)), 0, DEPTH24_MAX).astype(np.uint32)
    hit = np.zeros(v.shape, bool)
    ambiguous = 0
    if calibration_k is not None and len(calibration_k):
        bits = np.ascontiguousarray(calibration_values, np.float32).view(np.uint32)
        ks = np.asarray(calibration_k, np.uint32)
        uniq, first, counts = np.unique(bits, return_index=True, return_counts=True)
        vb = v.view(np.uint32)
        pos = np.minimum(np.searchsorted(uniq, vb), len(uniq) - 1)
        found = uniq[pos] == vb
        hit = found & (counts[pos] == 1)
        ambiguous = int(np.count_nonzero(found & (counts[pos] > 1)))
        k[hit] = ks[first[pos[hit]]]
    return k, {"calibrated": int(np.count_nonzero(hit)), "rounded": int(v.size - np.count_nonzero(hit)),
               "ambiguous": ambiguous}


def _unpack(body: bytes):
    """port.js packResult's message -> (gl info, {name: 1-D array})."""
    head = int.from_bytes(body[:4], "little")
    header = json.loads(body[4:4 + head].decode("utf-8"))
    at = 4 + head
    out = {}
    for e in header["entries"]:
        dtype = np.dtype(e["dtype"])
        n = int(e["length"]) * dtype.itemsize
        out[e["name"]] = np.frombuffer(body, dtype, int(e["length"]), at).copy()
        at += n + (-n) % 4
    return header["gl"], out


def _files(cfg, frame, yaw, pitch, shaders):
    """path -> (bytes, content type) of everything the harness page may fetch."""
    from refrender.port.inputs import frame_inputs
    from refrender.scene.frame.animation import Animation
    from refrender.scene.generate.assets import _npz_bytes, build_assets, bundle_files

    assets = build_assets(cfg)
    bundle = bundle_files(assets)
    arrays, doc = frame_inputs(cfg, assets, Animation(cfg, assets), frame, yaw, pitch, cfg.winSize)
    stem = f"frame_{frame:05d}"
    here = resources.files(__package__)
    files = {"/harness.html": (here.joinpath("harness.html").read_bytes(), _MIME[".html"]),
             "/port.js": (here.joinpath("port.js").read_bytes(), _MIME[".js"]),
             "/bundle/assets.json": (bundle["assets.json"], _MIME[".json"]),
             "/bundle/assets.npz": (bundle["assets.npz"], "application/octet-stream"),
             f"/inputs/{stem}.json": ((json.dumps(doc, indent=1) + "\n").encode("utf-8"), _MIME[".json"]),
             f"/inputs/{stem}.npz": (_npz_bytes(arrays), "application/octet-stream")}
    for name, text in shaders.items():
        files[f"/shaders/{name}"] = (text.encode("utf-8"), "text/plain")
    return files


def _outside_any_event_loop(work):
    """work() on this thread, or on a thread of its own when an asyncio loop runs on this one
    (a notebook, or a Playwright the caller started: Playwright's sync API refuses to start
    inside a running loop)."""
    import asyncio

    try:
        asyncio.get_running_loop()
    except RuntimeError:
        return work()
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(1, thread_name_prefix="refrender-webgl") as pool:
        return pool.submit(work).result()


def read_back(cfg, size: int, frame: int, yaw: float, pitch: float, names, angle: str = "swiftshader",
              browser: str | None = None, shaders=None, timeout: float = DEFAULT_TIMEOUT, advance=None):
    """What the page POSTs for the stages `names`: (gl info, {name: 1-D array}, the browser's
    path, its version). Depth stages are the floats texelFetch returned; the calibration's
    two entries come with them (port.js). The gl info's "refused_requests" lists what the page
    asked for beyond the served files (refused: aborted, or 404 on the origin)."""
    advance = advance or (lambda note="": None)
    if angle not in ANGLE_FLAGS:
        raise UserError(f"--angle {angle}: expected one of {', '.join(ANGLE_BACKENDS)}")
    try:
        from playwright.sync_api import Error as PlaywrightError
        from playwright.sync_api import sync_playwright
    except ImportError:
        raise UserError("the WebGL2 port needs the playwright package, which is not installed: pip install "
                        "playwright (its own browser download is not needed)") from None
    path = find_browser(browser)
    texts = shipped_shaders() if shaders is None else read_shaders(shaders)
    size = int(size)
    files = _files(cfg, frame, yaw, pitch, texts)
    advance("inputs")
    state = {"result": None, "error": None, "refused": []}

    def handle(route):
        request = route.request
        parts = urlsplit(request.url)
        if f"{parts.scheme}://{parts.netloc}" != ORIGIN:
            state["refused"].append(request.url[:200])
            return route.abort("blockedbyclient")
        if request.method == "POST" and parts.path in ("/result", "/error"):
            body = request.post_data_buffer or b""
            if parts.path == "/result":
                state["result"] = body
            else:
                state["error"] = body.decode("utf-8", "replace")
            return route.fulfill(status=204, body=b"")
        if request.method == "GET" and parts.path in files:
            body, kind = files[parts.path]
            return route.fulfill(status=200, body=body, content_type=kind)
        state["refused"].append(request.url[:200])
        return route.fulfill(status=404, body=b"not found", content_type="text/plain")

    console = []
    deadline = time.monotonic() + float(timeout)

    def left_ms():
        return 1000 * max(deadline - time.monotonic(), 1.0)

    def too_slow():
        return UserError(f"the WebGL2 port did not finish within {timeout:g} s (--timeout)"
                         + (f"; the page said: {console[-1]}" if console else ""))

    def drive():
        with sync_playwright() as pw:
            try:
                chromium = pw.chromium.launch(executable_path=path, args=BASE_FLAGS + ANGLE_FLAGS[angle],
                                              timeout=left_ms())
            except PlaywrightError as exc:
                raise UserError(f"{path} did not start: {str(exc).strip().splitlines()[0]}") from None
            try:
                page = chromium.new_page(viewport={"width": 64, "height": 64})
                page.route("**/*", handle)
                page.on("pageerror", lambda exc: console.append(str(exc)))
                page.on("console", lambda msg: console.append(msg.text) if msg.type == "error" else None)
                query = f"size={size}&frame={int(frame)}&stages={','.join(names)}"
                page.goto(f"{ORIGIN}/harness.html?{query}", timeout=left_ms())
                while state["result"] is None and state["error"] is None:
                    if time.monotonic() > deadline:
                        raise too_slow()
                    page.wait_for_timeout(50)
                return chromium.version
            except PlaywrightError as exc:
                if time.monotonic() > deadline:
                    raise too_slow() from None
                raise UserError(f"{path}: the page of the WebGL2 port broke off: {str(exc).strip().splitlines()[0]}") from None
            finally:
                chromium.close()
    version = _outside_any_event_loop(drive)
    if state["error"] is not None:
        # name each shader file as the user knows it: in --shaders DIR, or the shipped one
        where = (lambda name: os.path.join(str(shaders), name)) if shaders is not None else \
            (lambda name: f"refrender/port/webgl/shaders/{name}")
        message = re.sub(r"(?<![\w/.])([\w.-]+\.(?:vert|frag|glsl)):(\d+): error:",
                         lambda m: f"{where(m.group(1))}:{m.group(2)}: error:", state["error"])
        raise UserError(f"the WebGL2 port failed in {os.path.basename(path)} (ANGLE {angle}): {message}")
    info, raw = _unpack(state["result"])
    info["refused_requests"] = state["refused"]
    return info, raw, path, version


def webgl_stages(cfg, size: int, frame: int, yaw: float, pitch: float, select, angle: str = "swiftshader",
                 browser: str | None = None, shaders=None, timeout: float = DEFAULT_TIMEOUT, advance=None):
    """Render the selected stages (layout.Stage list) in headless Chromium with the WebGL2 port.

    Returns (arrays in the exchange layout, a twin-like object for run.json's gl (renderer,
    version, vendor, subpixel_bits), notes for run.json's provenance). shaders: a folder of
    ES 3.00 files (None: the shipped ones). timeout: seconds for the whole page."""
    advance = advance or (lambda note="": None)
    size = int(size)
    info, raw, path, version = read_back(cfg, size, frame, yaw, pitch, [s.name for s in select], angle, browser,
                                         shaders, timeout, advance)
    advance("read-back")
    arrays = {}
    depth_notes = {"calibrated": 0, "rounded": 0, "ambiguous": 0}
    cal_k, cal_v = raw.get("calibration/depth24_k"), raw.get("calibration/depth24_value")
    for s in select:
        data = raw[s.name]
        if s.fmt == "depth24":
            k, notes = depth24_from_float(data.reshape(size, size), cal_k, cal_v)
            arrays[s.name] = k
            for key in depth_notes:
                depth_notes[key] += notes[key]
        else:
            arrays[s.name] = np.ascontiguousarray(data.reshape(size, size, 4))
    twin = SimpleNamespace(renderer=info["GL_RENDERER"], version=info["GL_VERSION"], vendor=info.get("GL_VENDOR"),
                           subpixel_bits=info.get("GL_SUBPIXEL_BITS"))
    notes = {"browser": path, "browser_version": version, "angle": angle, "flags": ANGLE_FLAGS[angle],
             "refused_requests": info["refused_requests"],
             "depth_read_back": {"texels": depth_notes, "calibrated_k": 0 if cal_k is None else int(len(cal_k))}}
    return arrays, twin, notes
