"""Headless Chromium for the report tests: Debian's chromium package driven by Playwright
(PyPI's playwright, its own browser download unused: executable_path points at the system
browser). .ci/run installs chromium when it is missing; REFRENDER_REQUIRE_BROWSER=1 turns
"no browser" from a skip into a failure.

    with chromium_page() as page:
        page.goto(url); page.screenshot(path=...)
"""

from __future__ import annotations

import contextlib
import os
import shutil

import pytest

BROWSERS = ("/usr/bin/chromium", "/usr/bin/chromium-browser")
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run"]
REQUIRE = os.environ.get("REFRENDER_REQUIRE_BROWSER") == "1"


def _unavailable(reason: str):
    if REQUIRE:
        pytest.fail(f"REFRENDER_REQUIRE_BROWSER=1 but {reason}")
    pytest.skip(reason)


def browser_path() -> str:
    for path in BROWSERS:
        if os.path.exists(path):
            return path
    found = shutil.which("chromium")
    if not found:
        _unavailable("no chromium (Debian: apt-get install -y chromium)")
    return found


@contextlib.contextmanager
def chromium_page(width: int = 1400, height: int = 1000):
    """A Playwright page in headless system Chromium (skips, or fails under REQUIRE, without one)."""
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        _unavailable("playwright is not installed (pip install -e '.[test]')")
    path = browser_path()
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=path, args=ARGS, headless=True)
        try:
            page = browser.new_page(viewport={"width": width, "height": height})
            yield page
        finally:
            browser.close()
