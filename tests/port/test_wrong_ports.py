"""A profile never hides a wrong formula: deliberately wrong ports fail `refrender compare`
with the exact profile and with the gpu profile, also at the gpu profile's loosest (a port
that reports no GL_SUBPIXEL_BITS is judged with GL 4.3's minimum, 4 bits).

Wrong GLSL (run on this GL through `port run --shaders`): the G-buffer normal renormalised
(a natural port's mistake, docs/scene.md: up to 11 LSB on rocks; the sea's zero normal is
left alone so that only the subtle part remains) and the fog 10% too strong. Wrong arrays
(post-edited): a depth bias of 64 units (a DEPTH24 bound of 4 and the
snapping of a 4-bit GPU allow up to about 60 on the bottom face) and positions off by a
relative 2^-16."""

import json

import numpy as np
import pytest

from tests.port.conftest import VIEW, cli, edit_run_json

pytestmark = pytest.mark.slow  # wrong ports run on llvmpipe and judged

RENORMALISED = ("fragNormal = vec4(vNormal * 0.5 + 0.5, w);",
                "fragNormal = vec4((w > 0.0 ? normalize(vNormal) : vNormal) * 0.5 + 0.5, w);")
FOG_10 = ("clamp(distance / fogDistance, 0.0, 1.0)", "clamp(distance / fogDistance * 1.1, 0.0, 1.0)")
WRONG_GLSL = {"renormalised-normals": ("gbuffer.glsl", RENORMALISED, "gbuffer/*/normal"),
              "fog-10-percent": ("fog.glsl", FOG_10, "final/fog")}


def verdicts(capsys, folder, tmp_path):
    """{(profile, loosest): (exit status, failing stages)}."""
    out = {}
    for profile in ("exact", "gpu"):
        report = tmp_path / f"{profile}.html"
        rc, _, err = cli(capsys, "compare", folder, "--profile", profile, "--report", report, "-q")
        out[profile] = (rc, json.loads(report.with_suffix(".json").read_text())["failing_stages"])
    edit_run_json(folder, lambda m: m["gl"].pop("GL_SUBPIXEL_BITS", None))
    rc, _, _ = cli(capsys, "compare", folder, "--profile", "gpu", "--report", tmp_path / "loose.html", "-q")
    out["gpu-4-bits"] = (rc, json.loads((tmp_path / "loose.json").read_text())["failing_stages"])
    return out


def failing_counts(folder, profile):
    name = {"gpu-4-bits": "loose"}.get(profile, profile)
    summary = json.loads((folder / f"{name}.json").read_text())
    return {s["name"]: s["counts"]["failed"] for s in summary["stages"] if not s["passed"]}


@pytest.mark.llvmpipe
@pytest.mark.parametrize("wrong", sorted(WRONG_GLSL))
def test_wrong_glsl_fails_every_profile(capsys, twin, tmp_path, wrong):
    file, (right, bad), must_fail = WRONG_GLSL[wrong]
    glsl = tmp_path / "glsl"
    assert cli(capsys, "port", "shaders", "-o", glsl)[0] == 0
    text = (glsl / file).read_text()
    assert text.count(right) == 1
    (glsl / file).write_text(text.replace(right, bad))
    run = tmp_path / "run"
    assert cli(capsys, "port", "run", "-q", "-o", run, "--size", 48, "--shaders", glsl, *VIEW)[0] == 0
    for profile, (rc, failing) in verdicts(capsys, run, tmp_path).items():
        print(f"{wrong}, {profile}: {failing_counts(tmp_path, profile)}")
        assert rc == 1, profile
        assert any(__import__("fnmatch").fnmatch(s, must_fail) for s in failing), (profile, failing)


def _depth_bias(run):
    path = run / "gbuffer" / "negy" / "depth.npy"
    np.save(path, np.load(path) + np.uint32(64))


def _position_scale(run):
    path = run / "gbuffer" / "posz" / "position.npy"
    p = np.load(path)
    p[..., :3] *= np.float32(1 + 2 ** -16)
    np.save(path, p)


@pytest.mark.parametrize("edit, stage", [(_depth_bias, "gbuffer/negy/depth"),
                                         (_position_scale, "gbuffer/posz/position")])
def test_wrong_arrays_fail_every_profile(capsys, run_copy, tmp_path, edit, stage):
    edit(run_copy)
    for profile, (rc, failing) in verdicts(capsys, run_copy, tmp_path).items():
        assert rc == 1 and failing == [stage], (profile, failing)
