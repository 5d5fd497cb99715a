"""Clipping conformance (GL 4.3 §13.5 clip volume, §13.6 divide and viewport).

A floor triangle with one vertex behind the eye (w_c < 0) is drawn through a
perspective projection. The expected image is ray-cast by hand: a pixel is
covered iff its view ray meets the triangle between the near and far planes,
and its smooth output (the eye-space position) is that intersection point.
"""

import math

import numpy as np

from refrender import raster as gl
from shaders_for_tests import fs_inputs, program

SIZE = 32
NEAR, FAR = 1.0, 10.0
PROJ = np.array([[1, 0, 0, 0], [0, 1, 0, 0],                 # 90-degree fov, aspect 1
                 [0, 0, -(FAR + NEAR) / (FAR - NEAR), -2 * FAR * NEAR / (FAR - NEAR)],
                 [0, 0, -1, 0]])
EYE_TRI = np.array([[-3.0, -1.0, -4.0], [3.0, -1.0, -4.0], [0.5, -1.0, 3.0]])   # last one behind


def draw(eye_tri):
    rows = []
    for p in eye_tri:
        clip = PROJ @ np.append(p, 1.0)
        rows.append(np.concatenate([clip, p]))
    fb = gl.Framebuffer(SIZE, SIZE, colors=[gl.RGBA32F], depth=gl.DEPTH_COMPONENT24)
    fb.clear(color=(0.0, 0.0, 0.0, 0.0))
    prog = program(3, fs_inputs)
    gl.draw_arrays(fb, gl.State(depth_test=True), prog, gl.TRIANGLES, 0, 3,
                   attribs=np.array(rows, np.float32))
    return fb


def ray_cast(px, py):
    """Eye-space hit of pixel (px, py)'s centre with the plane y = -1, the
    distance (in pixels, roughly) to the nearest boundary, and whether it is covered."""
    xd = (px + 0.5) / SIZE * 2 - 1
    yd = (py + 0.5) / SIZE * 2 - 1
    if yd >= 0:
        return None, math.inf, False
    t = -1.0 / yd
    hit = np.array([xd * t, -1.0, -t])
    a, b, c = EYE_TRI[:, [0, 2]]
    p = hit[[0, 2]]

    def side(u, v):
        return (v[0] - u[0]) * (p[1] - u[1]) - (v[1] - u[1]) * (p[0] - u[0])
    sides = np.array([side(a, b), side(b, c), side(c, a)])
    inside = (sides > 0).all() or (sides < 0).all()
    depth_ok = NEAR <= t <= FAR
    # margin: how close the centre is to a triangle edge or the near plane (eye units
    # over t gives a rough pixel measure)
    edges = [np.abs(s) / np.linalg.norm(v - u) for s, (u, v) in zip(sides, ((a, b), (b, c), (c, a)))]
    margin = min(min(edges), abs(t - NEAR)) / t * SIZE / 2
    return hit, margin, inside and depth_ok


def test_triangle_crossing_the_near_plane_and_w_zero():
    fb = draw(EYE_TRI)
    out = fb.color[0]
    covered = 0
    for py in range(SIZE):
        for px in range(SIZE):
            hit, margin, expected = ray_cast(px, py)
            got = out[py, px, 3] != 0 or out[py, px, 2] != 0
            if margin < 0.05:
                continue                 # too close to an edge to call by hand
            assert got == expected, (px, py)
            if expected:
                covered += 1
                assert np.allclose(out[py, px, :3], hit, rtol=1e-4, atol=1e-4), (px, py)
    assert covered > 150


def test_triangle_behind_the_eye_draws_nothing():
    behind = EYE_TRI.copy()
    behind[:, 2] = [2.0, 3.0, 5.0]       # every w_c < 0
    assert not draw(behind).color[0].any()


def test_negative_w_is_not_divided_into_view():
    # x/w, y/w of these w = -1 vertices land inside [-1, 1], but -w <= x <= w has no
    # solution for w < 0: the triangle is outside the clip volume (§13.5).
    rows = np.array([[0.5, 0.5, 0.0, -1.0], [-0.5, 0.5, 0.0, -1.0], [0.0, -0.5, 0.0, -1.0]],
                    np.float32)
    fb = gl.Framebuffer(8, 8, colors=[gl.RGBA32F], depth=None)
    gl.draw_arrays(fb, gl.State(), program(0, fs_inputs), gl.TRIANGLES, 0, 3, attribs=rows)
    assert not fb.color[0].any()


def test_clipped_depth_stays_in_range():
    fb = draw(EYE_TRI)
    depth = fb.read_depth()
    drawn = fb.color[0][..., 3] != 0
    assert drawn.any() and (depth[drawn] >= 0).all() and (depth[drawn] <= 1).all()
    assert (depth[~drawn] == 1.0).all()


def _window_fused(c, w, half, centre):
    """x_w = fma(x_c * (1/w), half, centre) with one rounding (float64 product, exact)."""
    f32 = np.float32
    xd = f32(c) * (f32(1) / f32(w))
    return f32(np.float64(xd) * np.float64(half) + np.float64(centre))


def _window_unfused(c, w, half, centre):
    f32 = np.float32
    return f32(f32(c) * (f32(1) / f32(w)) * f32(half)) + f32(centre)


def test_clipped_polygon_keeps_original_corners_fused_and_new_vertices_unfused():
    """§13.6.1's x_w = (p_x/2) x_d + o_x, rounded as llvmpipe does (docs/semantics.md): a
    vertex shader's own vertices with one rounding (fmuladd), the clipper's new vertices with
    two. The polygon's original corners are recognised by provenance: corner 1 lies exactly
    on the left plane (x = -w), so a test by value could not tell it from a new vertex."""
    from refrender.raster.clip import clip_and_project

    size = 48                                   # p_x / 2 = 24: not a power of two
    half, centre = np.float32(24.0), np.float32(24.0)
    verts = np.array([[0.23077023, -0.41, 0.1, 1.0755163],
                      [-0.77, 0.24999997, 0.2, 0.77],   # x = -w: on the left plane, inside
                      [2.9, 0.13, 0.3, 1.1]],            # x > w: beyond the right plane
                     np.float32)
    tris = np.array([[0, 1, 2]], np.int64)
    vp = np.array([half, centre, half, centre, 0.5, 0.5], np.float32)
    for from_vs in (True, False):
        pos, _, src = clip_and_project(verts, tris, np.array([2], np.int64), np.zeros(0, np.int32),
                                       vp, True, from_vs)
        assert len(pos) == 2 and list(src) == [0, 0]     # a quad: two fan triangles
        emitted = {(float(v[0]), float(v[1])) for v in pos.reshape(-1, 4)}
        window = _window_fused if from_vs else _window_unfused
        for corner in (0, 1):
            x, y, _, w = verts[corner]
            assert (float(window(x, w, half, centre)), float(window(y, w, half, centre))) in emitted
        assert len(emitted) == 4                 # the two corners and two new vertices
    # the two forms do differ for these corners at this size, so the test can fail
    assert _window_fused(verts[0, 0], verts[0, 3], half, centre) != \
        _window_unfused(verts[0, 0], verts[0, 3], half, centre)
    assert _window_fused(verts[1, 1], verts[1, 3], half, centre) != \
        _window_unfused(verts[1, 1], verts[1, 3], half, centre)
