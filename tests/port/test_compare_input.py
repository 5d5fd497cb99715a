"""`refrender compare` on folders made from refrender's own stages (no GL): a perfect port
passes; bad input exits 2 with one line naming what is wrong (file, key, what was expected);
profiles are checked the same way."""

import json

import numpy as np
import pytest
from PIL import Image

from tests.port.conftest import cli, edit_run_json


def one_line_error(err):
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("refrender: error: "), err
    assert "Traceback" not in err
    return lines[0]


@pytest.mark.parametrize("profile", ["exact", "gpu"])
def test_refrender_against_itself_passes(capsys, reference_run, profile):
    rc, out, err = cli(capsys, "compare", reference_run, "--profile", profile, "-q")
    assert rc == 0, out + err
    assert out.strip().endswith("(refrender itself)") and out.startswith("PASS: 36 of 36 stages")


def test_the_table_has_a_row_per_stage(capsys, reference_run):
    rc, out, _ = cli(capsys, "compare", reference_run)
    assert rc == 0
    rows = [line for line in out.splitlines() if line.startswith(("gbuffer/", "final/", "animated/", "frame "))]
    assert len(rows) == 36 and all("100.000%" in r for r in rows)


def test_missing_stages_are_named_one_by_one(capsys, run_copy):
    (run_copy / "final" / "fog.png").unlink()
    (run_copy / "gbuffer" / "posy" / "depth.npy").unlink()
    rc, out, err = cli(capsys, "compare", run_copy)
    line = one_line_error(err)
    assert rc == 2 and out == ""
    assert "2 stage file(s) unusable" in line
    assert "gbuffer/posy/depth.npy (missing)" in line and "final/fog.png (missing)" in line


def test_wrong_sizes_and_types_are_named(capsys, run_copy):
    Image.new("RGB", (64, 64)).save(run_copy / "frame.png")
    np.save(run_copy / "gbuffer" / "posx" / "position.npy", np.zeros((48, 48, 4), np.float64))
    rc, _, err = cli(capsys, "compare", run_copy)
    line = one_line_error(err)
    assert rc == 2
    assert "frame.png (expected a 48x48 RGBA 8-bit PNG, got PNG RGB 64x64)" in line
    assert "gbuffer/posx/position.npy (expected <f4 (48, 48, 4), got <f8 (48, 48, 4))" in line


@pytest.mark.parametrize("change, expected", [
    (lambda m: m.pop("frame"), '"frame": expected the animation frame, an integer >= 0, got null'),
    (lambda m: m.update(size=64), '"size" 64 differs from "config" winSize 48'),
    (lambda m: m["config"].pop("seed"), '"config": missing keywords seed'),
    (lambda m: m["config"].update(sede=3), "unknown keyword 'sede' (did you mean 'seed'?)"),
    (lambda m: m["gl"].pop("GL_RENDERER"), '"gl": "GL_RENDERER": expected the string glGetString returns'),
    (lambda m: m.update(format="something"), 'expected "format": "refrender-port-run"'),
    (lambda m: m.update(stages=["final/nope"]), '"stages": expected a non-empty list of stage names'),
])
def test_bad_run_json_is_one_line(capsys, run_copy, change, expected):
    edit_run_json(run_copy, change)
    rc, _, err = cli(capsys, "compare", run_copy)
    assert rc == 2 and expected in one_line_error(err)


def test_not_a_run_folder(capsys, tmp_path):
    rc, _, err = cli(capsys, "compare", tmp_path)
    assert rc == 2 and "run.json: missing" in one_line_error(err)
    (tmp_path / "run.json").write_text("{\n  \"size\": 48,\n  oops\n}")
    rc, _, err = cli(capsys, "compare", tmp_path)
    assert rc == 2 and "run.json line 3: not valid UTF-8 JSON" in one_line_error(err)


