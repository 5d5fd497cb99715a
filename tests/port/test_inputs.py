"""`refrender port inputs`: each frame's particle buffers and every uniform's value, exactly
what the shipped port sends to GL (so a port that loads them draws what refrender draws)."""

import json

import numpy as np

from refrender.port.scene import uniform_bytes
from refrender.scene.frame import passes
from refrender.scene.frame.animation import Animation
from refrender.scene.config import load_config
from refrender.scene.shaders.programs import SCENE_PROGRAMS
from tests.port.conftest import cli


def as_bytes(entry):
    dtype = np.int32 if entry["type"] == "int" else np.float32
    return np.asarray(entry["data"], dtype).tobytes()


def test_inputs_are_the_ports_own(capsys, tmp_path):
    from refrender.port.run import scene_for

    out = tmp_path / "inputs"
    rc, stdout, err = cli(capsys, "port", "inputs", "-q", "-o", out, "--frames", "9:11", "--size", 48,
                          "--yaw", 30, "--pitch", -15)
    assert rc == 0, err
    assert sorted(p.name for p in out.iterdir()) == ["frame_00009.json", "frame_00009.npz", "frame_00010.json",
                                                     "frame_00010.npz", "inputs.json"]
    cfg = load_config().replace(winSize=48)
    scene = scene_for(cfg)
    animation = Animation(cfg, scene.assets)
    for k in (9, 10):
        state = animation.at(k)
        with np.load(out / f"frame_{k:05d}.npz") as npz:
            assert np.array_equal(npz["bubbles"], state.bubbles) and np.array_equal(npz["rays"], state.rays)
            assert np.array_equal(npz["sway"], state.sway) and npz["bubbles"].dtype == np.float32
        doc = json.loads((out / f"frame_{k:05d}.json").read_text())
        assert doc["frame"] == k and doc["camera"] == {"yaw": 30.0, "pitch": -15.0}
        final = uniform_bytes(SCENE_PROGRAMS["final"].interface,
                              passes.final_uniform_values(scene, k, 30.0, -15.0, 48, doc["final_terms"]["final/all"]))
        assert {n: as_bytes(e) for n, e in doc["uniforms"]["final"].items()} == final
        for face, name in enumerate(("posx", "negx", "posy", "negy", "posz", "negz")):
            sent = uniform_bytes(SCENE_PROGRAMS["sand"].interface, passes.face_uniforms(face, cfg))
            assert {n: as_bytes(e) for n, e in doc["uniforms"]["static"][name].items()} == sent
        for draw in passes.draws("animated"):
            values = passes.animated_uniform_values(scene, state, 30.0, -15.0,
                                                    float(getattr(cfg, draw.fog)), 48)
            sent = uniform_bytes(SCENE_PROGRAMS[draw.program].interface, values)
            assert {n: as_bytes(e) for n, e in doc["uniforms"]["animated"][draw.object].items()} == sent
    mv = doc["uniforms"]["final"]["mv"]
    assert mv["type"] == "mat4" and mv["count"] == 1 and len(mv["data"]) == 16
    assert doc["uniforms"]["animated"]["bubbles"]["generators"]["count"] == cfg.bGenNum


def test_frames_option(capsys, tmp_path):
    for text, expected in (("3:3", "expected 0 <= A < B"), ("a:b", "expected K or A:B")):
        rc, _, err = cli(capsys, "port", "inputs", "-o", tmp_path / "x", "--frames", text)
        assert rc == 2 and expected in err and not (tmp_path / "x").exists()
