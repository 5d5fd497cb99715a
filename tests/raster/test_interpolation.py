"""Interpolation conformance (GL 4.3 §14.6.1 eqs. 14.9, 14.10; §13.4 and table 13.2
provoking vertex; §10.1 strip and fan order; GLSL 4.30 §4.5; §15.2.2 gl_FragCoord).

Expected values come from the spec's formulas evaluated in float64 on the same
window-space vertices (chosen exactly representable in float32).
"""

import numpy as np

from refrender import raster as gl
from shaders_for_tests import fs_builtins, fs_inputs, program, window_to_clip

SIZE = 16
WIN = np.array([[1.0, 1.0], [15.0, 3.0], [4.0, 14.0]])      # counter-clockwise
W = np.array([1.0, 2.0, 4.0])                              # clip-space w per vertex
Z = np.array([-0.5, 0.25, 0.75])                           # z_d per vertex
A = np.array([0.0, 8.0, 2.0])                              # an output


def barycentrics(px, py, win=WIN):
    def area(p, q, r):
        return (q[0] - p[0]) * (r[1] - p[1]) - (r[0] - p[0]) * (q[1] - p[1])
    p = (px, py)
    total = area(*win)
    return np.array([area(p, win[1], win[2]), area(win[0], p, win[2]),
                     area(win[0], win[1], p)]) / total


def draw_triangle(interpolation):
    rows = [np.concatenate([window_to_clip(x, y, SIZE, z=z, w=w), [a, a, a]])
            for (x, y), w, z, a in zip(WIN, W, Z, A)]
    fb = gl.Framebuffer(SIZE, SIZE, colors=[gl.RGBA32F, gl.RGBA32F], depth=None)
    fb.clear(color=(-1.0, -1.0, -1.0, -1.0))
    prog = program(3, fs_builtins, n_outputs=2, interpolation=interpolation)
    gl.draw_arrays(fb, gl.State(), prog, gl.TRIANGLES, 0, 3, attribs=np.array(rows, np.float32))
    return fb.color[0], fb.color[1]


def inside_pixels():
    for y in range(SIZE):
        for x in range(SIZE):
            b = barycentrics(x + 0.5, y + 0.5)
            if b.min() > 0.02:           # well inside: no fill-rule question
                yield x, y, b


def test_smooth_is_perspective_correct_and_depth_is_window_linear():
    frag, other = draw_triangle((gl.SMOOTH, gl.NOPERSPECTIVE, gl.FLAT))
    count = 0
    for x, y, b in inside_pixels():
        smooth = (b * A / W).sum() / (b / W).sum()                     # eq. 14.9
        linear = (b * A).sum()
        z_w = (b * (0.5 * Z + 0.5)).sum()                             # eq. 14.10
        assert abs(other[y, x, 1] - smooth) < 2e-5 * 8
        assert abs(other[y, x, 2] - linear) < 2e-5 * 8
        assert other[y, x, 3] == np.float32(A[2])                     # flat: last vertex
        assert frag[y, x, 0] == x + 0.5 and frag[y, x, 1] == y + 0.5
        assert abs(frag[y, x, 2] - z_w) < 1e-6
        assert abs(frag[y, x, 3] - (b / W).sum()) < 1e-6              # 1 / w_c
        assert other[y, x, 0] == 1.0                                  # front facing (CCW)
        count += 1
    assert count > 40


def test_front_facing_follows_front_face_state():
    rows = np.array([window_to_clip(x, y, 8) for x, y in [(0, 0), (0, 8), (8, 0)]])   # CW
    for front_face, expected in ((gl.CCW, 0.0), (gl.CW, 1.0)):
        fb = gl.Framebuffer(8, 8, colors=[gl.RGBA32F, gl.RGBA32F], depth=None)
        gl.draw_arrays(fb, gl.State(front_face=front_face), program(0, fs_builtins, n_outputs=2),
                       gl.TRIANGLES, 0, 3, attribs=rows)
        assert fb.color[1][1, 1, 0] == expected
        # and culling the back faces keeps only the front-facing ones
        fb = gl.Framebuffer(8, 8, colors=[gl.RGBA32F, gl.RGBA32F], depth=None)
        gl.draw_arrays(fb, gl.State(front_face=front_face, cull_face=True),
                       program(0, fs_builtins, n_outputs=2), gl.TRIANGLES, 0, 3, attribs=rows)
        assert (fb.color[0][1, 1, 0] != 0) == (expected == 1.0)


