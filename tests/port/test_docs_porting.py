"""docs/porting.md can be followed from zero: its ```sh blocks run as written, in an empty
folder, with this environment's refrender; and it stands alone (it cites no file that a
clone does not have)."""

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow  # porting.md's commands run as written (port runs, compares)

DOC = Path(__file__).resolve().parents[2] / "docs" / "porting.md"


def sh_blocks(text):
    return re.findall(r"^```sh\n(.*?)^```", text, re.S | re.M)


@pytest.mark.llvmpipe
def test_the_commands_run_as_written(twin, tmp_path):
    blocks = sh_blocks(DOC.read_text(encoding="utf-8"))
    assert blocks, "docs/porting.md has no ```sh block"
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}")
    for block in blocks:
        done = subprocess.run(["bash", "-euo", "pipefail", "-c", block], cwd=tmp_path, env=env,
                              capture_output=True, text=True, timeout=900)
        assert done.returncode == 0, f"{block}\n{done.stdout}\n{done.stderr}"
    for path in ("assets/assets.json", "inputs/frame_00010.json", "glsl/programs/final.frag",
                 "run48/run.json", "run48/gbuffer/posx/depth.npy", "report48.html", "report48.json"):
        assert (tmp_path / path).is_file(), path


def test_the_guide_stands_alone():
    text = DOC.read_text(encoding="utf-8")
    for name in ("SCENE.md", "GL43.md", "GOLDEN.md", "../shared"):
        assert name not in text, name
    for link in re.findall(r"\]\(([^)#]+)\)", text):
        if not link.startswith("http"):
            assert (DOC.parent / link).exists(), link
