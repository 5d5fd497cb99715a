"""refrender stages: the stage book's files, and its page in a real browser (tests/browser.py):
every image decodes, in the pipeline's order, and the depth range is stated."""

import json
import re

import numpy as np
import pytest
from PIL import Image

from browser import undecoded_images
from refrender.cli import main

N = 32


@pytest.fixture(scope="module")
def book(tmp_path_factory):
    out = tmp_path_factory.mktemp("book") / "stages"
    assert main(["stages", "-o", str(out), "--size", str(N), "--frame", "5", "--pitch", "-15", "-q"]) == 0
    return out


def test_the_book_lists_every_stage_in_pipeline_order(book):
    info = json.loads((book / "stages.json").read_text())
    files = [i["file"] for i in info["images"]]
    prefixes = [f[:2] for f in files]
    assert prefixes == sorted(prefixes)  # the numbered prefixes are the pipeline's order
    assert files[:4] == ["01-static-color.png", "01-static-normal.png", "01-static-position.png",
                         "01-static-depth.png"]
    assert files[-1] == "06-frame.png" and len([f for f in files if f.startswith("02-")]) == 2 * 18
    assert all((book / f).is_file() for f in files)
    events = json.loads((book / "events.json").read_text())
    assert [e["object"] for e in events[-4:]] == ["final", "seaweed", "bubbles", "rays"]


def test_the_frame_image_is_the_render(book, small_scene):
    from refrender.scene.render import Scene

    scene = Scene(small_scene.cfg.replace(winSize=N))
    with Image.open(book / "06-frame.png") as im:
        assert np.array_equal(np.array(im), scene.render(frame=5, pitch=-15.0)[..., :3])  # RGB: a window shows no alpha


def test_depth_is_shown_with_a_range_that_shows_the_geometry(book):
    with Image.open(book / "01-static-depth.png") as im:
        grey = np.array(im)[..., 0]
    assert len(np.unique(grey)) > 50  # not "almost all white"
    assert "black = lo = 0.9" in (book / "index.html").read_text()


def test_the_contents_link_every_section_and_figure(book):
    page = (book / "index.html").read_text()
    nav = page[page.index("<nav"):page.index("</nav>")]
    targets = re.findall(r'href="#([^"]+)"', nav)
    images = json.loads((book / "stages.json").read_text())["images"]
    assert set(targets) == {"events"} | {f"s{k}" for k in range(1, 6)} | {"f-" + i["file"][:-4] for i in images}
    for target in targets:   # each link's anchor is on the page once
        assert len(re.findall(f'id="?{re.escape(target)}[" >]', page)) == 1, target


def test_a_foreign_folder_is_not_replaced(tmp_path, capsys):
    (tmp_path / "mine.txt").write_text("keep")
    assert main(["stages", "-o", str(tmp_path), "--size", str(N), "-q"]) == 2
    assert (tmp_path / "mine.txt").read_text() == "keep"
    assert "not stage book files" in capsys.readouterr().err


def test_the_book_in_a_browser(book, browser_page, tmp_path):
    page = browser_page(1100, 900)
    page.goto((book / "index.html").as_uri())
    images = json.loads((book / "stages.json").read_text())["images"]
    assert page.locator("img").count() == len(images)
    page.wait_for_load_state("load")
    assert undecoded_images(page) == []
    assert page.locator("section h2").all_inner_texts()[0].startswith("1. Static pass")
    page.locator("nav a", has_text="final pass: fog").click()   # the contents scroll to the figure
    page.wait_for_function("location.hash === '#f-03-term-fog'")
    assert abs(page.locator("#f-03-term-fog").bounding_box()["y"]) < 100
    page.screenshot(path=tmp_path / "book.png", full_page=True)
