"""Golden images of every pass and of whole frames (issue 4 deliverable 5).

Small sizes keep the suite fast; the comparison is exact (decoded pixels and
float arrays bit for bit). Regenerate with REFRENDER_UPDATE_GOLDENS (docs/golden.md)
and review every changed image.
"""

import numpy as np
import pytest

from refrender.scene.shaders import final as SF
from refrender.scene.output import cube_cross
GOLDEN_SIZE = 48  # as tests/scene/conftest.py

CAMERAS = [(0.0, -15.0), (120.0, 30.0)]
FRAMES = [0, 30]


def _params(scene, **kw):
    """How to reproduce the case: the full effective config and every render parameter
    (Scene(Config(**config)).render(size=..., frame=..., yaw=..., pitch=..., ...))."""
    from refrender.provenance import config_dict

    return {"size": GOLDEN_SIZE, "config": config_dict(scene.cfg), "config_digest": scene.cfg.digest(), **kw}


def test_gbuffer_attachments(golden, small_scene):
    a = small_scene.gbuffer().arrays()
    golden.check(golden.case_id("gbuffer", "color", size=GOLDEN_SIZE), image=cube_cross(a["color"]),
                 params=_params(small_scene))
    golden.check(golden.case_id("gbuffer", "normal", size=GOLDEN_SIZE), image=cube_cross(a["normal"]),
                 params=_params(small_scene))
    golden.check(golden.case_id("gbuffer", "position-depth", size=GOLDEN_SIZE),
                 arrays={"position": a["position"], "depth": a["depth"]}, params=_params(small_scene))


# (name, terms, camera): each term of the final pass alone; the surface needs an upward view
FINAL_TERMS = [
    ("albedo", 0, (0.0, -15.0)),
    ("lit", SF.LIGHT, (0.0, -15.0)),
    ("caustics", SF.LIGHT | SF.CAUSTICS, (0.0, -15.0)),
    ("surface", SF.SURFACE, (0.0, 40.0)),
    ("fog", SF.LIGHT | SF.FOG, (0.0, -15.0)),
]


@pytest.mark.parametrize("name,terms,camera", FINAL_TERMS, ids=[t[0] for t in FINAL_TERMS])
def test_final_pass_terms(golden, small_scene, name, terms, camera):
    yaw, pitch = camera
    img = small_scene.render(frame=10, yaw=yaw, pitch=pitch, terms=terms, objects=())
    golden.check(golden.case_id("final", name, frame=10, yaw=int(yaw), pitch=int(pitch), size=GOLDEN_SIZE),
                 image=img, params=_params(small_scene, frame=10, yaw=yaw, pitch=pitch, terms=terms))


ANIMATED = [("rays", (0.0, 40.0)), ("bubbles", (0.0, -10.0)), ("seaweed", (0.0, -20.0))]


@pytest.mark.parametrize("obj,camera", ANIMATED, ids=[a[0] for a in ANIMATED])
def test_animated_objects(golden, small_scene, obj, camera):
    yaw, pitch = camera
    img = small_scene.render(frame=10, yaw=yaw, pitch=pitch, objects=(obj,))
    golden.check(golden.case_id("animated", obj, frame=10, yaw=int(yaw), pitch=int(pitch), size=GOLDEN_SIZE),
                 image=img, params=_params(small_scene, frame=10, yaw=yaw, pitch=pitch, objects=obj))


@pytest.mark.parametrize("frame", FRAMES)
@pytest.mark.parametrize("yaw,pitch", CAMERAS)
def test_full_frames(golden, small_scene, frame, yaw, pitch):
    img = small_scene.render(frame=frame, yaw=yaw, pitch=pitch)
    golden.check(golden.case_id("frame", frame=frame, yaw=int(yaw), pitch=int(pitch), size=GOLDEN_SIZE),
                 image=img, params=_params(small_scene, frame=frame, yaw=yaw, pitch=pitch))


def test_animated_objects_change_the_image(small_scene):
    """Each animated pass draws something at its camera (a golden of an empty pass proves nothing)."""
    for obj, (yaw, pitch) in ANIMATED:
        base = small_scene.render(frame=10, yaw=yaw, pitch=pitch, objects=())
        with_obj = small_scene.render(frame=10, yaw=yaw, pitch=pitch, objects=(obj,))
        assert np.count_nonzero(np.any(base != with_obj, axis=-1)) > 0, obj


def test_frame_alone_equals_frame_in_sequence(small_scene):
    """Frame k rendered by a fresh Scene equals frame k rendered after frames 0..k-1."""
    from refrender.scene.render import Scene

    for k in range(0, 6):
        seq = small_scene.render(frame=k, yaw=0.0, pitch=20.0)
    alone = Scene(small_scene.cfg, assets=small_scene.assets).render(frame=5, yaw=0.0, pitch=20.0)
    assert np.array_equal(seq, alone)


def test_same_bytes_with_one_thread(small_scene):
    import numba

    many = small_scene.render(frame=7, yaw=60.0, pitch=-5.0)
    old = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        from refrender.scene.render import Scene

        one = Scene(small_scene.cfg, assets=small_scene.assets).render(frame=7, yaw=60.0, pitch=-5.0)
    finally:
        numba.set_num_threads(old)
    assert np.array_equal(many, one)


def test_pixel_history_explains_the_pixel(small_scene):
    """The teaching view's pixel history agrees with the render it explains
    (tests/scene/test_history.py checks each step)."""
    n = small_scene.cfg.winSize
    img = small_scene.render(frame=10, yaw=0.0, pitch=-20.0)
    x, y = n // 2, n // 4  # window coordinates: a point on the bottom, below the horizon
    h = small_scene.pixel_history(x, y, frame=10, yaw=0.0, pitch=-20.0)
    assert h["output"]["color"] == img[n - 1 - y, x].tolist()
    assert h["face"]["face"] in ("+X", "-X", "+Y", "-Y", "+Z", "-Z") and h["gbuffer"]["position"][3] == 1.0
    fragments = h["static"]["fragments"]
    assert fragments[0]["object"] == "sea" and fragments[0]["written"]  # the sea cube is drawn first
    written = [f["object"] for f in fragments if f["written"]]
    assert written[-1] in ("sand", "rocks") and h["gbuffer"]["written_by"] == written[-1]
    assert [d["object"] for d in h["animated"]][:1] == ["seaweed"]