"""The shipped port on a third GL: Mesa zink (OpenGL on Vulkan) over lavapipe, Mesa's
CPU Vulkan driver (Debian: mesa-vulkan-drivers). zink compiles GLSL through its own path
(NIR to SPIR-V) and lavapipe rasterizes with llvmpipe's code, so the stages must come out
bit-identical: `exact` passes (docs/crosscheck.md, "Mesa zink"). The gpu profile's verdict
is printed, not asserted. Skipped, with the reason, where this Mesa has no zink or no
lavapipe."""

import json
import os
import subprocess
import sys

import pytest

from tests.port.conftest import VIEW, cli

pytestmark = pytest.mark.slow  # the port on zink

# LIBGL_ALWAYS_SOFTWARE makes EGL load Mesa's software screen, and GALLIUM_DRIVER picks zink
# there (with MESA_LOADER_DRIVER_OVERRIDE=zink alone, eglInitialize fails without /dev/dri)
ZINK = {"LIBGL_ALWAYS_SOFTWARE": "1", "GALLIUM_DRIVER": "zink"}


def test_zink_on_lavapipe_is_exact(capsys, tmp_path):
    run = tmp_path / "zink48"
    runtime = tmp_path / "xdg"          # zink's window-system code wants one, even headless
    runtime.mkdir(mode=0o700)
    env = dict(os.environ, XDG_RUNTIME_DIR=str(runtime), **ZINK)
    done = subprocess.run([sys.executable, "-m", "refrender", "port", "run", "-q", "-o", str(run), "--size", "48",
                           *VIEW], env=env, capture_output=True, text=True, timeout=600)
    if done.returncode == 2 and "no OpenGL 4.3 context" in done.stderr:
        pytest.skip(f"no zink on lavapipe here: {done.stderr.strip().splitlines()[-1]}")
    assert done.returncode == 0, done.stderr
    renderer = json.loads((run / "run.json").read_text())["gl"]["GL_RENDERER"]
    if not renderer.startswith("zink"):
        pytest.skip(f"GALLIUM_DRIVER=zink gave {renderer}")
    rc, out, _ = cli(capsys, "compare", run, "--profile", "exact", "-q")
    assert rc == 0, out
    rc, out, _ = cli(capsys, "compare", run, "--profile", "gpu", "-q")
    print(f"{renderer}: gpu profile: {out.strip()}")
