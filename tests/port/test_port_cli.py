"""`refrender port run` on this machine's GL (Mesa llvmpipe in CI), then `refrender compare`
with the exact profile: every stage bit-identical at 48 px (the goldens' size) and 80 px
(not a power of two). And the command's clear errors: no GL 4.3 context, no moderngl, a
shader that does not compile (the driver's log with file and line)."""

import json
import re

import pytest

from tests.port.conftest import VIEW, cli

pytestmark = pytest.mark.llvmpipe


@pytest.mark.parametrize("size", [48, 80])
def test_port_run_then_compare_exact(capsys, port_runs, tmp_path, size):
    folder = port_runs(size)
    meta = json.loads((folder / "run.json").read_text())
    assert meta["size"] == size and meta["frame"] == 10 and meta["camera"] == {"yaw": 0.0, "pitch": -15.0}
    assert meta["gl"]["GL_RENDERER"] and meta["gl"]["GL_VERSION"] and meta["config"]["winSize"] == size
    assert meta["command"] == f"refrender port run -o {folder} --size {size} --frame 10 --yaw 0 --pitch -15"
    report = tmp_path / "exact.html"
    rc, out, err = cli(capsys, "compare", folder, "--profile", "exact", "--report", report)
    print(out)
    assert rc == 0, out + err
    summary = json.loads(report.with_suffix(".json").read_text())
    assert len(summary["stages"]) == 36
    assert all(s["identical_share"] == 1.0 and s["passed"] for s in summary["stages"])


def test_the_gpu_profile_passes_the_shipped_port(capsys, port_runs):
    rc, out, err = cli(capsys, "compare", port_runs(48), "--profile", "gpu", "-q")
    assert rc == 0, out + err


def test_port_run_writes_the_same_bytes_twice(capsys, port_runs, tmp_path):
    from tests.port.test_layout import digests

    again = tmp_path / "again"
    rc, _, err = cli(capsys, "port", "run", "-q", "-o", again, "--size", 48, *VIEW)
    assert rc == 0, err
    first, second = digests(port_runs(48)), digests(again)
    first.pop("run.json"), second.pop("run.json")      # it names the folder
    assert first == second and len(first) == 36


def one_line(err):
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("refrender: error: ") and "Traceback" not in err, err
    return lines[0]


def test_a_shader_that_does_not_compile(capsys, twin, tmp_path):
    glsl = tmp_path / "glsl"
    assert cli(capsys, "port", "shaders", "-o", glsl)[0] == 0
    text = (glsl / "fog.glsl").read_text().splitlines()
    line = next(i for i, t in enumerate(text, 1) if "return mix(" in t)
    text[line - 1] = text[line - 1].replace("seaColor", "seaColour")
    (glsl / "fog.glsl").write_text("\n".join(text) + "\n")
    out = tmp_path / "run"
    rc, _, err = cli(capsys, "port", "run", "-q", "-o", out, "--size", 16, "--shaders", glsl)
    message = one_line(err)
    assert rc == 2 and not out.exists()
    assert re.search(rf"program '\w+', fragment shader does not compile on this GL: {re.escape(str(glsl))}/fog.glsl:"
                     rf"{line}: error: .*seaColour", message), message


def test_a_missing_shader_file(capsys, tmp_path):
    (tmp_path / "glsl").mkdir()
    rc, _, err = cli(capsys, "port", "run", "-q", "-o", tmp_path / "run", "--size", 16, "--shaders", tmp_path / "glsl")
    assert rc == 2 and "no such GLSL file" in one_line(err) and not (tmp_path / "run").exists()


def test_no_gl_context(capsys, tmp_path, monkeypatch):
    from refrender.port import twin

    def no_context(self):
        raise twin.GLUnavailable("no OpenGL 4.3 context through moderngl/EGL: eglInitialize failed (0x3001)")
    monkeypatch.setattr(twin.GLTwin, "__init__", no_context)
    rc, _, err = cli(capsys, "port", "run", "-q", "-o", tmp_path / "run", "--size", 16)
    message = one_line(err)
    assert rc == 2 and not (tmp_path / "run").exists()
    assert "no OpenGL 4.3 context" in message and "Mesa's llvmpipe" in message


def test_no_moderngl(capsys, tmp_path, monkeypatch):
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "moderngl" else real(name, *a))
    rc, _, err = cli(capsys, "port", "run", "-q", "-o", tmp_path / "run", "--size", 16)
    assert rc == 2 and "pip install 'refrender[gl]'" in one_line(err)


def test_bad_options_before_any_work(capsys, tmp_path):
    (tmp_path / "taken").mkdir()
    (tmp_path / "taken" / "mine.txt").write_text("x")
    for argv, expected in ((["-o", tmp_path / "taken"], "has no run.json"),
                           (["-o", tmp_path / "r", "--frame", "-1"], "--frame -1: expected a frame number >= 0"),
                           (["-o", tmp_path / "r", "--size", "0"], "--size 0: expected 1 to 4096"),
                           (["-o", tmp_path / "r", "--stages", "nope"], "matches no stage")):
        rc, _, err = cli(capsys, "port", "run", "-q", *argv)
        assert rc == 2 and expected in one_line(err)
