"""The scene's shaders in lanes (eight fragments at once, refrender/raster/engine/) give the
bytes of the same shaders one fragment at a time: the GLSL built-ins over edge values, and
every stage of the scene at 48 and 80 px. (The goldens and the llvmpipe cross-check then
hold for both, since the scene renders in lanes.)"""

import numpy as np
import pytest
from numba import njit

from refrender.raster.engine import lanes as L
from refrender.scene.shaders import glsl as G

SPECIAL = np.array([np.nan, np.inf, -np.inf, 0.0, -0.0, 1e-30, -1e-30, 3e38, -3e38, 0.5, 1.0, -2.5, 3.0, 7.0],
                   np.float32)


@njit(cache=True, error_model="numpy")
def builtins(a, b, c):
    n3 = G.normalize3((a, b, c))
    n4 = G.normalize4((a, b, c, a))
    return (G.mix(a, b, c), G.smoothstep(a, b, c), G.clamp(a, b, b + G.F1), G.saturate(a), G.step(a, b),
            G.fract(a), G.fmin(a, b), G.fmax(a, b), G.dot3((a, b, c), (c, a, b)),
            G.dot4((a, b, c, a), (b, c, a, b)), G.length3((a, b, c)), G.distance3((a, b, c), (c, b, a)),
            n3[0], n3[2], n4[3])


N_RESULTS = 15


@njit(cache=True)
def builtins_lanes(rows, outs):
    for g in range(0, rows.shape[1], L.WIDTH):
        x = L.lanes_rows(rows, g)
        r = builtins(x[0], x[1], x[2])
        o = L.lanes_out(outs, g)
        for k in range(N_RESULTS):
            o[k, 0] = r[k]


@njit(cache=True)
def builtins_scalar(rows, outs):
    for i in range(rows.shape[1]):
        r = builtins(rows[0, i], rows[1, i], rows[2, i])
        for k in range(N_RESULTS):
            outs[k, 0, i] = r[k]


def test_builtins_in_lanes_are_the_scalar_builtins():
    rng = np.random.default_rng(71)
    rows = rng.normal(0, 3, size=(3, 4096)).astype(np.float32)
    special = rng.random(rows.shape) < 0.25
    rows[special] = rng.choice(SPECIAL, special.sum())
    ours = np.zeros((N_RESULTS, 4, 4096), np.float32)
    scalar = np.zeros_like(ours)
    builtins_lanes(rows, ours)
    builtins_scalar(rows, scalar)
    same = (ours[:, 0].view(np.uint32) == scalar[:, 0].view(np.uint32)) | (np.isnan(ours[:, 0]) & np.isnan(scalar[:, 0]))
    assert same.all(), [int((~same[k]).sum()) for k in range(N_RESULTS)]


@pytest.fixture(scope="module")
def scalar_programs():
    """The scene's programs with lanes off, swapped in and out around a render."""
    from refrender.scene.frame import passes
    from refrender.scene.shaders.programs import SCENE_PROGRAMS

    lanes = dict(passes.PROGRAMS)
    scalar = {name: p.program(lanes=False) for name, p in SCENE_PROGRAMS.items()}
    return lanes, scalar


@pytest.mark.parametrize("size", [48, 80])
def test_every_stage_in_lanes_is_the_scalar_stage(small_scene, scalar_programs, size):
    from refrender.scene.frame import passes
    from refrender.scene.render import Scene

    lanes, scalar = scalar_programs
    assert all(p.lanes for p in lanes.values())
    ours = small_scene.stages(frame=10, yaw=120.0, pitch=0.0, size=size)
    passes.PROGRAMS.update(scalar)
    try:
        theirs = Scene(small_scene.cfg, assets=small_scene.assets).stages(frame=10, yaw=120.0, pitch=0.0, size=size)
    finally:
        passes.PROGRAMS.update(lanes)
    assert ours.keys() == theirs.keys()
    for name in ours:
        assert np.array_equal(np.ascontiguousarray(ours[name]).view(np.uint8),
                              np.ascontiguousarray(theirs[name]).view(np.uint8)), name
