"""Coverage conformance (GL 4.3 §14.6.1 polygon rasterization, §14.2 invariance).

Polygons sharing an edge must produce each fragment exactly once; a triangle's
fragments must not depend on an integer translation; snapping is RNE of
(x_w - 0.5) * 256 and ties on an edge belong to left and bottom edges.
Fragments are counted by adding 1.0 per fragment into an RGBA32F target, so the
expected image is worked out by hand (all ones, or a known column set).
"""

import numpy as np

from refrender import raster as gl
from shaders_for_tests import (COUNT_STATE, ONES, count_fb, fs_inputs, fs_uniforms, program,
                               window_to_clip)

SIZE = 32
TIE = 1.0 / 512.0       # (x_w - 0.5) * 256 lands exactly on .5: an RNE tie


def lattice(rng, n, kind):
    """(n+1)^2 window positions covering [0, SIZE]^2, interior ones moved by `kind`."""
    g = np.linspace(0.0, SIZE, n + 1)
    x, y = np.meshgrid(g, g)
    interior = (x > 0) & (x < SIZE) & (y > 0) & (y < SIZE)
    if kind == "random":            # anywhere on the 1/256 snap grid, or off it
        x = np.where(interior, x + rng.uniform(-1.2, 1.2, x.shape), x)
        y = np.where(interior, y + rng.uniform(-1.2, 1.2, y.shape), y)
    elif kind == "centres":         # vertices exactly on pixel centres
        x = np.where(interior, np.floor(x) + 0.5, x)
        y = np.where(interior, np.floor(y) + 0.5, y)
    elif kind == "ties":            # vertices exactly on snap ties
        odd = 2 * rng.integers(-3, 3, x.shape) + 1
        x = np.where(interior, np.floor(x) + 0.5 + odd * TIE, x)
        y = np.where(interior, np.floor(y) + 0.5 + odd[::-1] * TIE, y)
    return np.stack([x, y], -1).reshape(-1, 2)


def mesh_draw(rng, kind):
    n = 8
    pts = lattice(rng, n, kind)
    attribs = np.stack([window_to_clip(px, py, SIZE) for px, py in pts])
    tris = []
    for j in range(n):
        for i in range(n):
            a, b, c, d = j * (n + 1) + i, j * (n + 1) + i + 1, (j + 1) * (n + 1) + i, (j + 1) * (n + 1) + i + 1
            pair = [(a, b, d), (a, d, c)] if rng.random() < 0.5 else [(a, b, c), (b, d, c)]
            for t in pair:
                tris.append(t if rng.random() < 0.5 else t[::-1])    # mixed winding
    fb = count_fb(SIZE)
    gl.draw_elements(fb, gl.State(**COUNT_STATE), program(0, fs_uniforms), gl.TRIANGLES,
                     np.array(tris).reshape(-1), attribs=attribs, uniforms=ONES)
    return fb.color[0][..., 0]


def test_shared_edges_cover_each_pixel_once():
    rng = np.random.default_rng(20)
    for kind in ("random", "centres", "ties"):
        for _ in range(3):
            counts = mesh_draw(rng, kind)
            assert np.array_equal(counts, np.ones((SIZE, SIZE), np.float32)), kind


def test_fan_around_a_pixel_centre_covers_each_pixel_once():
    # Centre on pixel (16, 16)'s centre; the ring walks the viewport's border CCW.
    ring = ([(x, 0.0) for x in range(0, SIZE, 4)] + [(SIZE, y) for y in range(0, SIZE, 4)]
            + [(x, SIZE) for x in range(SIZE, 0, -4)] + [(0.0, y) for y in range(SIZE, 0, -4)])
    ring.append(ring[0])
    pts = [(16.5, 16.5)] + ring
    attribs = np.stack([window_to_clip(x, y, SIZE) for x, y in pts])
    fb = count_fb(SIZE)
    gl.draw_arrays(fb, gl.State(**COUNT_STATE), program(0, fs_uniforms), gl.TRIANGLE_FAN, 0,
                   len(pts), attribs=attribs, uniforms=ONES)
    assert np.array_equal(fb.color[0][..., 0], np.ones((SIZE, SIZE), np.float32))


