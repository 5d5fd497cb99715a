"""The scene against its own GLSL 4.30 port on Mesa llvmpipe, stage by stage: bit-identical.

The reference port (refrender/port/scene.py with the GLSL twins in refrender/scene/shaders)
issues the same draws (passes.DRAWS) to a real OpenGL 4.3 context: the static pass into
the six cube faces with instancing and texelFetch(gl_InstanceID), the final pass, the
animated pass with geometry shaders and blending. Every G-buffer attachment of every
face, every final-pass term, every animated object and whole frames must be identical
byte for byte, at 48 px (the goldens' size) and 80 px (neither a power of two, so the
viewport's rounding rules matter: docs/semantics.md), for two frames and two cameras, with
the default config and with examples/extended.cfg (the original's future work that
refrender builds: currents, a reef, spire rocks; docs/original.md section 7).
"""

from pathlib import Path

import numpy as np
import pytest

from refrender.scene.config import load_config
from refrender.scene.golden_cases import EXTENDED_CONFIG
from refrender.scene.stages import FACE_LABELS, STAGES

pytestmark = pytest.mark.llvmpipe

SIZES = [48, 80]
VIEWS = [(10, 0.0, -10.0), (30, 120.0, 0.0)]         # (frame, yaw, pitch): every object in view
WINDOW_STAGES = [s for s in STAGES if s.kind != "gbuffer"]   # every final term, animated object, the frame


EXTENDED = Path(__file__).resolve().parents[2] / EXTENDED_CONFIG


@pytest.fixture(scope="module", params=["default", "extended"])
def scene(request, small_scene):
    """The scene of the default config (the goldens'), then of examples/extended.cfg."""
    if request.param == "default":
        return small_scene
    from refrender.scene.render import Scene

    return Scene(load_config(EXTENDED).replace(winSize=small_scene.cfg.winSize))


@pytest.fixture(scope="module")
def port(twin, scene):
    from refrender.port.scene import ScenePort

    return ScenePort(scene.assets, twin)


@pytest.fixture(scope="module")
def port_gbuffers(port):
    return {size: port.static_pass(size) for size in SIZES}


def identical_share(ours, theirs):
    ours, theirs = np.ascontiguousarray(ours), np.ascontiguousarray(theirs)
    assert ours.shape == theirs.shape and ours.dtype == theirs.dtype
    a = ours.view(np.uint8).reshape(ours.shape[:2] + (-1,)) if ours.ndim >= 2 else ours
    b = theirs.view(np.uint8).reshape(theirs.shape[:2] + (-1,)) if theirs.ndim >= 2 else theirs
    same = (a == b).all(axis=-1)
    return float(same.mean()), same


def assert_identical(label, ours, theirs):
    share, same = identical_share(ours, theirs)
    print(f"{label}: {100 * share:.3f}% bit-identical")
    if share < 1.0:
        y, x = np.argwhere(~same)[0]
        pytest.fail(f"{label}: {int((~same).sum())} of {same.size} differ; first at (x={x}, y={y}): "
                    f"refrender {ours[y, x]!r}, GLSL port on llvmpipe {theirs[y, x]!r}")


@pytest.mark.parametrize("size", SIZES)
@pytest.mark.parametrize("attachment", ["color", "normal", "position", "depth"])
def test_static_pass_identical(scene, port_gbuffers, size, attachment):
    ours = scene.gbuffer(size).arrays()[attachment]
    theirs = port_gbuffers[size][attachment]
    for face in range(6):
        assert_identical(f"{size} px static {attachment} {FACE_LABELS[face]}", ours[face], theirs[face])


@pytest.mark.parametrize("size", SIZES)
@pytest.mark.parametrize("view", VIEWS, ids=[f"frame{f}-yaw{int(y)}-pitch{int(p)}" for f, y, p in VIEWS])
def test_final_and_animated_passes_identical(scene, port, port_gbuffers, size, view):
    frame, yaw, pitch = view
    g = port_gbuffers[size]
    for stage in WINDOW_STAGES:
        ours = scene.render_framebuffer(frame, yaw, pitch, size, stage.terms, stage.objects).color[0]
        assert_identical(f"{size} px {stage.name} {view}", ours,
                         port.frame(g, frame, yaw, pitch, size, stage.terms, stage.objects))


def test_the_compared_views_show_every_object(scene):
    """The comparisons above would pass trivially for an object that is not in view: each
    animated object must change some pixels of the compared views."""
    from refrender.scene.frame.draws import draws

    for draw in draws("animated"):
        obj = draw.object
        if draw.enabled_by is not None and not getattr(scene.cfg, draw.enabled_by):
            continue    # off in this config (snow in the default one)
        changed = 0
        for frame, yaw, pitch in VIEWS:
            base = scene.render(frame, yaw, pitch, 48, objects=())
            changed += int((scene.render(frame, yaw, pitch, 48, objects=(obj,)) != base).any(-1).sum())
        print(f"{obj}: {changed} pixels changed over the compared views at 48 px")
        assert changed > 0, obj