def test_a_subset_of_stages(capsys, run_copy):
    (run_copy / "final" / "fog.png").unlink()
    rc, out, _ = cli(capsys, "compare", run_copy, "--stages", "gbuffer/*,frame", "-q")
    assert rc == 0 and out.startswith("PASS: 25 of 25 stages")
    edit_run_json(run_copy, lambda m: m.update(stages=["final/lit", "frame"]))
    rc, out, _ = cli(capsys, "compare", run_copy, "-q")
    assert rc == 0 and out.startswith("PASS: 2 of 2 stages")
    rc, _, err = cli(capsys, "compare", run_copy, "--stages", "final/nothing*")
    assert rc == 2 and "matches no stage" in one_line_error(err)


@pytest.mark.parametrize("text, expected", [
    ("name = 'x'\n[unorm8]\ntolerance = 1\n", "[unorm8] reason: every bound needs its reason"),
    ("name = 'x'\n[unorm8]\ntolerance = -1\nreason = 'r'\n", "[unorm8] tolerance: expected an integer 0 to 255"),
    ("name = 'x'\n[unorm8]\ntolerence = 1\nreason = 'r'\n", "[unorm8] unknown key 'tolerence'"),
    ("name = 'x'\n[colour]\nreason = 'r'\n", "unknown table or key 'colour'"),
    ("name = x\n", "not valid TOML"),
])
def test_bad_profiles_are_one_line(capsys, reference_run, tmp_path, text, expected):
    path = tmp_path / "p.toml"
    path.write_text(text)
    rc, _, err = cli(capsys, "compare", reference_run, "--profile", path)
    assert rc == 2 and expected in one_line_error(err)


def test_unknown_profile_names_the_shipped_ones(capsys, reference_run):
    rc, _, err = cli(capsys, "compare", reference_run, "--profile", "gpuu")
    assert rc == 2 and "neither a shipped profile (exact, gpu) nor a TOML file" in one_line_error(err)


def test_every_shipped_profile_gives_its_reasons():
    from refrender.port.profiles import load_profile, shipped_profiles

    assert shipped_profiles() == ["exact", "gpu"]
    for name in shipped_profiles():
        p = load_profile(name)
        assert set(p.reasons) == {"unorm8", "float32", "depth24", "raster", "verdict", "bias"}
    exact, gpu = load_profile("exact"), load_profile("gpu")
    assert (exact.unorm8, exact.ulps, exact.depth24, exact.raster, exact.max_failing) == (0, 0, 0, False, 0)
    assert (gpu.unorm8, gpu.ulps, gpu.depth24, gpu.raster, gpu.max_failing) == (2, 8, 4, True, 0)
    assert gpu.snap_shift(8) == 2 * (2 ** -9 + 2 ** -9) and gpu.snap_shift() == 2 * (2 ** -5 + 2 ** -9)
    assert (gpu.grid, gpu.texel_radius, gpu.partial_per_size, gpu.bias_mean, gpu.bias_values) == (2, 2, 1.0, 1.0, 100)
    assert (exact.partial_per_size, exact.bias_values) == (0.0, 0)


def test_the_summary_json_beside_the_report(capsys, reference_run, tmp_path):
    out = tmp_path / "r.html"
    rc, _, _ = cli(capsys, "compare", reference_run, "--report", out, "-q")
    summary = json.loads(out.with_suffix(".json").read_text())
    assert rc == 0 and summary["verdict"] == "pass" and len(summary["stages"]) == 36
    assert summary["commands"]["compare"] == f"refrender compare {reference_run} --profile exact --report {out}"
    assert summary["refrender"]["config"]["winSize"] == 48 and summary["run"]["gl"]["GL_RENDERER"]
    assert all(s["identical_share"] == 1.0 and s["first_difference"] is None for s in summary["stages"])
    rc, _, err = cli(capsys, "compare", reference_run, "--report", tmp_path / "r.txt")
    assert rc == 2 and "expected a file name ending in .html" in one_line_error(err)