def covered_columns(x_left, x_right):
    """Columns of row 0 covered by a tall quad with vertical edges at x_left, x_right."""
    quad = [(x_left, -4.0), (x_right, -4.0), (x_left, 12.0), (x_right, 12.0)]
    attribs = np.stack([window_to_clip(x, y, 8) for x, y in quad])
    fb = count_fb(8)
    gl.draw_arrays(fb, gl.State(**COUNT_STATE), program(0, fs_uniforms), gl.TRIANGLE_STRIP, 0, 4,
                   attribs=attribs, uniforms=ONES)
    return [x for x in range(8) if fb.color[0][0, x, 0] == 1.0]


def test_snap_is_round_to_nearest_even_and_left_edges_own_ties():
    # (2.5 + 1/512 - 0.5) * 256 = 512.5 -> RNE 512 = column 2's centre, so the edge
    # passes through that centre: a left edge owns it, a right edge does not.
    assert covered_columns(2.5 + TIE, 5.0) == [2, 3, 4]
    assert covered_columns(0.0, 2.5 + TIE) == [0, 1]
    # 3.5 - 1/512 snaps to 767.5 -> RNE 768 = column 3's centre (half-up would agree).
    assert covered_columns(3.5 - TIE, 6.0) == [3, 4, 5]
    # Just past the tie, 2.5 + 3/512 -> 513, right of the centre of column 2.
    assert covered_columns(2.5 + 3 * TIE, 5.0) == [3, 4]


def test_bottom_edges_own_ties_top_edges_do_not():
    # A wide quad whose horizontal edges pass exactly through row centres 2 and 5.
    quad = [(-4.0, 2.5), (12.0, 2.5), (-4.0, 5.5), (12.0, 5.5)]
    attribs = np.stack([window_to_clip(x, y, 8) for x, y in quad])
    fb = count_fb(8)
    gl.draw_arrays(fb, gl.State(**COUNT_STATE), program(0, fs_uniforms), gl.TRIANGLE_STRIP, 0, 4,
                   attribs=attribs, uniforms=ONES)
    rows = [y for y in range(8) if fb.color[0][y, 0, 0] == 1.0]
    assert rows == [2, 3, 4]


def test_integer_translation_translates_fragments():
    # §14.2: moving the viewport by whole pixels moves x_w, y_w exactly (vertices
    # on the 1/256 grid), so the fragments move with it, exactly. Interpolated
    # values are anchored at the framebuffer origin (llvmpipe's plane equations,
    # docs/semantics.md), so they may move by float rounding only: <= 1 step.
    rng = np.random.default_rng(14)
    n = 60
    win = np.round(rng.uniform(-8, 72, (n * 3, 2)) * 256) / 256 + 0.5 / 256
    colours = rng.uniform(0, 1, (n * 3, 4))
    colours[:, 3] = 1.0                 # alpha 255 marks a covered pixel
    images = []
    for ox, oy in ((0, 0), (13, 7)):
        attribs = np.concatenate([np.stack([window_to_clip(x, y, 64) for x, y in win]),
                                  colours.astype(np.float32)], 1)
        fb = gl.Framebuffer(96, 96, colors=[gl.RGBA8], depth=None)
        fb.clear(color=(0, 0, 0, 0))
        gl.draw_arrays(fb, gl.State(viewport=(ox, oy, 64, 64)), program(4, fs_inputs),
                       gl.TRIANGLES, 0, 3 * n, attribs=attribs)
        images.append(fb.color[0])
    here, moved = images[0][:64, :64].astype(int), images[1][7:71, 13:77].astype(int)
    assert (here[..., 3] == 255).sum() > 1000
    assert np.array_equal(here[..., 3], moved[..., 3])
    assert np.abs(here - moved).max() <= 1
    assert not images[1][:7].any() and not images[1][:, :13].any()


def test_zero_area_after_snapping_is_dropped():
    # Three distinct vertices, collinear once snapped to 1/256 px.
    pts = [(1.0, 1.0), (7.0, 1.0 + 1 / 4096), (4.0, 1.0 + 1 / 8192)]
    attribs = np.stack([window_to_clip(x, y, 8) for x, y in pts])
    fb = count_fb(8)
    gl.draw_arrays(fb, gl.State(**COUNT_STATE), program(0, fs_uniforms), gl.TRIANGLES, 0, 3,
                   attribs=attribs, uniforms=ONES)
    assert not fb.color[0].any()
