"""Cross-check of DEPTH_COMPONENT24 values against Mesa llvmpipe (GL 4.3 §13.6.1,
§14.6.1 eq. 14.10, §17.3.6).

Seeded overlapping perspective triangles (some crossing the near plane) are drawn
with the depth test on; the stored 24-bit values must be within 1 unit of
llvmpipe's (z_w is interpolated linearly in window space from float plane
equations, so the last ulp may differ), the covered pixels must be identical,
and nearly every pixel must keep the same winning triangle (a flip is only
possible where two triangles' depths are within a unit or so).
"""

import numpy as np
import pytest

import gltwin
from refrender import raster as gl

pytestmark = pytest.mark.llvmpipe

SIZE = 64
SEED = 4243


def perspective_triangles(rng, n):
    """n triangles in clip space, from eye-space points through a 90-degree frustum."""
    near, far = 0.5, 20.0
    proj = np.array([[1, 0, 0, 0], [0, 1, 0, 0],
                     [0, 0, -(far + near) / (far - near), -2 * far * near / (far - near)],
                     [0, 0, -1, 0]])
    centre = np.stack([rng.uniform(-3, 3, n), rng.uniform(-3, 3, n), rng.uniform(-18, -0.2, n)], 1)
    size = rng.uniform(0.3, 4.0, size=(n, 1, 1))
    eye = np.ones((n, 3, 4))
    eye[..., :3] = centre[:, None, :] + rng.uniform(-1, 1, size=(n, 3, 3)) * size
    return (eye @ proj.T).astype(np.float32)


def id_attribs(tris):
    """(clip xyzw, id colour) per vertex: triangle i writes (i & 255, i >> 8) / 255."""
    n = len(tris)
    ids = np.arange(1, n + 1)
    colour = np.stack([(ids & 255) / 255.0, (ids >> 8) / 255.0, np.zeros(n), np.ones(n)], 1)
    rows = np.concatenate([tris, np.repeat(colour[:, None, :].astype(np.float32), 3, 1)], 2)
    return rows.reshape(-1, 8).astype(np.float32)


GL_VS, GL_FS = gltwin.pass_through_glsl("flat")

CASES = {
    "depth LESS, range (0, 1)": (dict(depth_test=True), 1.0),
    "depth GREATER, range (0.25, 0.75)": (dict(depth_test=True, depth_func=gl.GREATER,
                                               depth_range=(0.25, 0.75)), 0.0),
    "depth LEQUAL, range (1, 0)": (dict(depth_test=True, depth_func=gl.LEQUAL,
                                        depth_range=(1.0, 0.0)), 1.0),
}


@pytest.mark.parametrize("case", list(CASES))
def test_depth24_within_one_unit(twin, case):
    keywords, clear_depth = CASES[case]
    rng = np.random.default_rng(SEED)
    attribs = id_attribs(perspective_triangles(rng, 300))
    state = gl.State(**keywords)

    ours = gl.Framebuffer(SIZE, SIZE, colors=[gl.RGBA8], depth=gl.DEPTH_COMPONENT24)
    ours.clear(color=(0.0, 0.0, 0.0, 0.0), depth=clear_depth)
    prog = gl.Program(vertex=gltwin.pass_through_vs, fragment=gltwin.colour_fs, n_vs_out=4,
                      interpolation=(gl.FLAT,) * 4)
    gl.draw_arrays(ours, state, prog, gl.TRIANGLES, 0, len(attribs), attribs=attribs)

    theirs = twin.framebuffer(SIZE, SIZE, colors=[gl.RGBA8], depth=gl.DEPTH_COMPONENT24)
    theirs.clear(color=(0.0, 0.0, 0.0, 0.0), depth=clear_depth)
    twin.draw_arrays(theirs, state, twin.program(GL_VS, GL_FS), gl.TRIANGLES, 0, len(attribs),
                     attribs=attribs)

    our_depth, gl_depth = np.asarray(ours.depth).astype(np.int64), theirs.depth.astype(np.int64)
    our_id, gl_id = np.asarray(ours.color[0]), theirs.color[0]
    covered_ours, covered_gl = our_id[..., 3] > 0, gl_id[..., 3] > 0
    assert np.array_equal(covered_ours, covered_gl), "covered pixels differ"
    # compared over the covered pixels only (the cleared ones agree trivially)
    _, total, worst, within = gltwin.compare(f"{case}: DEPTH24 (units)", our_depth[covered_gl],
                                             gl_depth[covered_gl], 1)
    exact_id, _, _, _ = gltwin.compare(f"{case}: winning triangle", our_id[covered_gl][:, None],
                                       gl_id[covered_gl][:, None])
    assert within == total, f"DEPTH24 differs by up to {worst} units"
    assert total - exact_id <= max(2, total // 500), "too many pixels keep another triangle"
