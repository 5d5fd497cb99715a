"""Points (GL 4.3 core §14.4, §14.4.1; GLSL 4.30 §7.1 gl_PointSize and gl_PointCoord): expected
values from the spec's formulas, worked out exactly.

§14.4.1: a point of size `size` at (x_w, y_w) covers the fragments whose centres (x_f + 1/2,
y_f + 1/2) lie in the square of side `size` centred on it (a centre on its left or bottom edge
is inside, on its right or top edge outside: llvmpipe's tie rule, docs/semantics.md "Points"),
with gl_PointCoord s = 1/2 + (x_f + 1/2 - x_w) / size and t = 1/2 - (y_f + 1/2 - y_w) / size
(UPPER_LEFT) or 1/2 + ... (LOWER_LEFT). Sizes here are multiples of 1/256, positions of 1/4, so
llvmpipe's snapping changes nothing and the values are exact in float32.
"""

from fractions import Fraction

import numpy as np
import pytest

from refrender import raster as gl
from refrender.errors import UserError
from shaders_for_tests import point_program, window_to_clip

S = 32
WHITE = (1.0, 1.0, 1.0, 1.0)


def rows(points, size=S):
    """Attribute rows of (x_w, y_w, size[, z_w-ish z_d, w_c, colour]) points in a size x size viewport."""
    out = []
    for p in points:
        xw, yw, point_size = p[:3]
        z, w = (p[3], p[4]) if len(p) > 3 else (0.0, 1.0)
        colour = p[5] if len(p) > 5 else WHITE
        out.append([*window_to_clip(xw, yw, size, z, w), *colour, point_size])
    return np.array(out, np.float32)


def draw(points, width=S, depth=None, mode=gl.POINTS, **state):
    """Draw the points with PROGRAM_POINT_SIZE on (unless given); returns the framebuffer."""
    fb = gl.Framebuffer(width, width, colors=[gl.RGBA8, gl.RGBA32F], depth=depth)
    fb.clear(color=(0.0, 0.0, 0.0, 0.0))
    state.setdefault("program_point_size", True)
    attribs = rows(points, width) if not isinstance(points, np.ndarray) else points
    gl.draw_arrays(fb, gl.State(**state), point_program(), mode, 0, len(attribs), attribs=attribs)
    return fb


def covered(fb):
    return fb.color[1][..., 3] != 0          # gl_FragCoord.w = 1 / w_c, never 0


def expected_span(centre, size):
    """§14.4.1 on one axis, exactly: the x_f with centre - size/2 <= x_f + 1/2 < centre + size/2."""
    c, h = Fraction(centre), Fraction(size) / 2
    return [x for x in range(S) if c - h <= x + Fraction(1, 2) < c + h]


@pytest.mark.parametrize("size", [1, 2, 3, 4, 5, 8])
@pytest.mark.parametrize("centre", [16.0, 16.5])
def test_integer_sizes_cover_a_size_by_size_square(size, centre):
    mask = covered(draw([(centre, centre, size)]))
    assert mask.sum() == size * size
    xs = expected_span(centre, size)
    assert np.array_equal(np.flatnonzero(mask.any(axis=0)), xs)
    assert np.array_equal(np.flatnonzero(mask.any(axis=1)), xs)


@pytest.mark.parametrize("size", [1.5, 2.5, 3.75, 7.875, 0.5 + 1 / 256])
@pytest.mark.parametrize("cx, cy", [(16.0, 16.5), (16.25, 15.75), (16.5, 16.0)])
def test_non_integer_sizes_follow_the_formula(size, cx, cy):
    mask = covered(draw([(cx, cy, size)]))
    xs, ys = expected_span(cx, max(size, 1.0)), expected_span(cy, max(size, 1.0))
    assert mask.sum() == len(xs) * len(ys)
    assert np.array_equal(np.flatnonzero(mask.any(axis=0)), xs)
    assert np.array_equal(np.flatnonzero(mask.any(axis=1)), ys)


@pytest.mark.parametrize("origin", [gl.UPPER_LEFT, gl.LOWER_LEFT])
def test_point_coord_at_known_pixels(origin):
    fb = draw([(16.0, 16.0, 4)], point_sprite_coord_origin=origin)
    coord = fb.color[1]
    quarter = [0.125, 0.375, 0.625, 0.875]           # 1/2 + (x_f + 1/2 - 16) / 4 for x_f = 14..17
    for i, x in enumerate(range(14, 18)):
        for j, y in enumerate(range(14, 18)):
            t = quarter[3 - j] if origin == gl.UPPER_LEFT else quarter[j]
            assert (coord[y, x, 0], coord[y, x, 1]) == (quarter[i], t)


