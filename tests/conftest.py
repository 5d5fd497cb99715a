"""Shared pytest setup.

REFRENDER_REQUIRE_LLVMPIPE=1 (set by .ci/run) turns the llvmpipe cross-check's
skip into a failure, so CI cannot pass without having compared against real OpenGL;
REFRENDER_REQUIRE_BROWSER=1 does the same for the tests of HTML pages in a real
browser (tests/browser.py: the browser, browser_page fixtures).
"""

import os
import sys
from pathlib import Path

pytest_plugins = ["refrender.golden.pytest_plugin", "browser"]  # browser: tests/browser.py

ROOT = Path(__file__).resolve().parents[1]
# tools/ holds the moderngl twin used by the cross-check tests; tests/ the helpers
# that test files share (golden_helpers.py, browser.py).
for folder in (ROOT / "tools", ROOT / "tests"):
    if str(folder) not in sys.path:
        sys.path.insert(0, str(folder))

REQUIRE_LLVMPIPE = os.environ.get("REFRENDER_REQUIRE_LLVMPIPE") == "1"
