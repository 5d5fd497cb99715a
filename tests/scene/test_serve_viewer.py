"""refrender serve's viewer routes: /api/texels sends the stored values of the G-buffer and
the window, /api/history's rows follow the pixel through every event that touched it. The app
fixture is conftest.py's, on small_scene (48 px)."""

import io
import json

import numpy as np
import pytest
from PIL import Image

from refrender.scene.history.lookup import FACE_NAMES

N = 48


DTYPES = {"color": ("<u1", 4), "normal": ("<u1", 4), "position": ("<f4", 4), "depth": ("<u4", 1)}


def texels(app, query):
    status, kind, body = app.handle("GET", "/api/texels?" + query)
    assert (status, kind) == (200, "application/octet-stream"), body[:200]
    return body


@pytest.mark.parametrize("name", list(DTYPES))
def test_texels_are_the_stored_values(app, small_scene, name):
    dtype, channels = DTYPES[name]
    for face in (2, 5):
        body = texels(app, f"view=gbuffer.{name}&face={face}&size={N}")
        got = np.frombuffer(body, dtype).reshape(N, N, channels)
        assert np.array_equal(got, small_scene.gbuffer(N).arrays()[name][face].reshape(N, N, channels))
    formats = json.loads(app.handle("GET", "/api/info")[2])["texel_formats"]
    assert (formats[f"gbuffer.{name}"]["dtype"], formats[f"gbuffer.{name}"]["channels"]) == DTYPES[name]


def test_texels_of_the_window_and_after_events(app, small_scene):
    body = texels(app, "view=frame&frame=3&yaw=40&pitch=-10")
    assert np.array_equal(np.frombuffer(body, "<u1").reshape(N, N, 4), small_scene.render(3, 40.0, -10.0))
    events = small_scene.events(0)
    sea = next(e["event"] for e in events if e["object"] == "sea" and e["face"] == "-Z")
    body = texels(app, f"view=gbuffer.position&face=5&event={sea}")
    assert np.array_equal(np.frombuffer(body, "<f4").reshape(N, N, 4), small_scene.after_event(sea)["position"][5])
    final = next(e["event"] for e in events if e["pass"] == "final")
    body = texels(app, f"view=frame&event={final}")
    assert np.array_equal(np.frombuffer(body, "<u1").reshape(N, N, 4), small_scene.render(objects=()))


@pytest.mark.parametrize("query, words", [
    ("view=gbuffer.color", "give a face, 0 to 5"), ("view=gbuffer.color&face=6", "face=6: expected a cube face"),
    ("view=gbuffer.color&face=-1", "face=-1"), ("view=gbuffer.color&face=%EF%BC%93", "expected an integer"),
    ("view=frame&face=0", "has no faces"), ("view=frame&event=1", "the targets after an event"),
    ("view=term.lit&event=25", "the targets after an event"), ("view=frame&event=999", "event 999"),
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