def test_point_coord_of_a_wide_point_spans_zero_to_one():
    fb = draw([(16.0, 16.0, 16)])
    s, t = fb.color[1][8:24, 8:24, 0], fb.color[1][8:24, 8:24, 1]
    assert np.array_equal(s[0], (np.arange(16) + 0.5) / 16)
    assert np.array_equal(t[:, 0], 1.0 - (np.arange(16) + 0.5) / 16)      # UPPER_LEFT, the default


def test_size_is_clamped_to_255():
    width = 260
    fb = draw([(130.5, 130.5, 300.0)], width=width)
    mask = covered(fb)
    assert mask.sum() == 255 * 255
    s = fb.color[1][130, mask[130], 0]
    assert abs(s[0] - 0.5 / 255) < 1e-6 and abs(s[-1] - 254.5 / 255) < 1e-6


@pytest.mark.parametrize("size", [0.25, 0.0, -3.0, float("nan")])
def test_sizes_below_one_draw_one_pixel(size):
    fb = draw([(16.5, 16.5, size)])
    assert np.array_equal(np.argwhere(covered(fb)), [[16, 16]])
    assert tuple(fb.color[1][16, 16, :2]) == (0.5, 0.5)


def test_program_point_size_off_uses_the_state_size():
    assert covered(draw([(16.0, 16.0, 5)], program_point_size=False, point_size=3.0)).sum() == 9
    assert covered(draw([(16.0, 16.0, 5)], program_point_size=False)).sum() == 1      # GL's default 1.0
    assert covered(draw([(16.0, 16.0, 5)], program_point_size=True, point_size=3.0)).sum() == 25


def test_every_fragment_gets_the_vertex_depth_and_outputs():
    colour = (0.25, 0.625, 0.75, 0.375)
    fb = draw([(16.0, 16.0, 6, 0.3, 2.0, colour)], depth=gl.DEPTH_COMPONENT32F, depth_test=True,
              depth_func=gl.ALWAYS)
    mask = covered(fb)
    assert mask.sum() == 36
    depths = set(fb.depth[mask].tolist())                          # z_d = 0.6 / 2, z_w = z_d / 2 + 1/2
    assert len(depths) == 1 and abs(depths.pop() - 0.65) < 1e-7
    assert set(fb.color[1][mask, 2].tolist()) == {0.375}            # v_colour.a
    assert set(fb.color[1][mask, 3].tolist()) == {0.5}              # gl_FragCoord.w = 1 / w_c
    assert set(map(tuple, fb.color[0][mask].tolist())) == {(64, 159, 191, 96)}


def test_depth_test_and_blending_as_for_triangles():
    fb = draw([(16.0, 16.0, 4, 0.5, 1.0, (1.0, 0.0, 0.0, 1.0)),    # z_w 0.75
               (17.0, 16.0, 4, 0.8, 1.0, (0.0, 1.0, 0.0, 1.0)),    # farther: fails LESS where they overlap
               (15.0, 16.0, 4, -0.5, 1.0, (0.0, 0.0, 1.0, 1.0))],  # nearer: blended ONE + ONE
              depth=gl.DEPTH_COMPONENT24, depth_test=True, blend=[True, False], blend_src=gl.ONE,
              blend_dst=gl.ONE)
    c = fb.color[0]
    assert tuple(c[16, 17]) == (255, 0, 0, 255)      # red, and green failed the depth test there
    assert tuple(c[16, 18]) == (0, 255, 0, 255)      # green alone
    assert tuple(c[16, 14]) == (255, 0, 255, 255)    # red + blue
    assert tuple(c[16, 13]) == (0, 0, 255, 255)


def test_clipped_by_the_centre_and_cut_at_the_viewport():
    # the centre inside the viewport (8, 8, 16, 16): the square is cut at its edge (llvmpipe's
    # rule; GL allows it, §14.4.1 and §13.5); the centre outside: the whole point is discarded
    fb = gl.Framebuffer(S, S, colors=[gl.RGBA8, gl.RGBA32F])
    fb.clear()
    inside = [*window_to_clip(0.5, 8.0, 16), *WHITE, 6.0]     # window (8.5, 16) of the 16-pixel viewport
    outside = [*window_to_clip(-0.25, 8.0, 16), *WHITE, 6.0]
    below_near = [0.0, 0.0, -1.5, 1.0, *WHITE, 6.0]
    attribs = np.array([inside, outside, below_near], np.float32)
    gl.draw_arrays(fb, gl.State(viewport=(8, 8, 16, 16), program_point_size=True), point_program(), gl.POINTS,
                   0, 3, attribs=attribs)
    mask = covered(fb)
    assert np.array_equal(np.flatnonzero(mask.any(axis=0)), range(8, 11))      # 5..10, cut at x = 8
    assert np.array_equal(np.flatnonzero(mask.any(axis=1)), range(13, 19))


