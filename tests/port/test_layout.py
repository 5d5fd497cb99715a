"""The exchange layout's files: names, formats, orientation, atomic writes, the umask,
determinism (same stages, same bytes)."""

import hashlib
import os

import numpy as np
import pytest

from refrender.errors import UserError
from refrender.port import layout


def digests(folder):
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def test_the_stage_list():
    names = [s.name for s in layout.stages()]
    assert len(names) == 6 * 4 + 6 + 5 + 1
    assert names[:4] == ["gbuffer/posx/color", "gbuffer/posx/normal", "gbuffer/posx/position", "gbuffer/posx/depth"]
    assert names[24:] == ["final/albedo", "final/lit", "final/caustics", "final/surface", "final/fog", "final/all",
                          "animated/seaweed", "animated/bubbles", "animated/rays", "animated/fish", "animated/snow",
                          "frame"]
    assert [layout.stage_file(layout.STAGES[n]) for n in ("gbuffer/negz/position", "gbuffer/negz/depth", "frame")] == \
        ["gbuffer/negz/position.npy", "gbuffer/negz/depth.npy", "frame.png"]


def test_files_round_trip_in_the_layouts_orientation(reference_run):
    """Faces as stored (row 0 = t = 0), window images upright: what refrender's arrays hold."""
    from refrender.port.run import scene_for
    from refrender.scene.config import load_config

    run = layout.read_run(reference_run)
    scene = scene_for(load_config().replace(winSize=48))
    g = scene.gbuffer(48).arrays()
    for i, face in enumerate(layout.FACES):
        for a in layout.ATTACHMENTS:
            assert np.array_equal(run.arrays[f"gbuffer/{face}/{a}"], g[a][i])
    assert np.array_equal(run.arrays["frame"], scene.render(frame=10, yaw=0.0, pitch=-15.0))
    assert run.arrays["gbuffer/posx/depth"].dtype == np.dtype("<u4")
    assert (run.size, run.frame, run.yaw, run.pitch) == (48, 10, 0.0, -15.0)


def test_same_stages_same_bytes(reference_run, tmp_path):
    run = layout.read_run(reference_run)
    for name in ("a", "b"):
        layout.write_run(tmp_path / name, run.meta, run.arrays)
    assert digests(tmp_path / "a") == digests(tmp_path / "b") == digests(reference_run)


@pytest.mark.parametrize("mask", [0o022, 0o027])
def test_files_follow_the_umask(reference_run, tmp_path, mask):
    run = layout.read_run(reference_run, [layout.STAGES["frame"], layout.STAGES["gbuffer/posx/depth"]])
    old = os.umask(mask)
    try:
        layout.write_run(tmp_path / "out", run.meta, run.arrays)
    finally:
        os.umask(old)
    for path in [tmp_path / "out", *(tmp_path / "out").rglob("*")]:
        want = (0o777 if path.is_dir() else 0o666) & ~mask
        assert path.stat().st_mode & 0o777 == want, path


def test_a_failure_leaves_nothing(reference_run, tmp_path, monkeypatch):
    run = layout.read_run(reference_run)
    calls = []

    def failing_encode(stage, array):
        calls.append(stage.name)
        if len(calls) == 5:
            raise OSError("disk full")
        return real(stage, array)
    real = layout.stage_file_bytes
    monkeypatch.setattr(layout, "stage_file_bytes", failing_encode)
    with pytest.raises(OSError):
        layout.write_run(tmp_path / "out", run.meta, run.arrays)
    assert list(tmp_path.iterdir()) == []


def test_an_earlier_run_is_replaced_anything_else_refused(reference_run, tmp_path):
    run = layout.read_run(reference_run, [layout.STAGES["frame"]])
    out = tmp_path / "out"
    layout.write_run(out, run.meta, run.arrays)
    (out / "stale.txt").write_text("from before")
    layout.write_run(out, run.meta, run.arrays)
    assert not (out / "stale.txt").exists() and sorted(p.name for p in tmp_path.iterdir()) == ["out"]
    other = tmp_path / "mine"
    other.mkdir()
    (other / "notes.txt").write_text("keep me")
    with pytest.raises(UserError, match="is not empty and has no run.json"):
        layout.write_run(other, run.meta, run.arrays)
    assert (other / "notes.txt").read_text() == "keep me"
