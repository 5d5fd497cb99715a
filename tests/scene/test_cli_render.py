"""`refrender render | animate | gbuffer`: outputs, options, clean errors."""

import json
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from refrender.cli import main

SIZE = "24"


def test_render_writes_png(tmp_path, capsys):
    out = tmp_path / "u.png"
    assert main(["render", "--size", SIZE, "-q", "-o", str(out), "--frame", "3", "--yaw", "10"]) == 0
    img = np.asarray(Image.open(out))
    assert img.shape == (24, 24, 3) and img.dtype == np.uint8  # RGB: what a window shows
    # --time picks the nearest frame: 3 * 0.04 s
    out2 = tmp_path / "t.png"
    assert main(["render", "--size", SIZE, "-q", "-o", str(out2), "--time", "0.12", "--yaw", "10"]) == 0
    assert np.array_equal(np.asarray(Image.open(out2)), img)
    assert "frame 3" in capsys.readouterr().out
    # the PNG says how to reproduce it: the full config and the view (one tEXt chunk)
    info = json.loads(Image.open(out).text["refrender"])
    assert (info["size"], info["frame"], info["yaw"], info["pitch"]) == (24, 3, 10.0, 0.0)
    assert info["config"]["winSize"] == 24 and info["config"]["timeStep"] == 0.04
    assert {"refrender", "source_digest", "config_digest"} <= set(info)


def test_render_writes_what_a_window_shows_not_the_framebuffers_alpha(tmp_path):
    """The frame's alpha is below 255 where seaweed is blended (SRC_ALPHA, ONE_MINUS_SRC_ALPHA
    writes alpha too); a window shows no alpha, and neither does the PNG: colour type 2 (RGB,
    PNG spec 11.2.2), no tRNS chunk, and the framebuffer's RGB unchanged."""
    from refrender.scene.config import load_config
    from refrender.scene.render import Scene

    out = tmp_path / "u.png"
    assert main(["render", "--size", SIZE, "-q", "-o", str(out), "--frame", "3", "--yaw", "10"]) == 0
    frame = Scene(load_config().replace(winSize=int(SIZE))).render(frame=3, yaw=10)
    assert frame[..., 3].min() < 255  # the case this test is about
    data = out.read_bytes()
    assert data[12:16] == b"IHDR" and data[25] == 2 and b"tRNS" not in data
    with Image.open(out) as im:
        assert im.mode == "RGB" and "transparency" not in im.info
        assert np.array_equal(np.asarray(im), frame[..., :3])


@pytest.mark.parametrize("name", ["frames", "swim.png"])
def test_animate_writes_what_a_window_shows(tmp_path, name):
    """A folder's PNGs and an APNG's frames are RGB too: the frames' RGB, unchanged."""
    from refrender.scene.config import load_config
    from refrender.scene.render import Scene

    out = tmp_path / name
    assert main(["animate", "--size", SIZE, "-q", "--frames", "4", "-o", str(out)]) == 0
    scene = Scene(load_config().replace(winSize=int(SIZE)))
    frames = [scene.render(frame=k) for k in range(4)]
    assert min(f[..., 3].min() for f in frames) < 255
    if out.is_dir():
        written = [Image.open(out / f"frame_{k:05d}.png") for k in range(4)]
    else:
        with Image.open(out) as apng:
            written = []
            for k in range(4):
                apng.seek(k)
                written.append(apng.copy())
            assert apng.mode == "RGB"
    for k, im in enumerate(written):
        assert im.mode == "RGB" and np.array_equal(np.asarray(im), frames[k][..., :3]), k


def test_render_default_output_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["render", "--size", SIZE, "-q"]) == 0
    assert (tmp_path / "underwater.png").is_file()


@pytest.mark.parametrize("args,message", [
    (["--size", "0"], "--size 0"),
    (["--size", "99999"], "--size 99999"),
    (["--frame", "-1"], "--frame -1"),
    (["--time", "nan"], "--time nan"),
    (["-o", "x.jpg"], ".png"),
    (["--yaw", "inf"], "--yaw"),
])
def test_render_bad_options_exit_2_without_output(tmp_path, capsys, args, message):
    assert main(["render", "-q", "--size", SIZE, "-o", str(tmp_path / "x.png")] + args) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert not (tmp_path / "x.png").exists()


def test_bad_config_exits_2_no_traceback(tmp_path):
    bad = tmp_path / "bad.cfg"
    bad.write_text("winSize=64\nrocksNum=-3\n")
    out = tmp_path / "x.png"
    r = subprocess.run([sys.executable, "-m", "refrender", "render", "--config", str(bad), "-o", str(out)],
                       capture_output=True, text=True)
    assert r.returncode == 2
    assert "bad.cfg:2" in r.stderr and "rocksNum" in r.stderr and "Traceback" not in r.stderr
    assert not out.exists()


@pytest.mark.parametrize("name", ["a.gif", "a.png", "a.webp", "frames"])
def test_animate_formats(tmp_path, name):
    out = tmp_path / name
    assert main(["animate", "--frames", "3", "--fps", "10", "--size", "16", "-q", "-o", str(out)]) == 0
    if name == "frames":
        assert sorted(p.name for p in out.iterdir()) == [f"frame_{i:05d}.png" for i in range(3)]
    else:
        im = Image.open(out)
        assert getattr(im, "n_frames", 1) == 3


def test_animate_rejects_unknown_format(tmp_path, capsys):
    assert main(["animate", "--frames", "2", "-q", "-o", str(tmp_path / "a.mp4")]) == 2
    assert ".mp4" in capsys.readouterr().err


def test_gbuffer_export(tmp_path):
    assert main(["gbuffer", "--size", "16", "-q", "-o", str(tmp_path / "g")]) == 0
    g = tmp_path / "g"
    for name in ("color", "normal", "position", "depth"):
        assert Image.open(g / f"{name}.png").size == (64, 48)  # 4 x 3 faces of 16
    data = np.load(g / "gbuffer.npz")
    assert data["color"].shape == (6, 16, 16, 4) and data["color"].dtype == np.uint8
    assert data["position"].dtype == np.float32 and data["depth"].dtype == np.uint32
    assert sorted(data.files) == ["color", "depth", "normal", "position"]
    meta = json.loads((g / "gbuffer.json").read_text())
    assert meta["size"] == 16 and meta["config"]["winSize"] == 16     # the effective config
    assert len(meta["source_digest"]) == 64 and meta["arrays"]["depth"]["shape"] == [6, 16, 16]


def test_help_reads_well():
    for cmd in ("render", "animate", "gbuffer"):
        with pytest.raises(SystemExit) as e:
            main([cmd, "--help"])
        assert e.value.code == 0
