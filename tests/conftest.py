"""Shared pytest setup.

REFRENDER_REQUIRE_LLVMPIPE=1 (set by .ci/run) turns the llvmpipe cross-check's
skip into a failure, so CI cannot pass without having compared against real OpenGL;
REFRENDER_REQUIRE_BROWSER=1 does the same for the tests of HTML pages in a real
browser (tests/browser.py: the browser, browser_page fixtures).

``--golden-dask SPEC`` (or REFRENDER_GOLDEN_DASK=SPEC) renders the scene's golden cases
as tasks on Dask, local:N or tcp://HOST:PORT (tests/scene/test_scene_golden.py).
"""

import os
import sys
from pathlib import Path

import pytest

pytest_plugins = ["refrender.golden.pytest_plugin", "browser"]  # browser: tests/browser.py

ROOT = Path(__file__).resolve().parents[1]
# tools/ holds the moderngl twin used by the cross-check tests; tests/ the helpers
# that test files share (golden_helpers.py, browser.py).
for folder in (ROOT / "tools", ROOT / "tests"):
    if str(folder) not in sys.path:
        sys.path.insert(0, str(folder))

REQUIRE_LLVMPIPE = os.environ.get("REFRENDER_REQUIRE_LLVMPIPE") == "1"
# The suite's workers (pytest -n) already compile side by side: a compile helper per cold
# `refrender render` would compile the same kernels a third time. tests/test_precompile.py
# turns it on where it is the subject.
os.environ.setdefault("REFRENDER_COMPILE_HELPER", "0")


def pytest_addoption(parser):
    parser.addoption("--golden-dask", default=os.environ.get("REFRENDER_GOLDEN_DASK") or None, metavar="SPEC",
                     help="render the scene's golden cases as tasks on Dask: local:N worker processes or a "
                          "scheduler's tcp://HOST:PORT (docs/distributed.md); default: in this process")


def pytest_configure(config):
    from refrender.distributed.executor import check_spec
    from refrender.errors import UserError

    try:
        check_spec(config.getoption("golden_dask"), "--golden-dask")
    except UserError as exc:
        raise pytest.UsageError(str(exc)) from None


@pytest.fixture(scope="session")
def twin():
    """One GLTwin (an EGL OpenGL 4.3 context) shared by every cross-check in the session; the
    cross-checks skip with the reason when there is none, except under
    REFRENDER_REQUIRE_LLVMPIPE=1, where that is a failure."""
    from refrender.port.twin import GLTwin, GLUnavailable

    try:
        gl_twin = GLTwin()
    except GLUnavailable as exc:
        if REQUIRE_LLVMPIPE:
            pytest.fail(f"llvmpipe cross-check required but unavailable: {exc}")
        pytest.skip(str(exc))
    print(f"\nOpenGL twin: {gl_twin.renderer}, {gl_twin.version}")
    return gl_twin


class TileKernels:
    """A stand-in numba cache folder (``numba``, NUMBA_CACHE_DIR) and kernel folder under a
    test's own REFRENDER_CACHE_DIR, holding what refrender/compile_notice.py counts: a tile
    kernel's index file, and its generated module naming the units it binds (refrender/
    jitcache.py's cached_kernels counts it only where those are this tree's)."""

    def __init__(self, base: Path):
        self.base, self.numba = base, base / "numba"

    def add(self, stem: str, current: bool = True, index: str = "run-10.0.py311.nbi") -> None:
        from refrender import jitcache

        unit = min(jitcache.current_units()) if current else "0" * jitcache.DIGEST_LEN   # no tree's unit
        module = jitcache.kernels_dir() / f"{stem}.py"
        module.parent.mkdir(parents=True, exist_ok=True)
        module.write_text(f"# Generated\n{jitcache.UNITS_MARK} {unit}\n")
        entries = self.numba / "kernels"
        entries.mkdir(parents=True, exist_ok=True)
        (entries / f"{stem}.{index}").write_bytes(b"")

    def remove(self, stem: str) -> None:
        for entry in (self.numba / "kernels").glob(f"{stem}.*"):
            entry.unlink()


@pytest.fixture
def tile_kernels(tmp_path, monkeypatch):
    """An empty TileKernels cache, in NUMBA_CACHE_DIR and REFRENDER_CACHE_DIR for the test."""
    cache = TileKernels(tmp_path / "refrender-cache")
    monkeypatch.setenv("REFRENDER_CACHE_DIR", str(cache.base))
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(cache.numba))
    return cache
