"""`refrender sweep`: items byte-identical to `refrender render`, reruns that reuse what is
whole and the same, failed items that do not stop the others, sweep files checked first."""

import json

import numpy as np
import pytest
from PIL import Image
from cluster.cluster_helpers import needs_dask, register_by_value

from refrender.cli import main
from refrender.scene.output import png_bytes

pytestmark = pytest.mark.slow  # local Dask clusters

distributed = needs_dask()
register_by_value(__name__)

SPEC = """\
stages = ["frame", "final/lit"]
sizes = [16, 24]
frames = [0, 12]
cameras = [{ yaw = 0, pitch = 0 }, { yaw = 90, pitch = -10 }]

[configs.default]
"""


def sweep(tmp_path, *extra, spec=SPEC, out="out"):
    (tmp_path / "sweep.toml").write_text(spec, encoding="utf-8")
    rc = main(["sweep", "-q", str(tmp_path / "sweep.toml"), "-o", str(tmp_path / out), *extra])
    index = tmp_path / out / "index.json"
    return rc, json.loads(index.read_text()) if index.exists() else None


def statuses(index):
    return {item["id"]: item["status"] for item in index["items"]}


def test_sweep_on_dask_is_byte_identical_to_serial_renders(tmp_path, address):
    rc, index = sweep(tmp_path, "--dask", address)
    assert rc == 0 and set(statuses(index).values()) == {"rendered"} and len(index["items"]) == 8
    for item in index["items"]:
        png = tmp_path / "render.png"
        assert main(["render", "-q", "--size", str(item["size"]), "--frame", str(item["frame"]), "--yaw",
                     str(item["yaw"]), "--pitch", str(item["pitch"]), "-o", str(png)]) == 0
        # the same pixels (the render's file is RGB, what a window shows; the stage file keeps the
        # framebuffer's RGBA); the render's file adds its provenance chunk (tEXt "refrender"), the
        # sweep's stage file is the plain encoding (its provenance is the item's run.json)
        swept = Image.open(tmp_path / "out" / item["folder"] / "frame.png")
        rendered = Image.open(png)
        assert swept.mode == "RGBA" and rendered.mode == "RGB"
        assert np.array_equal(np.asarray(swept)[..., :3], np.asarray(rendered)), item["id"]
        assert "refrender" in rendered.text and not swept.text
        plain = png_bytes(np.asarray(swept))
        assert (tmp_path / "out" / item["folder"] / "frame.png").read_bytes() == plain, item["id"]
    rc, serial = sweep(tmp_path, out="serial")
    for item in index["items"]:
        for name in ("frame.png", "final/lit.png", "run.json"):
            assert (tmp_path / "out" / item["folder"] / name).read_bytes() == \
                (tmp_path / "serial" / item["folder"] / name).read_bytes()


def test_a_rerun_reuses_what_is_whole_and_renders_the_rest(tmp_path):
    rc, first = sweep(tmp_path)
    assert rc == 0 and set(statuses(first).values()) == {"rendered"}
    out = tmp_path / "out"
    ids = [item["id"] for item in first["items"]]
    kept = (out / ids[0] / "frame.png").stat()
    (out / ids[1] / "frame.png").write_bytes((out / ids[2] / "frame.png").read_bytes())  # other pixels
    run_json = out / ids[3] / "run.json"
    meta = json.loads(run_json.read_text())
    meta["provenance"]["numpy"] = "0.0.1"  # made by other libraries
    run_json.write_text(json.dumps(meta))
    rc, second = sweep(tmp_path)
    assert rc == 0 and second["counts"] == {"rendered": 2, "reused": 6, "failed": 0}
    assert {i for i, s in statuses(second).items() if s == "rendered"} == {ids[1], ids[3]}
    assert (out / ids[0] / "frame.png").stat().st_mtime_ns == kept.st_mtime_ns
    assert [item["sha256"] for item in second["items"]] == [item["sha256"] for item in first["items"]]


