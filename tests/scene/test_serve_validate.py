"""refrender serve's "Validate this GPU" page (docs/explain.md): the page in headless Chromium on
SwiftShader renders every stage with the WebGL2 port and shows the server's judgement; the
routes over a real socket refuse a foreign Origin, a body of the wrong size (before reading
it), an unknown size, a second validation while one is judged, and a body that is not
packResult's message; a read-back of refrender's own values is judged bit-identical.

Expected values: the message format is port.js's (packed here by an independent writer of
its documented layout), the files are refrender.port.webgl.driver's (what the headless
harness is handed), the status codes RFC 9110's. The verdict on SwiftShader is not asserted
(it depends on the gpu profile of the day): only that there is one, with its figures."""

import http.client
import json
import os
import struct
import threading
from pathlib import Path

import numpy as np
import pytest

from browser import _unavailable, find_browser

from refrender.scene.frame.driver import Shot

pytestmark = pytest.mark.slow  # the /validate page in Chromium

TIMEOUT = 120.0
N = 48
VIEW = {"size": N, "frame": 10, "yaw": 0.0, "pitch": -15.0}
QUERY = f"size={N}&frame=10&yaw=0&pitch=-15"
SHOTS = os.environ.get("REFRENDER_VALIDATE_SHOTS")   # a folder to keep the screenshots in (else tmp_path)


@pytest.fixture(scope="module")
def served(app):   # app: conftest.py's, one per module
    from refrender.web.server import make_server

    httpd = make_server(app, "127.0.0.1", 0)
    threading.Thread(target=httpd.serve_forever, kwargs={"poll_interval": 0.05}, daemon=True).start()
    yield httpd.server_address[1]
    httpd.shutdown()
    httpd.server_close()


def post(port, target, body=b"", headers=None, length=None, send_body=True):
    """(status, parsed JSON or bytes) of one POST on its own connection; with send_body=False
    only the headers are sent, so an answer proves the body was not waited for."""
    c = http.client.HTTPConnection("127.0.0.1", port, timeout=TIMEOUT)
    length = len(body) if length is None else length
    try:
        c.putrequest("POST", target, skip_accept_encoding=True)
        for name, value in {"Origin": f"http://127.0.0.1:{port}", "Content-Length": str(length),
                            **(headers or {})}.items():
            c.putheader(name, value)
        c.endheaders(body if send_body else None)
        r = c.getresponse()
        data = r.read()
        return r.status, json.loads(data) if r.getheader("Content-Type") == "application/json" else data
    finally:
        c.close()


def get(port, target):
    c = http.client.HTTPConnection("127.0.0.1", port, timeout=TIMEOUT)
    try:
        c.request("GET", target)
        r = c.getresponse()
        return r.status, r.getheader("Content-Type"), r.read()
    finally:
        c.close()


def pack(arrays: dict, gl: dict) -> bytes:
    """port.js packResult's message, written from its comment: uint32 LE header length, the
    UTF-8 JSON header {gl, entries: [{name, dtype, length}]} padded with spaces so that the
    data starts at a multiple of 4, then each entry's bytes, each padded to a multiple of 4."""
    dtypes = {np.dtype(np.uint8): "|u1", np.dtype(np.float32): "<f4", np.dtype(np.uint32): "<u4"}
    entries = [{"name": k, "dtype": dtypes[a.dtype], "length": int(a.size)} for k, a in arrays.items()]
    header = json.dumps({"gl": gl, "entries": entries}).encode("utf-8")
    header += b" " * ((-(4 + len(header))) % 4)
    out = [struct.pack("<I", len(header)), header]
    for a in arrays.values():
        raw = np.ascontiguousarray(a).tobytes()
        out.append(raw + b"\0" * ((-len(raw)) % 4))
    return b"".join(out)


def refrender_read_back(cfg):
    """What a port exactly like refrender would send: every stage in the layout's orientation,
    depth as the floats k / (2^24 - 1) and a calibration of those values (the conversion
    OpenGL ES 3.0 §2.1.6.1 defines)."""
    from refrender.port import layout
    from refrender.port.run import reference_stages, scene_for

    ref = reference_stages(scene_for(cfg.replace(winSize=N)), Shot(VIEW["frame"], VIEW["yaw"], VIEW["pitch"], N))
    arrays = {}
    ks = set()
    for s in layout.stages():
        a = ref[s.name]
        if s.fmt == "depth24":
            ks.update(np.unique(a).tolist())
            a = (a.astype(np.float64) / (2 ** 24 - 1)).astype(np.float32)
        arrays[s.name] = a.reshape(-1)
    k = np.array(sorted(ks), np.uint32)
    arrays["calibration/depth24_k"] = k
    arrays["calibration/depth24_value"] = (k.astype(np.float64) / (2 ** 24 - 1)).astype(np.float32)
    return arrays


