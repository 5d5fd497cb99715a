"""The pixel history (refrender.scene.history, docs/explain.md) against independent facts:
the pixel Scene.render stores, GL's cube-face table written out by hand (§8.13 table
8.18), the G-buffer's stored depth, eq. 2.3's depth conversion and the blend equation."""

import json
import subprocess
import sys

import numpy as np
import pytest

from refrender.errors import UserError
from refrender.scene.history.lookup import face_step

N = 48
VIEWS = [  # (x, y, frame, yaw, pitch): sand with seaweed, the surface, a corner, sun rays
    (24, 10, 10, 0.0, -20.0),
    (20, 40, 3, 45.0, 60.0),
    (0, 47, 0, -120.0, 0.0),
    (30, 30, 25, 200.0, 30.0),
]


@pytest.fixture(scope="module")
def histories(small_scene):
    return {v: small_scene.pixel_history(v[0], v[1], frame=v[2], yaw=v[3], pitch=v[4]) for v in VIEWS}


@pytest.mark.parametrize("view", VIEWS)
def test_final_colour_is_the_rendered_pixel(small_scene, histories, view):
    x, y, frame, yaw, pitch = view
    image = small_scene.render(frame=frame, yaw=yaw, pitch=pitch)
    h = histories[view]
    assert h["output"]["color"] == image[N - 1 - y, x].tolist()
    assert h["output"]["recomputed_steps_agree"]


def test_final_pass_bytes_are_the_unblended_render(small_scene, histories):
    x, y, frame, yaw, pitch = VIEWS[0]
    lit = small_scene.render(frame=frame, yaw=yaw, pitch=pitch, objects=())
    assert histories[VIEWS[0]]["final"]["bytes"] == lit[N - 1 - y, x].tolist()


# GL 4.3 table 8.18 by hand: the major axis picks the face; ties go to z, then y, then x.
FACES = [((0.9, 0.1, -0.2), "+X"), ((-0.9, 0.3, 0.1), "-X"), ((0.1, 0.8, 0.3), "+Y"), ((0.2, -0.7, 0.5), "-Y"),
         ((0.1, 0.2, 0.9), "+Z"), ((0.3, -0.2, -0.6), "-Z"), ((1.0, 1.0, 1.0), "+Z"), ((1.0, -1.0, 0.0), "-Y"),
         ((-1.0, 0.5, -1.0), "-Z")]


@pytest.mark.parametrize("direction, face", FACES)
def test_face_is_the_major_axis(direction, face):
    step = face_step(np.array(direction, np.float32))
    assert step["face"] == face and step["major_axis"] == face.lower()[0] + face.lower()[1]


def test_history_face_and_texel_follow_the_direction(histories):
    for h in histories.values():
        d = np.array(h["direction"]["result"])
        axis = int(np.argmax(np.abs(d)[::-1]))  # reversed: ties go to z, then y
        axis = 2 - axis
        sign = "+" if d[axis] >= 0 else "-"
        assert h["face"]["face"] == sign + "XYZ"[axis]
        s, t = h["face"]["s"], h["face"]["t"]
        assert (h["texel"]["i"], h["texel"]["j"]) == (min(int(s * N), N - 1), min(int(t * N), N - 1))


def test_static_depths_follow_lequal_and_end_in_the_gbuffer(small_scene, histories):
    g = small_scene.gbuffer(N)
    for h in histories.values():
        stored = 2 ** 24 - 1
        for fr in h["static"]["fragments"]:
            z24 = int(np.rint(np.float32(fr["z_w"]) * np.float32(2 ** 24 - 1)))  # eq. 2.3, b = 24
            assert (fr["depth24"], fr["stored_before"]) == (z24, stored)
            assert fr["passed"] == (z24 <= stored) == fr["written"]
            if fr["written"]:
                stored = z24
            else:
                assert "albedo_out" not in fr  # a failed fragment shows no colour
        face = ["+X", "-X", "+Y", "-Y", "+Z", "-Z"].index(h["face"]["face"])
        i, j = h["texel"]["i"], h["texel"]["j"]
        assert stored == int(g.depth[face, j, i]) == h["gbuffer"]["depth24"]
        assert h["gbuffer"]["color"] == g.color.storage[face, j, i].tolist()


def test_final_terms_follow_their_rules(histories):
    """The history prints the shader's own intermediates (final_terms) with the rules of
    shaders/final.py RULES; they obey those rules in float32 arithmetic written out here."""
    from refrender.scene.shaders import final as SF

    f32 = np.float32
    seen = set()
    for h in histories.values():
        terms = {t["term"]: t for t in h["final"]["terms"]}
        seen |= set(terms)
        for t in terms.values():
            assert t["rule"] in SF.RULES.values()
        albedo = np.array(h["final"]["albedo"][:3], np.float32)
        if "ambient" in terms:
            assert terms["ambient"]["color"] == (albedo * f32(terms["ambient"]["values"]["ambient"])).tolist()
            d = terms["diffuse"]["values"]
            assert d["lit"] == (d["N.L"] > 0)
            if d["lit"]:
                expected = np.array(terms["ambient"]["color"], np.float32) + np.array(d["diffuse"], np.float32)
                assert terms["diffuse"]["color"] == expected.tolist()
            fog = terms["fog"]["values"]
            assert fog["factor"] == float(min(max(f32(fog["distance"]) / f32(fog["fogDistance"]), f32(0)), f32(1)))
            assert terms["fog"]["color"] == h["final"]["output"][:3]
        else:
            assert terms["sea"]["color"] == terms["sea"]["values"]["seaColor"]
    assert seen == {"sea", "surface", "albedo", "ambient", "diffuse", "caustics", "fog"}


