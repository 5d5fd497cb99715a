"""refrender serve: the app's answers (refrender.web.app) and the page in a real browser
(tests/browser.py): dragging turns the camera, the slider changes the frame, a click shows
a pixel history whose colour is Scene.render's pixel."""

import json
import urllib.error
import urllib.request

import numpy as np
import pytest

from browser import screenshot_pixels

N = 48  # small_scene's size: the app's default image size (the app and server fixtures: conftest.py)


def get(url):
    try:
        with urllib.request.urlopen(url, timeout=120) as r:
            return r.status, r.headers["Content-Type"], r.read()
    except urllib.error.HTTPError as e:
        return e.code, e.headers["Content-Type"], e.read()


@pytest.mark.parametrize("target, status, words", [
    ("api/image?size=5000", 400, "size=5000: expected 1 to"),
    ("api/image?yaw=left", 400, "expected a number"),
    ("api/image?pitch=91", 400, "expected degrees from -90 to 90"),
    ("api/image?view=../etc", 400, "view '../etc'"),
    ("api/image?frame=-1", 400, "frame number >= 0"),
    ("api/image?frame=1&frame=2", 400, "given 2 times"),
    ("api/image?colour=red", 400, "not one of"),
    ("api/image?format=jpeg", 400, "format='jpeg': expected png or rgba"),
    ("api/image?format=rgba&view=gbuffer/depth", 400, "format=rgba: a window view"),
    ("api/image?format=rgba&event=3", 400, "format=rgba: a window view"),
    ("api/history?x=48&y=0", 400, "outside the 48 x 48 window"),
    ("api/history?x=1", 400, "parameter y: required"),
    ("../../etc/passwd", 404, "no such page"),
    ("static/app.js", 404, "no such page"),
])
def test_bad_requests_get_a_clear_4xx(server, target, status, words):
    code, kind, body = get(server + target)
    assert code == status and kind == "application/json" and words in json.loads(body)["error"]


def test_a_failure_inside_is_a_500_and_the_server_lives_on(server, app, monkeypatch):
    def broken(*args, **kwargs):
        raise RuntimeError("boom\nsecond line")

    monkeypatch.setattr(app.scene, "events", broken)
    code, _, body = get(server + "api/events")
    message = json.loads(body)["error"]
    assert code == 500 and message.startswith("internal error: RuntimeError: boom") and "\n" not in message
    monkeypatch.undo()
    assert get(server + "api/events")[0] == 200


def test_the_image_is_the_render(server, small_scene):
    from PIL import Image
    import io

    code, kind, body = get(server + "api/image?view=frame&frame=3&yaw=40&pitch=-10")
    assert (code, kind) == (200, "image/png")
    assert np.array_equal(np.array(Image.open(io.BytesIO(body))), small_scene.render(frame=3, yaw=40.0, pitch=-10.0)[..., :3])
    assert get(server + "api/image?view=gbuffer/depth")[0] == 200
    assert get(server + "api/image?event=3&attachment=depth")[0] == 200


@pytest.mark.parametrize("view", ["frame", "final/lit"])
def test_the_raw_image_is_the_png_s_pixels(server, view):
    """format=rgba (what the page draws while dragging): the PNG's pixels exactly, alpha 255."""
    from PIL import Image
    import io

    query = f"api/image?view={view}&frame=3&yaw=40&pitch=-10&size=40"
    code, kind, body = get(server + query + "&format=rgba")
    assert (code, kind, len(body)) == (200, "application/octet-stream", 40 * 40 * 4)
    pixels = np.array(Image.open(io.BytesIO(get(server + query)[2])))
    raw = np.frombuffer(body, np.uint8).reshape(40, 40, 4)
    assert np.array_equal(raw[..., :3], pixels) and (raw[..., 3] == 255).all()


def canvas_pixels(page):
    """The #view canvas' own pixels (not a screenshot, which CSS scales): (h, w, 4) uint8."""
    w, h, data = page.evaluate("(() => { const c = document.getElementById('view'); return [c.width, c.height, "
                               "Array.from(c.getContext('2d').getImageData(0, 0, c.width, c.height).data)]; })()")
    return np.array(data, np.uint8).reshape(h, w, 4)


