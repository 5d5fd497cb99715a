"""refrender serve's viewer: /api/texels sends the stored values of the G-buffer and the
window, /api/history's rows follow the pixel through every event that touched it; and the page
in a real browser (tests/browser.py): the pixel history as a table whose rows are the API's,
each row showing the targets after its event with the pixel marked; the texture viewer's value
under the pointer, which must be the G-buffer's stored value (taken here from Scene.gbuffer, not
from the page); the arrow and +/- keys; no horizontal overflow at 480 and 1280 px. The app and
server fixtures are conftest.py's, on small_scene (48 px). REFRENDER_SCREENSHOTS=DIR keeps the
screenshots there."""

import io
import json
import os
import re
import urllib.parse
import urllib.request

import numpy as np
import pytest
from PIL import Image

from refrender.scene.history.lookup import FACE_NAMES

N = 48
SHOTS = os.environ.get("REFRENDER_SCREENSHOTS")   # a folder to keep the screenshots in, else tmp_path


def get_json(url):
    with urllib.request.urlopen(url, timeout=120) as r:
        return json.loads(r.read())


def wait_rendered(page, after):
    page.wait_for_function(f"Number(document.body.dataset.rendered) > {after}", timeout=120000)
    return int(page.evaluate("document.body.dataset.rendered"))


def shot(page, tmp_path, name):
    folder = SHOTS or tmp_path
    page.screenshot(path=os.path.join(folder, name), full_page=True)


def hover_texel(page, i, j):
    """Move the pointer to the centre of texel (i, j) of the texture viewer's canvas."""
    page.locator("#tex").scroll_into_view_if_needed()
    box = page.locator("#tex").bounding_box()
    n = int(page.evaluate("document.getElementById('tex').width"))
    page.mouse.move(box["x"] + (i + 0.5) * box["width"] / n, box["y"] + (j + 0.5) * box["height"] / n)
    page.wait_for_function(f"document.getElementById('texel').dataset.i === '{i}' && "
                           f"document.getElementById('texel').dataset.j === '{j}'", timeout=10000)
    return page.locator("#texel")


def show_texture(page, view, face=None):
    page.select_option("#tex-source", view)
    if face is not None:
        page.select_option("#tex-face", str(face))
    query = urllib.parse.urlencode({"view": view})   # as URLSearchParams writes it: gbuffer%2Fcolor
    page.wait_for_function(f"(document.getElementById('tex').dataset.query || '').includes('{query}')"
                           + (f" && document.getElementById('tex').dataset.query.includes('face={face}')"
                              if face is not None else ""), timeout=120000)


DTYPES = {"color": ("<u1", 4), "normal": ("<u1", 4), "position": ("<f4", 4), "depth": ("<u4", 1)}


def texels(app, query):
    status, kind, body = app.handle("GET", "/api/texels?" + query)
    assert (status, kind) == (200, "application/octet-stream"), body[:200]
    return body


@pytest.mark.parametrize("name", list(DTYPES))
def test_texels_are_the_stored_values(app, small_scene, name):
    dtype, channels = DTYPES[name]
    for face in (2, 5):
        body = texels(app, f"view=gbuffer/{name}&face={face}&size={N}")
        got = np.frombuffer(body, dtype).reshape(N, N, channels)
        assert np.array_equal(got, small_scene.gbuffer(N).arrays()[name][face].reshape(N, N, channels))
    formats = json.loads(app.handle("GET", "/api/info")[2])["texel_formats"]
    assert (formats[f"gbuffer/{name}"]["dtype"], formats[f"gbuffer/{name}"]["channels"]) == DTYPES[name]


def test_texels_of_the_window_and_after_events(app, small_scene):
    body = texels(app, "view=frame&frame=3&yaw=40&pitch=-10")
    assert np.array_equal(np.frombuffer(body, "<u1").reshape(N, N, 4), small_scene.render(3, 40.0, -10.0))
    events = small_scene.events(0)
    sea = next(e["event"] for e in events if e["object"] == "sea" and e["face"] == "-Z")
    body = texels(app, f"view=gbuffer/position&face=5&event={sea}")
    assert np.array_equal(np.frombuffer(body, "<f4").reshape(N, N, 4), small_scene.after_event(sea)["position"][5])
    final = next(e["event"] for e in events if e["pass"] == "final")
    body = texels(app, f"view=frame&event={final}")
    assert np.array_equal(np.frombuffer(body, "<u1").reshape(N, N, 4), small_scene.render(objects=()))