def test_points_are_traced_and_instanced():
    fb = gl.Framebuffer(S, S, colors=[gl.RGBA8, gl.RGBA32F])
    fb.clear()
    attribs = rows([(4.0, 4.0, 2), (16.0, 16.0, 2)])
    trace = gl.draw_arrays(fb, gl.State(program_point_size=True), point_program(), gl.POINTS, 0, 2,
                           attribs=attribs, instance_count=2, trace=(16, 16))
    assert [(t["primitive"], t["instance"], t["result"]) for t in trace] == [(1, 0, "written"), (1, 1, "written")]
    assert trace[0]["inputs"][2:6] == WHITE


@pytest.mark.parametrize("call, message", [
    (lambda: gl.State(point_size=0.0), "point_size"),
    (lambda: gl.State(point_sprite_coord_origin=gl.UPPER_LEFT + 7), "point_sprite_coord_origin"),
    (lambda: gl.Interface(fragment_in=[gl.Var("gl_FragCoord", "vec4")]), "built-in inputs"),
    (lambda: gl.Interface(vertex_out=[gl.Var("gl_PointSize", "vec2")]), "must be a float"),
])
def test_user_errors(call, message):
    with pytest.raises(UserError, match=message):
        call()


def test_program_point_size_index_is_checked():
    from shaders_for_tests import fs_point, vs_point
    with pytest.raises(UserError, match="point_size=5"):
        gl.Program(vertex=vs_point, fragment=fs_point, n_vs_out=5, point_size=5)
    prog = gl.Program(vertex=vs_point, fragment=fs_point, n_vs_out=5, point_size=4, point_coord=True,
                      interpolation=(gl.FLAT,) * 5, n_outputs=2)
    assert prog.n_fs_in == 7 and list(prog.interpolation) == [gl.FLAT] * 5 + [gl.SMOOTH] * 2


def test_lanes_shade_points_to_the_same_bits():
    from shaders_for_tests import POINT_IFACE, fs_point, vs_point
    rng = np.random.default_rng(7)
    attribs = np.array([[*window_to_clip(*rng.uniform(2, 30, 2), S, rng.uniform(-0.9, 0.9), rng.uniform(0.5, 2)),
                         *rng.uniform(0, 1, 4), rng.uniform(0.5, 12)] for _ in range(40)], np.float32)
    images = []
    for lanes in (False, True):
        fb = gl.Framebuffer(S, S, colors=[gl.RGBA8, gl.RGBA32F], depth=gl.DEPTH_COMPONENT24)
        fb.clear()
        prog = gl.Program(vertex=vs_point, fragment=fs_point, interface=POINT_IFACE, lanes=lanes)
        gl.draw_arrays(fb, gl.State(depth_test=True, program_point_size=True), prog, gl.POINTS, 0, len(attribs),
                       attribs=attribs)
        images.append([np.asarray(fb.color[0]).copy(), np.asarray(fb.color[1]).view(np.uint32).copy(), fb.depth.copy()])
    assert images[0][0].any()
    for a, b in zip(*images):
        assert np.array_equal(a, b)


@pytest.mark.parametrize("offset", [0.6, -0.3, 0.25])
@pytest.mark.parametrize("centre, size", [(16.0, 2.0), (16.5, 3.0), (16.25, 4.5)])
def test_coverage_offset_grows_and_shrinks_the_square(offset, centre, size):
    """State.coverage_offset (refrender's, for the port judge; docs/porting.md "The envelope"):
    every edge of the square moves out (> 0) or in (< 0) by |offset| pixel, as a triangle's
    edges do: the covered centres are those within size / 2 + offset of the point's centre."""
    mask = covered(draw([(centre, centre, size)], coverage_offset=offset))
    xs = expected_span(centre, size + 2 * offset)
    assert np.array_equal(np.flatnonzero(mask.any(axis=0)), xs)
    assert np.array_equal(np.flatnonzero(mask.any(axis=1)), xs)
    assert mask.sum() == len(xs) ** 2
