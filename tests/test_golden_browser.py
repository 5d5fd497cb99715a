"""The golden pages in a real browser (headless Chromium, tests/browser.py): the run
summary after a failing run and the review page after an update run. Every image
must decode, the flip control must work from the keyboard alone (Tab to it, Space),
the one changed pixel must show in the magnified crop, and no page may need a
horizontal scroll at phone width.

The colours checked in the screenshots are the ones the test paints: a blue image
that turns red, a grey one with one pixel changed. The screenshots are kept in the
test's tmp folder (shots/) for a person to look at.
"""

import numpy as np
import pytest

from browser import screenshot_pixels, undecoded_images
from golden_helpers import no_update_env, run  # noqa: F401 (fixture)

pytestmark = pytest.mark.slow  # the golden report in Chromium

pytest_plugins = ["pytester"]

BLUE, RED, GREY = (20, 40, 200), (200, 40, 20), (100, 100, 100)
PIXEL = (150, 60)  # x, row from the top: the one pixel that changes in demo/pixel
MODULE = """
import numpy as np

def test_tint(golden):
    golden.check("demo/tint", image=np.full((64, 64, 3), {tint}, np.uint8))

def test_pixel(golden):
    img = np.full((200, 200, 3), {grey}, np.uint8)
    img[{row}, {x}, 0] += {bump}
    golden.check("demo/pixel", image=img)

def test_same(golden):
    golden.check("demo/same", image=np.full((8, 8, 3), 7, np.uint8))
"""


def write_module(pytester, tint, bump):
    pytester.makepyfile(test_demo=MODULE.format(tint=tint, grey=GREY, x=PIXEL[0], row=PIXEL[1], bump=bump))


@pytest.fixture
def pages(pytester):
    """A project whose second run fails twice; yields (results folder, run the update)."""
    pytester.makeini("[pytest]\n")
    write_module(pytester, BLUE, 0)
    run(pytester, "--update-goldens=missing").assert_outcomes(passed=3)
    write_module(pytester, RED, 1)
    run(pytester).assert_outcomes(passed=1, failed=2)
    return pytester.path / "results/golden", lambda: run(pytester, "--update-goldens=failed")


def colour_at(page, selector, x, y):
    """The colour a person sees at (x, y) CSS px inside the element."""
    return tuple(int(v) for v in screenshot_pixels(page.locator(selector).screenshot())[y, x])


def near(colour, expected, tolerance=2):
    return all(abs(a - b) <= tolerance for a, b in zip(colour, expected))


def tab_to(page, element_id, most=80):
    """Press Tab until the element has the focus, as a keyboard user would."""
    for _ in range(most):
        page.keyboard.press("Tab")
        if page.evaluate("document.activeElement && document.activeElement.id") == element_id:
            return
    pytest.fail(f"#{element_id} is not reachable with Tab")


def flip_with_keyboard(page, rel, before, after):
    box, stack = f"flip-{rel.replace('/', '_')}", f"figure:has(#flip-{rel.replace('/', '_')}) .stack"
    assert near(colour_at(page, stack, 40, 40), before)
    tab_to(page, box)
    page.keyboard.press("Space")
    assert page.is_checked(f"#{box}")
    assert near(colour_at(page, stack, 40, 40), after)
    page.keyboard.press("Space")
    assert near(colour_at(page, stack, 40, 40), before)


def test_summary_page_in_a_browser(pages, browser_page, tmp_path):
    results, _ = pages
    shots = tmp_path / "shots"
    shots.mkdir()
    page = browser_page(1100, 900)
    page.goto((results / "report.html").as_uri())
    assert page.locator("img").count() >= 12 and undecoded_images(page) == []
    page.screenshot(path=shots / "report.png", full_page=True)
    flip_with_keyboard(page, "demo/tint", BLUE, RED)
    page.locator("#flip-demo_tint").focus()
    page.keyboard.press("Space")
    page.locator("section:has(#flip-demo_tint)").screenshot(path=shots / "report-flipped.png")
    # The crop of the mask around the changed pixel: 16 x 16 texels shown at 192 px, x12.
    # The window starts at (142, 52), so the red texel is (8, 8): CSS px 96..107.
    crop = 'img[src="demo/pixel/crop.mask.png"]'
    page.locator(crop).scroll_into_view_if_needed()
    assert colour_at(page, crop, 101, 101) == (255, 0, 0)
    assert colour_at(page, crop, 10, 10) == (0, 255, 0)
    narrow = browser_page(360, 740)
    narrow.goto((results / "report.html").as_uri())
    assert narrow.evaluate("document.documentElement.scrollWidth") <= 360
    narrow.screenshot(path=shots / "report-narrow.png", full_page=True)


def test_review_page_in_a_browser(pages, browser_page, tmp_path):
    results, update = pages
    update().assert_outcomes(passed=3)
    shots = tmp_path / "shots"
    shots.mkdir()
    page = browser_page(1100, 900)
    page.goto((results / "review.html").as_uri())
    assert page.locator("section").count() == 2 and undecoded_images(page) == []
    page.screenshot(path=shots / "review.png", full_page=True)
    flip_with_keyboard(page, "review/demo/tint", BLUE, RED)  # old blue, new red
    narrow = browser_page(360, 740)
    narrow.goto((results / "review.html").as_uri())
    assert narrow.evaluate("document.documentElement.scrollWidth") <= 360
    summary = browser_page(1100, 900)
    summary.goto((results / "report.html").as_uri())
    assert undecoded_images(summary) == [] and summary.locator('a[href="review.html"]').count() >= 1
    summary.screenshot(path=shots / "report-after-update.png", full_page=True)


def test_colour_helpers():
    assert near((21, 39, 200), BLUE) and not near((30, 40, 200), BLUE)
    assert np.array_equal(screenshot_pixels(_png(np.full((2, 3, 3), 9, np.uint8))), np.full((2, 3, 3), 9))


def _png(pixels):
    from refrender.golden.encoding import png_bytes

    return png_bytes(pixels)


def test_a_missing_browser_skips_or_fails_when_required(monkeypatch):
    import browser

    monkeypatch.setenv("REFRENDER_BROWSER", "/nonexistent/chromium")
    assert browser.find_browser() is None
    monkeypatch.setattr(browser, "REQUIRE", False)
    with pytest.raises(pytest.skip.Exception, match="no Chromium"):
        browser._unavailable("no Chromium here")
    monkeypatch.setattr(browser, "REQUIRE", True)
    with pytest.raises(pytest.fail.Exception, match="REFRENDER_REQUIRE_BROWSER=1 but no Chromium"):
        browser._unavailable("no Chromium here")
