"""Golden images of every pass and of whole frames (issue 4 deliverable 5).

The cases are refrender.scene.golden_cases.suite_cases(48): the G-buffer's attachments,
each final-pass term, each animated object and whole frames; and extended_cases(48), the
G-buffer's positions and whole frames of examples/extended.cfg. Small sizes keep the suite
fast; the comparison is exact (decoded pixels and float arrays bit for bit). Regenerate
with REFRENDER_UPDATE_GOLDENS (docs/golden.md) and review every changed image.

With ``--golden-dask SPEC`` (local:N or tcp://HOST:PORT; or REFRENDER_GOLDEN_DASK) the
cases are rendered as tasks on Dask (refrender.distributed.goldens) and checked here.
"""

import numpy as np
import pytest

from pathlib import Path

from refrender.scene.golden_cases import ANIMATED, EXTENDED_CONFIG, case_params, extended_cases, render_case, suite_cases

GOLDEN_SIZE = 48  # as tests/scene/conftest.py
CASES = suite_cases(GOLDEN_SIZE)
EXTENDED_CASES = extended_cases(GOLDEN_SIZE)   # the original's future work (docs/original.md section 7)
ROOT = Path(__file__).resolve().parents[2]


def case_config(case):
    from refrender.scene.config import load_config

    path = None if case.config == "default" else ROOT / EXTENDED_CONFIG
    return load_config(path).replace(winSize=GOLDEN_SIZE)


@pytest.fixture(scope="session")
def extended_scene():
    from refrender.scene.render import Scene

    return Scene(case_config(EXTENDED_CASES[0]))


@pytest.fixture(scope="session")
def dask_renders(request):
    """{case id: outputs} rendered on the executor of --golden-dask, or None (render here)."""
    spec = request.config.getoption("golden_dask")
    if spec is None:
        return None
    from refrender.distributed.executor import open_executor
    from refrender.distributed.goldens import render_goldens
    from refrender.scene.config import load_config

    with open_executor(spec) as executor:
        return render_goldens(executor, load_config().replace(winSize=GOLDEN_SIZE), CASES)


@pytest.mark.parametrize("case", CASES + EXTENDED_CASES, ids=[c.id.replace("/", ":") for c in CASES + EXTENDED_CASES])
def test_golden_case(golden, request, dask_renders, case):
    if dask_renders is not None and case.id in dask_renders:
        out = dask_renders[case.id]
    else:                      # the extended cases render here (the Dask path takes one config)
        scene = request.getfixturevalue("small_scene" if case.config == "default" else "extended_scene")
        out = render_case(scene, case)
    golden.check(case.id, image=out["image"], arrays=out["arrays"], params=case_params(case_config(case), case))


def test_suite_names_every_golden():
    """The cases are the manifest's (a case the suite lost would only warn as unused)."""
    import json
    from pathlib import Path

    manifest = json.loads((Path(__file__).parents[1] / "golden" / "manifest.json").read_text(encoding="utf-8"))
    assert sorted(c.id for c in CASES + EXTENDED_CASES) == sorted(manifest["cases"])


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


def _many_and_one_thread(scene, *shot):
    """scene.render(*shot) with numba's threads, then by a fresh Scene of the same assets on one."""
    import numba

    from refrender.scene.render import Scene

    many = scene.render(*shot)
    old = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        one = Scene(scene.cfg, assets=scene.assets).render(*shot)
    finally:
        numba.set_num_threads(old)
    return many, one


def test_same_bytes_with_one_thread(small_scene):
    many, one = _many_and_one_thread(small_scene, 7, 60.0, -5.0)
    assert np.array_equal(many, one)


def test_the_extended_scene_gives_the_same_bytes_with_one_thread(small_scene, extended_scene):
    """Marine snow (points), fish (per-instance attributes, a texture array) and the currents
    are drawn the same whatever the thread count (examples/extended.cfg, every object on)."""
    many, one = _many_and_one_thread(extended_scene, 12, 20.0, -8.0)
    assert np.array_equal(many, one)
    assert not np.array_equal(many, small_scene.render(frame=12, yaw=20.0, pitch=-8.0))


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
