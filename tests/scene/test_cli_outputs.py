"""Where the commands write (issue 13 items 3, 6, 10; issue 12 items 8, 9): outputs checked
before rendering, folders replaced as a whole, modes from the umask, the camera's ranges."""

import os
import stat

import pytest
from PIL import Image

import refrender.scene.render as render_module
from refrender.cli import main


@pytest.fixture
def no_render(monkeypatch):
    """Fail the test if a command gets as far as building the scene."""
    def refuse(*args, **kwargs):
        raise AssertionError("rendered before checking the output")
    monkeypatch.setattr(render_module, "Scene", refuse)


def error_of(capsys, argv) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    return err


# ----------------------------------------------------------------- item 3: before rendering

def test_unwritable_render_output_is_found_before_rendering(no_render, capsys):
    assert "cannot write in /proc" in error_of(capsys, ["render", "-q", "-o", "/proc/o.png"])


def test_a_folder_without_write_permission(no_render, capsys, tmp_path, monkeypatch):
    import tempfile

    real = tempfile.mkstemp

    def denied(*args, dir=None, **kwargs):
        if dir is not None and str(dir).startswith(str(tmp_path)):
            raise PermissionError(13, "Permission denied")
        return real(*args, dir=dir, **kwargs)

    monkeypatch.setattr(tempfile, "mkstemp", denied)  # (chmod 555 does not stop root)
    err = error_of(capsys, ["render", "-q", "-o", str(tmp_path / "x.png")])
    assert "Permission denied" in err


def test_animate_into_an_existing_file_as_a_folder(no_render, capsys, tmp_path):
    (tmp_path / "f").write_text("mine")
    assert "exists and is not a folder" in error_of(capsys, ["animate", "-q", "-o", str(tmp_path / "f")])
    assert (tmp_path / "f").read_text() == "mine"


def test_gbuffer_below_a_file(no_render, capsys, tmp_path):
    (tmp_path / "f").write_text("mine")
    assert "is not a folder" in error_of(capsys, ["gbuffer", "-q", "-o", str(tmp_path / "f" / "sub")])


def test_a_folder_of_other_files_is_never_replaced(no_render, capsys, tmp_path):
    out = tmp_path / "frames"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    err = error_of(capsys, ["animate", "-q", "-o", str(out)])
    assert "notes.txt" in err and (out / "notes.txt").read_text() == "mine"
    assert "holds files" in error_of(capsys, ["gbuffer", "-q", "-o", str(out)])


def test_a_folder_of_pngs_is_not_an_asset_bundle(capsys, tmp_path):
    out = tmp_path / "pictures"
    out.mkdir()
    (out / "holiday.png").write_bytes(b"mine")
    assert "holds files" in error_of(capsys, ["assets", "-o", str(out)])
    assert (out / "holiday.png").read_bytes() == b"mine"


# ----------------------------------------------------------------- issue 12 item 9, issue 13 item 6

def test_animate_into_a_folder_replaces_the_old_frames(tmp_path):
    out = tmp_path / "frames"
    assert main(["animate", "--size", "8", "--frames", "6", "-q", "-o", str(out)]) == 0
    assert main(["animate", "--size", "8", "--frames", "2", "-q", "-o", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["frame_00000.png", "frame_00001.png"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["frames"]  # no temporary left


def test_a_trailing_slash_means_a_folder(tmp_path):
    out = tmp_path / "x.png"
    assert main(["animate", "--size", "8", "--frames", "2", "-q", "-o", f"{out}/"]) == 0
    assert out.is_dir() and sorted(p.name for p in out.iterdir()) == ["frame_00000.png", "frame_00001.png"]


def test_render_output_with_a_trailing_slash_is_refused(no_render, capsys, tmp_path):
    assert ".png file" in error_of(capsys, ["render", "-q", "-o", f"{tmp_path / 'x.png'}/"])


def test_missing_parents_of_an_output_folder_are_made(tmp_path):
    out = tmp_path / "a" / "b" / "frames"
    assert main(["animate", "--size", "8", "--frames", "1", "-q", "-o", str(out)]) == 0
    assert [p.name for p in out.iterdir()] == ["frame_00000.png"]


# ----------------------------------------------------------------- issue 12 item 8: the umask

@pytest.fixture
def umask():
    def set_mask(mask):
        os.umask(mask)
    old = os.umask(0o022)
    yield set_mask
    os.umask(old)


@pytest.mark.parametrize("mask,file_mode,folder_mode", [(0o022, 0o644, 0o755), (0o077, 0o600, 0o700),
                                                        (0o002, 0o664, 0o775)])
def test_outputs_follow_the_umask(tmp_path, umask, mask, file_mode, folder_mode):
    umask(mask)
    runs = [(["render", "--size", "8", "-q"], "u.png"), (["animate", "--size", "8", "--frames", "2", "-q"], "a.gif"),
            (["animate", "--size", "8", "--frames", "2", "-q"], "frames"), (["gbuffer", "--size", "8", "-q"], "g"),
            (["assets"], "bundle")]
    for argv, name in runs:
        assert main(argv + ["-o", str(tmp_path / name)]) == 0
    for path in tmp_path.rglob("*"):
        mode = stat.S_IMODE(path.stat().st_mode)
        assert mode == (folder_mode if path.is_dir() else file_mode), (path, oct(mode))


# ----------------------------------------------------------------- item 10: the camera

@pytest.mark.parametrize("args,said", [
    (["--pitch", "-inf"], "--pitch -inf: expected a number of degrees from -90 to 90"),
    (["--pitch", "1000"], "--pitch 1000: expected"),
    (["--pitch", "-90.5"], "--pitch -90.5: expected"),
    (["--yaw", "1e308"], "--yaw 1e+308: expected a number of degrees from -360 to 360"),
    (["--yaw", "-1e3"], "--yaw -1000: expected"),
    (["--time", "-1e3"], "--time -1000.0: expected"),
    (["--frame", "-5"], "--frame -5: expected"),
])
def test_negative_numbers_are_values_and_ranges_are_checked(no_render, capsys, tmp_path, args, said):
    assert said in error_of(capsys, ["render", "-q", "-o", str(tmp_path / "x.png")] + args)


def test_the_camera_limits_themselves_are_accepted(tmp_path):
    out = tmp_path / "x.png"
    assert main(["render", "-q", "--size", "8", "--pitch", "-90", "--yaw", "-360", "-o", str(out)]) == 0
    assert Image.open(out).size == (8, 8)
