"""The gpu profile against a second, differently rounding GL: Mesa softpipe (4 sub-pixel
bits, float texture filtering) runs the shipped port; `exact` must fail and `gpu` pass
(docs/crosscheck.md). Skipped where this Mesa has no softpipe."""

import json
import os
import subprocess
import sys

import pytest

from tests.port.conftest import VIEW, cli

pytestmark = pytest.mark.slow  # the port on softpipe

SOFTPIPE = {"GALLIUM_DRIVER": "softpipe", "MESA_GL_VERSION_OVERRIDE": "4.3", "MESA_GLSL_VERSION_OVERRIDE": "430"}


def test_softpipe_passes_gpu_and_fails_exact(capsys, tmp_path):
    run = tmp_path / "softpipe48"
    done = subprocess.run([sys.executable, "-m", "refrender", "port", "run", "-q", "-o", str(run), "--size", "48",
                           *VIEW], env=dict(os.environ, **SOFTPIPE), capture_output=True, text=True, timeout=600)
    if done.returncode == 2 and "no OpenGL 4.3 context" in done.stderr:
        pytest.skip(f"no softpipe here: {done.stderr.strip()}")
    assert done.returncode == 0, done.stderr
    meta = json.loads((run / "run.json").read_text())
    if meta["gl"]["GL_RENDERER"] != "softpipe":
        pytest.skip(f"GALLIUM_DRIVER=softpipe gave {meta['gl']['GL_RENDERER']}")
    rc, out, _ = cli(capsys, "compare", run, "--profile", "exact", "-q")
    assert rc == 1, out
    rc, out, _ = cli(capsys, "compare", run, "--profile", "gpu", "-q")
    assert rc == 0, out