def _break_item(frame, size):
    """On a worker: items at this frame and size raise (a stand-in for a crash in the pipeline)."""
    import refrender.port.run as run

    real = getattr(run, "_real_reference_stages", run.reference_stages)
    run._real_reference_stages = real

    def broken(scene, shot, *args, **kwargs):
        if (shot.frame, shot.size) == (frame, size):
            raise RuntimeError(f"broken at frame {shot.frame}")
        return real(scene, shot, *args, **kwargs)

    run.reference_stages = broken if frame is not None else real


def test_a_failed_item_is_reported_and_the_others_go_on(tmp_path, cluster, address, capsys):
    _, client = cluster
    client.run(_break_item, 12, 24)
    try:
        rc, index = sweep(tmp_path, "--dask", address)
    finally:
        client.run(_break_item, None, None)
    err = capsys.readouterr().err
    assert rc == 1
    failed = {i: s for i, s in statuses(index).items() if s == "failed"}
    assert sorted(failed) == ["default-s24-f00012-y0-p0", "default-s24-f00012-y90-p-10"]
    assert all(e["error"] == "RuntimeError: broken at frame 12" for e in index["items"] if e["status"] == "failed")
    assert "refrender: item default-s24-f00012-y0-p0 failed: RuntimeError: broken at frame 12" in err
    assert not (tmp_path / "out" / "default-s24-f00012-y0-p0").exists()
    rc, again = sweep(tmp_path, "--dask", address)  # resumes: only the failed items are rendered
    assert rc == 0 and again["counts"] == {"rendered": 2, "reused": 6, "failed": 0}


@pytest.mark.parametrize("spec,said", [
    ("sizes2 = 3\n" + SPEC, "sweep.toml line 1: sizes2: unknown key; expected stages, sizes, frames, cameras"),
    (SPEC + "sizes2 = 3\n", "sweep.toml line 7: [configs.default] sizes2: unknown key; expected file, set"),
    (SPEC.replace("[16, 24]", "[16, 0]"), "sweep.toml line 2: sizes: expected an integer 1 to"),
    (SPEC.replace('"final/lit"', '"final/lot"'), "sweep.toml line 1: stages: 'final/lot' matches no stage"),
    (SPEC.replace("pitch = -10", "pitch = 100"), "line 4: cameras: pitch: expected degrees from -90 to 90"),
    (SPEC.replace("[0, 12]", "{ count = 5000 }"), "sweep.toml line 3: frames: 1 configs x 2 sizes x 5000 "
                                                  "frames x 2 cameras = 20,000 items, expected at most 10,000"),
    # the shipped config simulates up to the cap of 1,000,000 frames; this one up to 147,058
    (SPEC.replace("[0, 12]", "[0, 200000]") + "set = { bubblesPerGen = 10000, raysNum = 100000 }\n",
     "sweep.toml line 3: frames: frame 200,000: expected a frame number at most 147,058"),
    (SPEC + "[configs.big]\nset = { bGenNum = 3000, bubblesPerGen = 1000 }\n",
     "sweep.toml line 8: [configs.big] set: bubblesPerGen: bGenNum * bubblesPerGen = 3,000,000 bubbles"),
    (SPEC + "[configs.other]\nfile = 'nothere.cfg'\n", "nothere.cfg"),
    (SPEC.replace("sizes = [16, 24]\n", ""), "sweep.toml: sizes: missing"),
    ("sizes = [16\n", "sweep.toml: not valid TOML"),
])
def test_a_bad_sweep_file_is_refused_before_any_rendering(tmp_path, capsys, spec, said):
    rc, index = sweep(tmp_path, spec=spec)
    err = capsys.readouterr().err
    assert rc == 2 and said in err and err.count("\n") == 1 and "Traceback" not in err, err
    assert not (tmp_path / "out").exists()


def test_a_folder_that_is_not_a_sweep_is_refused(tmp_path, capsys):
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "notes.txt").write_text("mine")
    rc, _ = sweep(tmp_path)
    assert rc == 2 and "exists, is not empty and has no index.json: not an earlier output" in capsys.readouterr().err