GL = {"GL_RENDERER": "refrender itself", "GL_VERSION": "WebGL 2.0 (a test)", "GL_SUBPIXEL_BITS": 8}


def wait_done(port, status_url):
    for _ in range(2400):          # bounded: 2400 x 0.1 s
        code, _, body = get(port, status_url)
        assert code == 200
        status = json.loads(body)
        if status["state"] != "judging":
            return status
        threading.Event().wait(0.1)
    raise AssertionError("the judgement did not finish")


def test_refrenders_own_values_are_judged_bit_identical(served, app):
    from refrender.web.validate import body_bounds

    body = pack(refrender_read_back(app.cfg), GL)
    lo, hi = body_bounds(N)
    assert lo <= len(body) <= hi
    code, answer = post(served, "/api/validate?" + QUERY, body)
    assert code == 202, answer
    status = wait_done(served, answer["status"])
    assert status["state"] == "done", status
    assert status["verdict"] == "pass" and status["exact_verdict"] == "pass" and not status["failing_stages"]
    assert len(status["stages"]) == 36
    assert all(s["identical_share"] == 1.0 and s["within_share"] == 1.0 and s["failed"] == 0 for s in status["stages"])
    assert status["gl"]["GL_RENDERER"] == "refrender itself" and status["gl"]["GL_SUBPIXEL_BITS"] == 8
    code, kind, page = get(served, status["report"])
    assert code == 200 and kind.startswith("text/html")
    assert b"PASS: 36 of 36 stages within profile" in page and b"refrender itself" in page


def test_a_foreign_origin_is_refused(served):
    code, answer = post(served, "/api/validate?" + QUERY, b"x" * 64, headers={"Origin": "http://evil.example"})
    assert code == 403 and "may POST" in answer["error"]


def test_a_body_too_large_is_refused_before_it_is_read(served):
    from refrender.web.validate import SIZES, body_bounds

    cap = body_bounds(max(SIZES))[1]
    code, answer = post(served, "/api/validate?" + QUERY, length=cap + 1, send_body=False)
    assert code == 413 and f"at most {cap}" in answer["error"]
    lo, hi = body_bounds(N)        # within the route's cap, above a 48 px read-back's
    code, answer = post(served, "/api/validate?" + QUERY, bytes(hi + 1))
    assert code == 413 and f"at most {hi}" in answer["error"]
    code, answer = post(served, "/api/validate?" + QUERY, bytes(lo - 1))
    assert code == 400 and f"at least {lo}" in answer["error"]


@pytest.mark.parametrize("query, words", [
    ("size=64&frame=10", "size=64: expected 48, 80 or 128"),
    ("size=256", "size=256: expected 48, 80 or 128"),
    ("frame=10", "parameter size: required"),
    ("size=48&pitch=91", "pitch=91: expected degrees"),
    ("size=48&colour=red", "not one of size, frame, yaw, pitch"),
    ("size=%EF%BC%94%EF%BC%98", "expected an integer"),
])
def test_bad_parameters_are_400(served, query, words):
    code, answer = post(served, "/api/validate?" + query, b"x" * 64)
    assert code == 400 and words in answer["error"], answer


@pytest.mark.parametrize("damage, words", [
    (lambda b: bytes(4) + b[4:], "a header of 0 bytes"),
    (lambda b: b[:4] + b"[" + b[5:], "not port.js packResult's message"),
    (lambda b: b[:-8] + bytes(8), None),     # the last calibration values zeroed: decodes, a stage may differ
])
def test_a_damaged_body_is_400_or_judged(served, app, damage, words):
    body = damage(pack(refrender_read_back(app.cfg), GL))
    code, answer = post(served, "/api/validate?" + QUERY, body)
    if words is None:
        assert code == 202
        assert wait_done(served, answer["status"])["state"] == "done"
    else:
        assert code == 400 and words in answer["error"], answer


def test_missing_stages_and_bad_gl_strings_are_400(served, app):
    arrays = refrender_read_back(app.cfg)
    short = {k: v for k, v in arrays.items() if k != "frame"}
    short["calibration/depth24_k"] = np.concatenate([arrays["calibration/depth24_k"], np.zeros(N * N, np.uint32)])
    short["calibration/depth24_value"] = np.concatenate([arrays["calibration/depth24_value"],
                                                         np.zeros(N * N, np.float32)])
    code, answer = post(served, "/api/validate?" + QUERY, pack(short, GL))
    assert code == 400 and "entries frame missing" in answer["error"], answer
    for gl, words in (({"GL_VERSION": "v"}, "\"GL_RENDERER\": expected the string"),
                      ({**GL, "GL_SUBPIXEL_BITS": "4"}, "GL_SUBPIXEL_BITS\": expected glGetIntegerv's integer"),
                      ({**GL, "GL_RENDERER": "x" * 5000}, "characters, expected the string")):
        code, answer = post(served, "/api/validate?" + QUERY, pack(arrays, gl))
        assert code == 400 and words in answer["error"] and "/tmp" not in answer["error"], answer


