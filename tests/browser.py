"""A real headless browser for tests of HTML pages: the system's Chromium driven by
Playwright (``pip install playwright``; Playwright's own browser download is not
used). Loaded as a plugin by tests/conftest.py; any test gets

    def test_page(browser_page):
        page = browser_page(width=1000, height=800)   # a fresh page (own context)
        page.goto(path.as_uri())
        assert not undecoded_images(page)

The browser is $REFRENDER_BROWSER, else /usr/bin/chromium-headless-shell, else
/usr/bin/chromium (Debian: apt-get install chromium-headless-shell). When it or the
playwright package is missing, the tests that need it skip with the reason; with
REFRENDER_REQUIRE_BROWSER=1 (set by .ci/run) they fail instead.
"""

import io
import os
import shutil

import pytest

CANDIDATES = ("/usr/bin/chromium-headless-shell", "/usr/bin/chromium")
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run"]
REQUIRE = os.environ.get("REFRENDER_REQUIRE_BROWSER") == "1"


def find_browser() -> str | None:
    chosen = os.environ.get("REFRENDER_BROWSER")
    if chosen:
        return chosen if os.access(chosen, os.X_OK) else None
    return next((path for path in CANDIDATES if os.access(path, os.X_OK)), None) or shutil.which("chromium")


def _unavailable(reason: str):
    if REQUIRE:
        pytest.fail(f"REFRENDER_REQUIRE_BROWSER=1 but {reason}", pytrace=False)
    pytest.skip(reason)


@pytest.fixture(scope="session")
def browser():
    """One Chromium for the session (Playwright's Browser)."""
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        _unavailable("the playwright package is not installed (pip install playwright)")
    path = find_browser()
    if path is None:
        _unavailable(f"no Chromium at $REFRENDER_BROWSER or {' or '.join(CANDIDATES)} "
                     "(apt-get install chromium-headless-shell)")
    playwright = sync_playwright().start()
    try:
        launched = playwright.chromium.launch(executable_path=path, args=ARGS)
    except Exception as exc:  # noqa: BLE001 (reported as the reason)
        playwright.stop()
        _unavailable(f"{path} did not start: {str(exc).splitlines()[0]}")
    yield launched
    launched.close()
    playwright.stop()


@pytest.fixture
def browser_page(browser):
    """A factory of pages of a given viewport, closed after the test."""
    contexts = []

    def new_page(width=1100, height=900):
        context = browser.new_context(viewport={"width": width, "height": height}, device_scale_factor=1)
        contexts.append(context)
        return context.new_page()

    yield new_page
    for context in contexts:
        context.close()


def undecoded_images(page) -> list:
    """The src of every <img> that did not load and decode (naturalWidth 0)."""
    return page.evaluate("Array.from(document.images).filter(i => !(i.complete && i.naturalWidth > 0))"
                         ".map(i => i.getAttribute('src'))")


def screenshot_pixels(png: bytes):
    """A screenshot (PNG bytes) as a (h, w, 3) uint8 array."""
    import numpy as np
    from PIL import Image

    with Image.open(io.BytesIO(png)) as image:
        return np.array(image.convert("RGB"))
