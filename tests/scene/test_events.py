"""The frame's GL commands as events (refrender.scene.frame.events): the submission order
docs/scene.md describes, the counts of the asset buffers, the passes' GL state, and the
targets after an event against the passes run whole."""

import numpy as np
import pytest

from refrender.errors import UserError

N = 32
FACES = ["+X", "-X", "+Y", "-Y", "+Z", "-Z"]


@pytest.fixture(scope="module")
def scene():
    from refrender.scene.config import load_config
    from refrender.scene.render import Scene

    return Scene(load_config().replace(winSize=N))


def test_events_are_in_submission_order(scene):
    events = scene.events(frame=4)
    expected = [(k, face, obj) for face in FACES for k, obj in
                (("clear", None), ("draw", "sea"), ("draw", "sand"), ("draw", "rocks"))]
    expected += [("draw", None, "final"), ("draw", None, "seaweed"), ("draw", None, "bubbles"), ("draw", None, "rays")]
    assert [(e["kind"], e["face"], e["object"]) for e in events] == expected
    assert [e["event"] for e in events] == list(range(len(expected)))


def test_draws_carry_counts_instancing_and_state(scene):
    by = {(e["object"], e["face"]): e for e in scene.events(frame=4)}
    sea = by[("sea", "+X")]
    assert (sea["mode"], sea["count"], sea["primitives"], sea["instances"]) == ("TRIANGLES", 36, 12, 1)  # a cube
    rocks = by[("rocks", "-Z")]
    assert rocks["instances"] == scene.cfg.rocksNum and rocks["instances_from"] == "rocksNum"
    bubbles = by[("bubbles", None)]
    assert bubbles["mode"] == "POINTS" and bubbles["instances"] == scene.cfg.bGenNum
    assert sea["state"]["depth_test"] and sea["state"]["depth_func"] == "LEQUAL" and sea["state"]["depth_mask"]
    assert not sea["state"]["blend"] and not sea["state"]["cull_face"]
    for obj in ("seaweed", "bubbles", "rays"):
        s = by[(obj, None)]["state"]
        assert s["blend"] and (s["blend_src"], s["blend_dst"]) == ("SRC_ALPHA", "ONE_MINUS_SRC_ALPHA")
        assert not s["depth_test"]
    assert "gbuffer/depth face -Z (DEPTH_COMPONENT24)" in rocks["targets"]


def test_the_gbuffer_fills_draw_by_draw(scene):
    cleared = scene.after_event(0, size=N)
    assert not cleared["color"].any() and (cleared["depth"][0] == 2 ** 24 - 1).all() and not cleared["depth"][1].any()
    sea = scene.after_event(1, size=N)
    sea_bytes = np.rint(np.array(scene.cfg.seaColor) * 255).astype(np.uint8)
    assert (sea["color"][0, ..., :3] == sea_bytes).all() and (sea["position"][0, ..., 3] == 0).all()
    whole = scene.gbuffer(N).arrays()
    last_static = max(e["event"] for e in scene.events() if e["pass"] == "static")
    done = scene.after_event(last_static, size=N)
    assert all(np.array_equal(done[k], whole[k]) for k in whole)


def test_window_after_final_and_animated_events(scene):
    events = scene.events(frame=4)
    final = next(e["event"] for e in events if e["pass"] == "final")
    lit = scene.after_event(final, frame=4, yaw=30.0, size=N)["frame"]
    assert np.array_equal(lit, scene.render(frame=4, yaw=30.0, size=N, objects=()))
    seaweed = scene.after_event(final + 1, frame=4, yaw=30.0, size=N)["frame"]
    assert np.array_equal(seaweed, scene.render(frame=4, yaw=30.0, size=N, objects=("seaweed",)))
    last = scene.after_event(events[-1]["event"], frame=4, yaw=30.0, size=N)["frame"]
    assert np.array_equal(last, scene.render(frame=4, yaw=30.0, size=N))


@pytest.mark.parametrize("event", [-1, 28, 1.5, True])
def test_events_out_of_range_are_refused(scene, event):
    with pytest.raises(UserError, match="expected an event number"):
        scene.after_event(event)