def test_one_validation_at_a_time(served, app):
    from refrender.web.validate import body_bounds

    v = app.validations
    with v.lock:
        v.running = 999
    try:
        code, answer = post(served, "/api/validate?" + QUERY, bytes(body_bounds(N)[0]))
        assert code == 409 and "validation 999 is being judged" in answer["error"]
    finally:
        with v.lock:
            v.running = None


def test_the_page_is_handed_the_drivers_files(served, app):
    from importlib import resources

    from refrender.port.webgl.driver import _files, shipped_shaders

    files = _files(app.cfg.replace(winSize=N), 10, 0.0, -15.0, shipped_shaders())
    for name in ("/bundle/assets.json", "/bundle/assets.npz", "/inputs/frame_00010.json", "/inputs/frame_00010.npz"):
        code, _, body = get(served, f"/api/validate/view/{N}/10/0/-15{name}")
        assert code == 200 and body == files[name][0], name
    here = resources.files("refrender.port.webgl")
    assert get(served, "/port/port.js")[2] == here.joinpath("port.js").read_bytes()
    for name in shipped_shaders():
        assert get(served, f"/port/shaders/{name}")[2] == here.joinpath("shaders", name).read_bytes()
    view = f"/api/validate/view/{N}/10/0/-15"
    for target in ("/port/shaders/../driver.py", "/port/driver.py", "/port/harness.html", f"{view}/port.js",
                   f"{view}/harness.html", f"{view}/inputs/frame_00011.npz", "/api/validate/report/1x",
                   "/api/validate/status/123456"):
        assert get(served, target)[0] == 404, target
    assert get(served, "/api/validate/view/64/10/0/-15/bundle/assets.json")[0] == 400


# ----------------------------------------------------------------------------- the page

@pytest.fixture(scope="module")
def swiftshader(browser):
    """A second Chromium, from tests/browser.py's Playwright (one per process), with WebGL2 on
    SwiftShader: refrender.port.webgl's flags for --angle swiftshader."""
    from refrender.port.webgl import ANGLE_FLAGS
    from refrender.port.webgl.driver import BASE_FLAGS

    try:
        chromium = browser.browser_type.launch(executable_path=find_browser(),
                                               args=BASE_FLAGS + ANGLE_FLAGS["swiftshader"])
    except Exception as exc:  # noqa: BLE001 (reported as the reason)
        _unavailable(f"{find_browser()} did not start with SwiftShader: {str(exc).splitlines()[0]}")
    yield chromium
    chromium.close()


def shot(page, tmp_path, name):
    folder = Path(SHOTS) if SHOTS else tmp_path
    folder.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(folder / name), full_page=True)


@pytest.mark.parametrize("width", [480, 1280])
def test_the_page_validates_swiftshader(served, swiftshader, tmp_path, width):
    context = swiftshader.new_context(viewport={"width": width, "height": 900}, device_scale_factor=1)
    try:
        page = context.new_page()
        errors = []
        page.on("pageerror", lambda exc: errors.append(str(exc)))
        requests = []
        page.on("request", lambda r: requests.append(r.url))
        base = f"http://127.0.0.1:{served}"
        page.goto(f"{base}/validate")
        assert "SwiftShader" in page.text_content("#gl-renderer")
        assert page.text_content("#gl-version").startswith("WebGL 2.0")
        assert page.text_content("#gl-subpixel").strip().isdigit()
        assert page.input_value("#size") == "48"
        page.click("#run")
        page.wait_for_function("!document.getElementById('result').hidden || "
                               "document.getElementById('error').textContent", timeout=TIMEOUT * 1000 * 3)
        assert not page.text_content("#error"), page.text_content("#error")
        verdict = page.text_content("#verdict")
        assert verdict.startswith(("PASS: 36 of 36", "FAIL: ")), verdict
        rows = page.query_selector_all("#stages tbody tr")
        assert len(rows) == 36
        cells = [r.query_selector_all("td") for r in rows]
        assert {c[1].text_content() for c in cells} <= {"pass", "FAIL"}
        assert all(c[2].text_content().endswith("%") and c[3].text_content().endswith("%")
                   and c[4].text_content().isdigit() for c in cells)
        assert [c[0].text_content() for c in cells][-1] == "frame"
        # the page fits the window: only the table may scroll sideways, inside its box
        assert page.evaluate("document.documentElement.scrollWidth <= window.innerWidth")
        shot(page, tmp_path, f"validate-{width}.png")
        href = page.get_attribute("#report", "href")
        report = context.new_page()
        response = report.goto(base + href)
        assert response.status == 200 and report.title().startswith("refrender compare")
        assert "SwiftShader" in report.text_content("header")
        assert not errors
        assert all(url.startswith(base) for url in requests), requests   # nothing beyond this server
    finally:
        context.close()
