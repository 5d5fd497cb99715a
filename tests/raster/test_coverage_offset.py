"""raster.State.coverage_offset (refrender's own state, docs/semantics.md "Rasterization"):
a triangle grown (d > 0) or shrunk (d < 0) by |d| pixel along every edge's normal.

The expected coverage is plane geometry in float64, independent of the rasterizer: the
snapped vertices (RNE of (x_w - 0.5) * 256, as GL's rule), and a pixel centre is covered
when its signed distance to each edge's line (positive inside) is at least -d and, for
d > 0, it lies in the snapped bounding box grown by d (so the grown triangle is the mitred
offset triangle with its spikes cut: it still holds every point within d of the triangle,
which is what the port judge needs, and a sliver does not grow without bound). Centres
within 1/256 pixel of that boundary are left out (the rule rounds the moved edge up to the
next 1/65536 of a sub-pixel step), and so are centres on an edge for d = 0 (the fill rule)."""

import numpy as np
import pytest

from refrender import raster as gl
from refrender.errors import UserError
from shaders_for_tests import COUNT_STATE, ONES, count_fb, fs_uniforms, program, window_to_clip

SIZE = 24


def expected(tri_window, d):
    """(covered, decided) bool (SIZE, SIZE) arrays, row = window y. (Exact ties of the box
    test fall on 1/256 multiples, which the random vertices do not hit.)"""
    snapped = np.rint((np.asarray(tri_window, np.float64) - 0.5) * 256.0) / 256.0 + 0.5
    a, b, c = snapped
    area = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
    if area < 0:
        b, c = c, b
    ys, xs = np.mgrid[0:SIZE, 0:SIZE] + 0.5
    dist = []
    for p, q in ((a, b), (b, c), (c, a)):        # counter-clockwise: inside on the left
        e = q - p
        dist.append((e[0] * (ys - p[1]) - e[1] * (xs - p[0])) / np.hypot(*e))
    dist = np.stack(dist)
    covered = (dist >= -d).all(axis=0)
    decided = (np.abs(dist + d) > 1.0 / 256.0).all(axis=0)
    if d > 0:
        g = np.ceil(256.0 * d) / 256.0
        lo, hi = np.minimum(np.minimum(a, b), c) - g, np.maximum(np.maximum(a, b), c) + g
        covered &= (xs >= lo[0]) & (xs <= hi[0]) & (ys >= lo[1]) & (ys <= hi[1])
    return covered, decided


def drawn(tri_window, d):
    fb = count_fb(SIZE)
    attribs = np.stack([window_to_clip(x, y, SIZE) for x, y in tri_window])
    gl.draw_arrays(fb, gl.State(coverage_offset=d, **COUNT_STATE), program(0, fs_uniforms), gl.TRIANGLES,
                   0, 3, attribs=attribs, uniforms=ONES)
    return fb.color[0][..., 0]


@pytest.mark.parametrize("d", [0.3, 0.047, -0.047, -0.3, 0.9])
def test_grown_and_shrunk_coverage_is_the_offset_triangle(d):
    rng = np.random.default_rng(7)
    for _ in range(12):
        tri = rng.uniform(2.0, SIZE - 2.0, (3, 2))
        counts = drawn(tri, d)
        assert set(np.unique(counts)) <= {0.0, 1.0}          # each centre once at most
        covered, decided = expected(tri, d)
        assert np.array_equal(counts[decided] == 1.0, covered[decided]), (tri, d)


def test_zero_offset_is_gl_rule():
    rng = np.random.default_rng(8)
    for _ in range(12):
        tri = rng.uniform(2.0, SIZE - 2.0, (3, 2))
        plain = np.zeros((SIZE, SIZE), np.float32)
        fb = count_fb(SIZE)
        attribs = np.stack([window_to_clip(x, y, SIZE) for x, y in tri])
        gl.draw_arrays(fb, gl.State(**COUNT_STATE), program(0, fs_uniforms), gl.TRIANGLES, 0, 3,
                       attribs=attribs, uniforms=ONES)
        plain[...] = fb.color[0][..., 0]
        assert np.array_equal(drawn(tri, 0.0), plain)


@pytest.mark.parametrize("bad", [2.0, -1.5, float("nan"), float("inf")])
def test_offset_out_of_range_is_refused(bad):
    with pytest.raises(UserError, match="coverage_offset"):
        gl.State(coverage_offset=bad)