def test_the_page_draws_the_exact_pixels(server, browser_page, small_scene):
    """The canvas holds the render's pixels, from the raw bytes (a window view) and from a PNG
    (a G-buffer cross)."""
    from PIL import Image
    import io

    page = browser_page(1300, 900)
    page.goto(server)
    count = rendered(page, 0)
    drawn = canvas_pixels(page)
    assert np.array_equal(drawn[..., :3], small_scene.render(frame=0, yaw=0.0, pitch=0.0)[..., :3])
    assert (drawn[..., 3] == 255).all()
    page.select_option("#show", "gbuffer/normal")
    rendered(page, count)
    png = np.array(Image.open(io.BytesIO(get(server + "api/image?view=gbuffer/normal")[2])))
    drawn = canvas_pixels(page)
    assert drawn.shape[:2] == png.shape[:2] and np.array_equal(drawn[..., :3], png)


def test_only_loopback_by_default():
    from refrender.commands.serve import add_parser
    from refrender.web.server import is_loopback
    import argparse

    sub = argparse.ArgumentParser().add_subparsers()
    add_parser(sub)
    assert sub.choices["serve"].parse_args([]).host == "127.0.0.1"
    assert is_loopback("127.0.0.1") and is_loopback("::1") and not is_loopback("0.0.0.0")


@pytest.mark.parametrize("argv, words", [
    (["--cache-mib", "0"], "--cache-mib 0: expected 1 to"),
    (["--port", "70000"], "--port 70000: expected 0 to 65535"),
    (["--max-size", "0"], "--max-size 0: expected 1 to"),
])
def test_bad_options_are_one_line_and_status_2(argv, words, capsys):
    from refrender.cli import main

    assert main(["serve"] + argv) == 2
    err = capsys.readouterr().err
    assert words in err and err.count("\n") == 1


def test_the_default_cache_budget():
    from refrender.commands.serve import add_parser
    from refrender.web.app import CACHE_MIB
    import argparse

    sub = argparse.ArgumentParser().add_subparsers()
    add_parser(sub)
    assert sub.choices["serve"].parse_args([]).cache_mib == CACHE_MIB == 256


def view_pixels(page):
    return screenshot_pixels(page.locator("#view").screenshot())


def rendered(page, after):
    page.wait_for_function(f"Number(document.body.dataset.rendered) > {after}", timeout=120000)
    page.wait_for_timeout(100)
    return int(page.evaluate("document.body.dataset.rendered"))


def test_the_page_in_a_browser(server, browser_page, small_scene, tmp_path):
    page = browser_page(1300, 900)
    page.goto(server)
    count = rendered(page, 0)
    before = view_pixels(page)
    assert page.evaluate("document.body.dataset.yaw") == "0"
    box = page.locator("#view").bounding_box()
    cx, cy = round(box["x"] + box["width"] / 2), round(box["y"] + box["height"] / 2)
    page.mouse.move(cx, cy)
    page.mouse.down()
    page.mouse.move(cx + 80, cy, steps=4)   # drag right: yaw grows, as the original's angle X
    page.mouse.up()
    page.wait_for_function("document.body.dataset.yaw === '20'", timeout=120000)
    count = rendered(page, count - 1)
    turned = view_pixels(page)
    assert not np.array_equal(before, turned)
    page.locator("#frame").fill("30")
    page.wait_for_function("document.body.dataset.frame === '30'", timeout=120000)
    count = rendered(page, count)
    assert not np.array_equal(turned, view_pixels(page))
    page.mouse.click(cx - 60, cy + 90)
    page.wait_for_function("document.getElementById('history').dataset.color", timeout=120000)
    h = page.locator("#history")
    x, y = int(h.get_attribute("data-x")), int(h.get_attribute("data-y"))
    image = small_scene.render(frame=30, yaw=20.0, pitch=0.0)
    assert json.loads(h.get_attribute("data-color")) == image[N - 1 - y, x].tolist()
    assert "Cube face" in h.text_content() and "Final pass" in h.text_content()   # in a closed <details>
    page.screenshot(path=tmp_path / "serve.png")
