"""Cross-check of DEPTH_COMPONENT24 and DEPTH_COMPONENT32F values against Mesa llvmpipe
(GL 4.3 §13.6.1, §14.6.1 eq. 14.10, §17.3.6).

Seeded overlapping perspective triangles (some crossing the near plane) are drawn
with the depth test on, for every depth function (§17.3.6), glDepthRange (including
a reversed range), depth writes off, and a second EQUAL pass over the same
triangles; the stored 24-bit values must be within 1 unit of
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


def id_attribs(tris, offset=0):
    """(clip xyzw, id colour) per vertex: triangle i writes id = offset + i + 1 as
    (id & 255, id >> 8) / 255."""
    n = len(tris)
    ids = np.arange(1, n + 1) + offset
    colour = np.stack([(ids & 255) / 255.0, (ids >> 8) / 255.0, np.zeros(n), np.ones(n)], 1)
    rows = np.concatenate([tris, np.repeat(colour[:, None, :].astype(np.float32), 3, 1)], 2)
    return rows.reshape(-1, 8).astype(np.float32)


GL_VS, GL_FS = gltwin.pass_through_glsl("flat")

# name: (passes of (gl.State keywords, triangle id offset), clear depth). A second pass
# redraws the same triangles with new ids: with EQUAL it keeps exactly the pixels whose
# recomputed z equals the stored one (a multi-pass technique, GL 4.3 appendix A rule 5).
CASES = {
    "LESS, range (0, 1)": ([(dict(depth_test=True), 0)], 1.0),
    "GREATER, range (0.25, 0.75)": ([(dict(depth_test=True, depth_func=gl.GREATER,
                                            depth_range=(0.25, 0.75)), 0)], 0.0),
    "LEQUAL, range (1, 0)": ([(dict(depth_test=True, depth_func=gl.LEQUAL,
                                   depth_range=(1.0, 0.0)), 0)], 1.0),
    "GEQUAL, then NOTEQUAL": ([(dict(depth_test=True, depth_func=gl.GEQUAL), 0),
                               (dict(depth_test=True, depth_func=gl.NOTEQUAL), 300)], 0.0),
    "LESS, then EQUAL again": ([(dict(depth_test=True), 0),
                                (dict(depth_test=True, depth_func=gl.EQUAL), 300)], 1.0),
    "LESS without depth writes": ([(dict(depth_test=True, depth_mask=False), 0)], 0.6),
    "ALWAYS, then NEVER": ([(dict(depth_test=True, depth_func=gl.ALWAYS), 0),
                            (dict(depth_test=True, depth_func=gl.NEVER), 300)], 1.0),
}


def draw_case(twin, case, depth_format):
    """Both framebuffers after the case's passes: (ours, llvmpipe's)."""
    passes, clear_depth = CASES[case]
    rng = np.random.default_rng(SEED)
    tris = perspective_triangles(rng, 300)
    ours, theirs = twin.framebuffer_pair(SIZE, SIZE, depth=depth_format, clear_depth=clear_depth)
    prog = gl.Program(vertex=gltwin.pass_through_vs, fragment=gltwin.colour_fs, n_vs_out=4,
                      interpolation=(gl.FLAT,) * 4)
    gl_prog = twin.program(GL_VS, GL_FS)
    for keywords, id_offset in passes:
        state = gl.State(**keywords)
        attribs = id_attribs(tris, id_offset)
        gl.draw_arrays(ours, state, prog, gl.TRIANGLES, 0, len(attribs), attribs=attribs)
        twin.draw_arrays(theirs, state, gl_prog, gl.TRIANGLES, 0, len(attribs), attribs=attribs)
    return ours, theirs


def covered_and_ids(case, ours, theirs):
    our_id, gl_id = np.asarray(ours.color[0]), theirs.color[0]
    covered_ours, covered_gl = our_id[..., 3] > 0, gl_id[..., 3] > 0
    assert np.array_equal(covered_ours, covered_gl), "covered pixels differ"
    if len(CASES[case][0]) > 1:
        second = (gl_id[..., 0].astype(np.int64) + 256 * gl_id[..., 1].astype(np.int64)) > 300
        print(f"{case}: {int(second.sum())} pixels taken by the second pass in llvmpipe")
    return covered_gl, our_id, gl_id


@pytest.mark.parametrize("case", list(CASES))
def test_depth24_within_one_unit(twin, case):
    ours, theirs = draw_case(twin, case, gl.DEPTH_COMPONENT24)
    covered_gl, our_id, gl_id = covered_and_ids(case, ours, theirs)
    our_depth, gl_depth = np.asarray(ours.depth).astype(np.int64), theirs.depth.astype(np.int64)
    # compared over the covered pixels only (the cleared ones agree trivially)
    _, total, worst, within = gltwin.compare(f"{case}: DEPTH24 (units)", our_depth[covered_gl],
                                             gl_depth[covered_gl], 1)
    exact_id, _, _, _ = gltwin.compare(f"{case}: winning triangle", our_id[covered_gl][:, None],
                                       gl_id[covered_gl][:, None])
    assert within == total, f"DEPTH24 differs by up to {worst} units"
    assert total - exact_id <= max(2, total // 500), "too many pixels keep another triangle"


@pytest.mark.parametrize("case", list(CASES))
def test_depth32f_matches(twin, case):
    """DEPTH_COMPONENT32F: the stored float32 z_w (clamped to [0, 1], §13.6.1) compared in
    units in the last place; the issue asks DEPTH24 within 1 unit, and the same bound is
    held here for the float buffer (1 ulp of z_w)."""
    ours, theirs = draw_case(twin, case, gl.DEPTH_COMPONENT32F)
    covered_gl, our_id, gl_id = covered_and_ids(case, ours, theirs)
    our_depth, gl_depth = np.asarray(ours.depth), theirs.depth
    assert our_depth.dtype == np.float32 and gl_depth.dtype == np.float32
    # float32 bit patterns of non-negative values are ordered like the values: their
    # difference is the distance in ulps
    our_bits = our_depth[covered_gl].view(np.int32).astype(np.int64)
    gl_bits = gl_depth[covered_gl].view(np.int32).astype(np.int64)
    _, total, worst, within = gltwin.compare(f"{case}: DEPTH32F (ulps)", our_bits, gl_bits, 1)
    exact_id, _, _, _ = gltwin.compare(f"{case}: winning triangle (DEPTH32F)",
                                       our_id[covered_gl][:, None], gl_id[covered_gl][:, None])
    assert within == total, f"DEPTH32F differs by up to {worst} ulps"
    assert total - exact_id <= max(2, total // 500), "too many pixels keep another triangle"