def test_animated_fragments_have_a_reason_or_a_blend(histories):
    seen = set()
    for h in histories.values():
        dst = h["final"]["bytes"]
        for draw in h["animated"]:
            for fr in draw["fragments"]:
                seen.add(fr["result"])
                if fr["result"] == "discarded":
                    assert "discard" in fr["shader"]["reason"] and "blend" not in fr
                    continue
                b = fr["blend"]
                a = b["source"][3]
                assert b["destination"] == dst and (b["source_factor"], b["destination_factor"]) == (a, 255 - a)
                for s, d, out in zip(b["source"], dst, b["after"]):  # (s a + d (255 - a)) / 255, rounded
                    assert abs(out - (s * a + d * (255 - a)) / 255) <= 1
                dst = b["after"]
        assert dst == h["output"]["color"]
    assert seen == {"written", "discarded"}


def test_seaweed_primitive_names_its_bundle(small_scene, histories):
    indices = small_scene.assets.buffers["seaweed_indices"]
    (draw,) = [d for d in histories[VIEWS[0]]["animated"] if d["object"] == "seaweed"]
    src = draw["fragments"][0]["source"]
    assert src["vertices"] == indices[3 * src["triangle"]: 3 * src["triangle"] + 3].tolist()
    assert src["bundle"] == src["vertices"][0] // 12


@pytest.mark.parametrize("x, y", [(48, 10), (-1, 5), (3, 48), (2.5, 1), (True, 0)])
def test_out_of_range_pixels_are_refused(small_scene, x, y):
    with pytest.raises(UserError, match="pixel"):
        small_scene.pixel_history(x, y)


def run_cli(capsys, *args):
    from refrender.cli import main

    code = main(["explain", *args])
    out, err = capsys.readouterr()
    return code, out, err


def test_explain_prints_a_trace_and_json(small_scene, capsys):
    x, y, frame, yaw, pitch = VIEWS[0]
    common = [str(x), str(y), "--size", str(N), "--frame", str(frame), "--pitch", str(pitch), "-q"]
    code, text, err = run_cli(capsys, *common)
    assert code == 0, err
    for words in ("View direction", "Cube face -Y", "Static pass", "G-buffer texel", "Final pass", "[fog]",
                  "Animated pass", "discarded", "Output"):
        assert words in text
    data = json.loads(run_cli(capsys, *common, "--json")[1])
    image = small_scene.render(frame=frame, yaw=yaw, pitch=pitch)
    assert data["output"]["color"] == image[N - 1 - y, x].tolist()


@pytest.mark.parametrize("args, words", [(["48", "0", "--size", "48"], "outside the 48 x 48 window"),
                                         (["-1", "0", "--size", "48"], "outside"),
                                         (["0", "2", "--size", "48", "--frame", "-1"], "expected a frame number")])
def test_explain_refuses_bad_pixels(capsys, args, words):
    code, out, err = run_cli(capsys, *args, "-q")
    assert code == 2 and words in err and "Traceback" not in err and len(err.splitlines()) == 1
    assert out == ""


def test_explain_refuses_a_non_integer_pixel():
    r = subprocess.run([sys.executable, "-m", "refrender", "explain", "a", "0"], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 2 and "expected an integer pixel coordinate" in r.stderr and r.stdout == ""


@pytest.fixture(scope="module")
def extended_scene():
    from pathlib import Path

    from refrender.scene.config import load_config
    from refrender.scene.golden_cases import EXTENDED_CONFIG
    from refrender.scene.render import Scene

    return Scene(load_config(Path(__file__).resolve().parents[2] / EXTENDED_CONFIG).replace(winSize=64))


@pytest.mark.parametrize("obj, view", [("snow", (10, 0.0, -10.0)), ("fish", (10, 0.0, -5.0))])
def test_a_point_sprite_and_an_instanced_fish_are_explained(extended_scene, obj, view):
    """The extended config's new objects (docs/explain.md): at a pixel each one changed, the
    history's re-run steps agree with the rasterizer; a snow fragment explains its point (the
    square it covers holds the pixel, gl_PointCoord agrees with GL's formula), a fish fragment
    names its instance and the texture array's layer (an integer 0-3, the frame's fin pose)."""
    frame, yaw, pitch = view
    base = extended_scene.render_framebuffer(frame, yaw, pitch, 64, objects=()).color[0]
    drawn = extended_scene.render_framebuffer(frame, yaw, pitch, 64, objects=(obj,)).color[0]
    ys, xs = np.nonzero((base != drawn).any(-1))
    assert len(xs), f"{obj} is not in view"
    x, y = int(xs[len(xs) // 2]), int(ys[len(ys) // 2])
    h = extended_scene.pixel_history(x, y, frame, yaw, pitch, 64)
    assert h["output"]["agrees"] and h["output"]["recomputed_steps_agree"]
    (draw,) = [d for d in h["animated"] if d["object"] == obj]
    written = [f for f in draw["fragments"] if f["result"] == "written"]
    assert written and all(f["agrees"] for f in draw["fragments"])
    for f in written:
        if obj == "snow":
            p = f["point"]
            assert p["covered"]["x"][0] <= x <= p["covered"]["x"][1] and p["covered"]["y"][0] <= y <= p["covered"]["y"][1]
            assert 1.0 <= p["gl_PointSize"] <= 16.0 and p["side_256ths"] >= 256
            assert np.allclose(f["shader"]["uv"], p["point_coord_formula"], atol=1e-5)
        else:
            state = extended_scene.animation.at(frame)
            assert f["shader"]["layer"] in (0.0, 1.0, 2.0, 3.0)
            assert f["shader"]["layer"] == float(state.fish[f["instance"], 5])