@pytest.mark.parametrize("query, words", [
    ("view=gbuffer/color", "give a face, 0 to 5"), ("view=gbuffer/color&face=6", "face=6: expected a cube face"),
    ("view=gbuffer/color&face=-1", "face=-1"), ("view=gbuffer/color&face=%EF%BC%93", "expected an integer"),
    ("view=frame&face=0", "has no faces"), ("view=frame&event=1", "the targets after an event"),
    ("view=final/lit&event=25", "the targets after an event"), ("view=frame&event=999", "event 999"),
    ("view=../x&face=0", "view '../x'"), ("view=frame&size=100000", "size=100000"), ("view=frame&x=1", "not one of"),
])
def test_bad_texel_requests_are_400(app, query, words):
    status, kind, body = app.handle("GET", "/api/texels?" + query)
    assert (status, kind) == (400, "application/json") and words in json.loads(body)["error"]


def test_history_rows_follow_the_pixel_through_the_frame(app, small_scene):
    events = small_scene.events(30)
    for x, y in ((24, 9), (20, 40), (0, 44)):
        data = json.loads(app.handle("GET", f"/api/history?x={x}&y={y}&frame=30&yaw=20")[2])
        rows, h = data["rows"], data["history"]
        assert rows[0]["outcome"] == "cleared" and rows[-1]["outcome"] == "stored"
        for r in rows[:-1]:   # each row names its event as Scene.events lists it
            e = events[r["event"]]
            assert (e["pass"], e["object"], e["call"]) == (r["pass"], r["object"], r["call"])
        static = [r for r in rows if r["pass"] == "static"]
        assert len(static) == 1 + len(h["static"]["fragments"])
        for before, after in zip(static, static[1:]):     # the texel's colour and depth carry on
            assert (after["before"], after["depth_before"]) == (before["after"], before["depth_after"])
        assert static[-1]["after"] == h["gbuffer"]["color"] and static[-1]["depth_after"] == h["gbuffer"]["depth24"]
        window = [r for r in rows if r["pass"] in ("final", "animated")]
        for before, after in zip(window, window[1:]):
            assert after["before"] == before["after"]
        pixel = small_scene.render(30, 20.0)[N - 1 - y, x].tolist()
        assert window[-1]["after"] == rows[-1]["after"] == pixel
        assert rows[-1]["image"]["mark"] == [x, N - 1 - y, 1, 1]
        assert len(window) == 1 + sum(len(d["fragments"]) for d in h["animated"])
    # the mark of a static row is the texel's box in that event's cross image: the texel's colour
    r = static[-1]
    bx, by, bw, bh = r["image"]["mark"]
    status, _, png = app.handle("GET", f"/api/image?event={r['event']}&attachment=color&frame=30&yaw=20")
    image = np.array(Image.open(io.BytesIO(png)))
    face, (i, j) = h["static"]["face"], h["static"]["texel"]
    stored = small_scene.after_event(r["event"], 30)["color"][FACE_NAMES.index(face), j, i, :3]
    assert status == 200 and (image[by:by + bh, bx:bx + bw] == stored).all()


