"""Fixtures for the raster tests: the OpenGL twin (Mesa llvmpipe through moderngl/EGL).

The llvmpipe cross-checks (tests/raster/test_llvmpipe_*.py) skip with the reason
when no GL 4.3 context can be made, except under REFRENDER_REQUIRE_LLVMPIPE=1
(.ci/run, see tests/conftest.py), where the same condition is a failure.
"""

import os

import pytest


@pytest.fixture(scope="session")
def twin():
    """One GLTwin (EGL context) shared by every cross-check in the session."""
    import gltwin  # tools/ is put on sys.path by tests/conftest.py

    try:
        gl_twin = gltwin.GLTwin()
    except gltwin.GLUnavailable as exc:
        if os.environ.get("REFRENDER_REQUIRE_LLVMPIPE") == "1":
            pytest.fail(f"llvmpipe cross-check required but unavailable: {exc}")
        pytest.skip(str(exc))
    print(f"\nOpenGL twin: {gl_twin.renderer}, {gl_twin.version}")
    return gl_twin