def flat_colours(mode, quad, convention):
    """Draw 4 vertices whose flat output is the vertex number; return the value at
    a pixel inside the first and the second triangle."""
    rows = np.array([np.concatenate([window_to_clip(x, y, 8), [k, 0, 0, 1]])
                     for k, (x, y) in enumerate(quad)], np.float32)
    fb = gl.Framebuffer(8, 8, colors=[gl.RGBA32F], depth=None)
    fb.clear(color=(-1.0, 0.0, 0.0, 0.0))
    state = gl.State(provoking_vertex=convention, cull_face=True)    # both must be front-facing
    gl.draw_arrays(fb, state, program(4, fs_inputs, interpolation=(gl.FLAT,) * 4), mode, 0, 4,
                   attribs=rows)
    return fb.color[0][..., 0]


def test_strip_winding_and_provoking_vertex():
    quad = [(0, 0), (8, 0), (0, 8), (8, 8)]     # triangles (0,1,2) and (1,3,2) in GL order
    last = flat_colours(gl.TRIANGLE_STRIP, quad, gl.LAST_VERTEX_CONVENTION)
    first = flat_colours(gl.TRIANGLE_STRIP, quad, gl.FIRST_VERTEX_CONVENTION)
    assert (last >= 0).all() and (first >= 0).all()      # no culled half: winding kept
    assert last[1, 1] == 2 and last[6, 6] == 3           # table 13.2: vertex i+2
    assert first[1, 1] == 0 and first[6, 6] == 1         # vertex i


def test_fan_provoking_vertex():
    fan = [(0, 0), (8, 0), (8, 8), (0, 8)]      # triangles (0,1,2) and (0,2,3)
    last = flat_colours(gl.TRIANGLE_FAN, fan, gl.LAST_VERTEX_CONVENTION)
    first = flat_colours(gl.TRIANGLE_FAN, fan, gl.FIRST_VERTEX_CONVENTION)
    assert last[1, 6] == 2 and last[6, 1] == 3           # tri 0 is below the diagonal
    assert first[1, 6] == 1 and first[6, 1] == 2


def _round_to_float32(x) -> np.float32:
    """IEEE 754 round-to-nearest-even of an exact Fraction to float32 (normal range only),
    from its integer significand: independent of numpy's and the FPU's rounding."""
    from fractions import Fraction

    if x == 0:
        return np.float32(0.0)
    sign, x = (-1 if x < 0 else 1), abs(x)
    e = x.numerator.bit_length() - x.denominator.bit_length()
    while Fraction(2) ** e > x:
        e -= 1
    while Fraction(2) ** (e + 1) <= x:
        e += 1
    scaled = x / Fraction(2) ** (e - 23)           # in [2^23, 2^24)
    m, rest = divmod(scaled.numerator, scaled.denominator)
    twice = 2 * rest
    if twice > scaled.denominator or (twice == scaled.denominator and m % 2 == 1):
        m += 1
    return np.float32(sign * m * 2.0 ** (e - 23))


def test_fma32_rounds_once():
    """interpolate.fma32 is IEEE fusedMultiplyAdd: a*b + c exact, then one rounding to float32
    (the plane evaluation's llvm.fmuladd on FMA CPUs). The first case is where a float64 sum
    rounded again to float32 is off by one ulp: a*b + c lies just above a float32 half-way
    point whose even neighbour is below."""
    from fractions import Fraction

    from refrender.raster.interpolate import fma32

    f32 = np.float32
    hard = (f32(1 + 2.0 ** -23), f32(-(2.0 ** -24) * (1 - 2.0 ** -23)), f32(1 + 3 * 2.0 ** -23))
    assert f32(np.float64(hard[0]) * np.float64(hard[1]) + np.float64(hard[2])) == f32(1 + 2.0 ** -22)
    rng = np.random.default_rng(20261216)
    cases = [hard] + [tuple(f32(v) for v in rng.normal(0, 1, 3) * 10.0 ** rng.integers(-3, 4, 3))
                      for _ in range(2000)]
    for a, b, c in cases:
        exact = Fraction(float(a)) * Fraction(float(b)) + Fraction(float(c))
        assert fma32(a, b, c) == _round_to_float32(exact), (a, b, c)
    assert fma32(*hard) == hard[2]
