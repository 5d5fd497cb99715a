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