def test_history_table_and_texture_viewer(server, browser_page, small_scene, tmp_path):
    page = browser_page(1280, 900)
    page.goto(server)
    count = wait_rendered(page, 0)
    box = page.locator("#view").bounding_box()
    page.mouse.click(box["x"] + box["width"] * 0.45, box["y"] + box["height"] * 0.9)   # low: sand and objects
    page.wait_for_function("document.querySelectorAll('#history-table tbody tr').length > 0", timeout=120000)
    h = page.locator("#history")
    x, y = int(h.get_attribute("data-x")), int(h.get_attribute("data-y"))
    api = get_json(f"{server}api/history?x={x}&y={y}&frame=0&yaw=0&pitch=0&size={N}")
    rows = page.locator("#history-table tbody tr")
    assert rows.count() == len(api["rows"])
    shown = [r.get_attribute("data-event") for r in rows.all()]
    assert shown == ["" if r["event"] is None else str(r["event"]) for r in api["rows"]]
    events = small_scene.events(0)
    face = api["history"]["static"]["face"]
    assert [events[int(e)]["face"] for e in shown[:2]] == [face, face]   # the clear and a draw of the pixel's face
    assert events[int(shown[0])]["kind"] == "clear"
    after = [json.loads(r.locator("td").nth(6).get_attribute("data-rgba")) for r in rows.all()]
    assert after == [r["after"] for r in api["rows"]]
    assert after[-1] == small_scene.render(frame=0)[N - 1 - y, x].tolist()   # the stored pixel, rendered apart
    # the clicked pixel is outlined on the view (an overlay; the image is the render's PNG)
    assert json.loads(page.locator("#mark").get_attribute("data-box")) == [x, N - 1 - y, 1, 1]
    # a static draw's row shows the G-buffer after that event, the texel outlined in its cross
    static = next(k for k, r in enumerate(api["rows"]) if r["pass"] == "static" and r["object"])
    rows.nth(static).click()
    count = wait_rendered(page, count)
    assert page.evaluate("document.getElementById('event').value") == str(api["rows"][static]["event"])
    assert page.evaluate("document.getElementById('show').value").startswith("gbuffer/")
    page.wait_for_function("!document.getElementById('mark').hidden", timeout=10000)
    assert json.loads(page.locator("#mark").get_attribute("data-box")) == api["rows"][static]["image"]["mark"]
    # ... and pins that texel in the texture viewer: its colour after the event is the row's
    f, i, j = api["rows"][static]["texel"]
    page.wait_for_function(f"(document.getElementById('tex').dataset.query || '').includes("
                           f"'face={f}&event={api['rows'][static]['event']}')", timeout=120000)
    out = page.locator("#texel")
    assert [out.get_attribute(k) for k in ("data-face", "data-i", "data-j")] == [str(f), str(i), str(j)]
    assert json.loads(out.get_attribute("data-values")) == api["rows"][static]["after"]
    assert not page.locator("#tex-mark").is_hidden()
    shot(page, tmp_path, "viewer-1280-history.png")
    # the final pass's row shows the window after it, the pixel outlined where it is on screen
    final = next(k for k, r in enumerate(api["rows"]) if r["pass"] == "final")
    rows.nth(final).click()
    count = wait_rendered(page, count)
    assert page.evaluate("document.getElementById('show').value") == "frame"
    page.wait_for_function("!document.getElementById('mark').hidden", timeout=10000)
    mark, view = page.locator("#mark").bounding_box(), page.locator("#view").bounding_box()
    centre = ((mark["x"] + mark["width"] / 2 - view["x"]) / view["width"] * N,
              (mark["y"] + mark["height"] / 2 - view["y"]) / view["height"] * N)
    assert (int(centre[0]), int(centre[1])) == (x, N - 1 - y)

    # the texture viewer: the stored value under the pointer, for every attachment's format
    page.select_option("#event", "")
    arrays = small_scene.gbuffer(N).arrays()
    on_object = np.argwhere(arrays["position"][..., 3] > 0)
    f, j, i = (int(v) for v in on_object[len(on_object) // 2])
    show_texture(page, "gbuffer/position", f)
    out = hover_texel(page, i, j)
    values = json.loads(out.get_attribute("data-values"))
    expected = arrays["position"][f, j, i]
    assert values == [float(v) for v in expected]
    text = out.inner_text()   # the printed decimals read back to the stored float32s, and their bits
    printed = re.search(r"RGBA32F \(([^)]*)\)", text).group(1).split(", ")
    assert [float(p) for p in printed] == [float(v) for v in expected]   # exactly, as doubles
    for v in expected:
        assert f"0x{int(np.float32(v).view(np.uint32)):08x}" in text
    shot(page, tmp_path, "viewer-1280-position.png")
    show_texture(page, "gbuffer/depth", f)
    assert json.loads(hover_texel(page, i, j).get_attribute("data-values")) == [int(arrays["depth"][f, j, i])]
    show_texture(page, "gbuffer/color", f)
    out = hover_texel(page, i, j)
    assert json.loads(out.get_attribute("data-values")) == arrays["color"][f, j, i].tolist()
    assert out.get_attribute("data-face") == str(f)
    # with the default levels (black 0, white 255) the canvas shows the stored bytes themselves
    drawn = page.evaluate(f"Array.from(document.getElementById('tex').getContext('2d')"
                          f".getImageData({i}, {j}, 1, 1).data)")
    assert drawn[:3] == arrays["color"][f, j, i, :3].tolist()

    # arrow keys turn the camera (left: yaw + 5, up: pitch + 5)
    page.locator("h1").click()
    page.keyboard.press("ArrowLeft")
    page.keyboard.press("ArrowUp")
    page.wait_for_function("document.body.dataset.yaw === '5' && document.body.dataset.pitch === '5'", timeout=120000)
    page.keyboard.press("Shift+ArrowRight")   # Shift: 1 degree; right turns right, yaw - 1
    page.wait_for_function("document.body.dataset.yaw === '4'", timeout=120000)
    # + and - step through the size list, which the page sorts (48, this config's, comes first)
    page.keyboard.press("+")
    page.wait_for_function("document.body.dataset.size === '128'", timeout=120000)
    page.keyboard.press("-")
    page.wait_for_function(f"document.body.dataset.size === '{N}'", timeout=120000)


@pytest.mark.parametrize("width", [480, 1280])
def test_the_layout_has_no_horizontal_overflow(server, browser_page, tmp_path, width):
    page = browser_page(width, 900)
    page.goto(server)
    wait_rendered(page, 0)
    box = page.locator("#view").bounding_box()
    page.mouse.click(box["x"] + box["width"] * 0.5, box["y"] + box["height"] * 0.8)
    page.wait_for_function("document.querySelectorAll('#history-table tbody tr').length > 0", timeout=120000)
    page.wait_for_function("document.getElementById('tex').dataset.query", timeout=120000)
    assert page.evaluate("document.documentElement.scrollWidth") <= width
    shot(page, tmp_path, f"viewer-{width}.png")
