"""The tile kernel's batches (refrender/raster/tiles.py; docs/semantics.md, Rasterization):
a triangle's covered pixels in a tile are packed into batches of at most BATCH fragments,
its rows from the lowest up and each row left to right, every covered pixel exactly once.

The expected pixels come from the three edge functions evaluated at every pixel of the
tile with numpy (E = A x + B y + C + bias >= 0 for all three edges, §14.6.1), not from
the kernel's span solving and walking; the triangles are random ones in 1/256-pixel
units, large ones (many rows split across batches) and small ones.
"""

import numpy as np
import pytest
from numba import njit

from refrender.raster.tiles import BATCH, pack_fragments

TILE = 64


@njit(cache=True)
def packed(e0, e1, e2, x_lo, x_hi, y_lo, y_hi):
    """Every batch pack_fragments gives for one triangle and tile, driven as the tile
    kernel drives it: (xs, ys, batch sizes, whether frag_xy held the float32 coordinates)."""
    frag_x, frag_y = np.empty(BATCH, np.int64), np.empty(BATCH, np.int64)
    frag_xy = np.empty((2, BATCH), np.float32)
    xs, ys = np.empty(TILE * TILE, np.int64), np.empty(TILE * TILE, np.int64)
    sizes = np.zeros(TILE * TILE, np.int64)
    total, batches, floats_match = 0, 0, True
    y, x, x_end = y_lo - 1, 0, -1
    while y <= y_hi:
        n, y, x, x_end = pack_fragments(e0, e1, e2, x_lo, x_hi, y_hi, y, x, x_end, frag_x, frag_y, frag_xy)
        if n == 0:
            break
        sizes[batches] = n
        batches += 1
        for i in range(n):
            xs[total + i], ys[total + i] = frag_x[i], frag_y[i]
            floats_match &= frag_xy[0, i] == np.float32(frag_x[i]) and frag_xy[1, i] == np.float32(frag_y[i])
        total += n
    return xs[:total], ys[:total], sizes[:batches], floats_match


def edges_of(v):
    """The kernel's edge tuples (A * 256, B * 256, C, bias) of a counter-clockwise triangle
    with vertices v (3, 2) in 1/256-pixel units from pixel centres: E(x, y) = A * 256 x +
    B * 256 y + C at pixel (x, y); ties (E = 0) belong to left and bottom edges."""
    out = []
    for i in range(3):
        (x0, y0), (x1, y1) = v[i], v[(i + 1) % 3]
        a, b = y0 - y1, x1 - x0
        c = x0 * y1 - x1 * y0
        owns_ties = a > 0 or (a == 0 and b < 0)
        out.append((int(a) * 256, int(b) * 256, int(c), 0 if owns_ties else -1))
    return tuple(out)


def expected(edges, x_lo, x_hi, y_lo, y_hi):
    ys, xs = np.mgrid[y_lo:y_hi + 1, x_lo:x_hi + 1]
    inside = np.ones(xs.shape, bool)
    for a, b, c, bias in edges:
        inside &= a * xs.astype(np.int64) + b * ys.astype(np.int64) + c + bias >= 0
    return xs[inside], ys[inside]        # row-major from the lowest row: the batches' order


def random_triangle(rng, span):
    v = rng.integers(-8 * 256, (TILE + 8) * 256, size=(1, 2)) + rng.integers(-span * 256, span * 256, size=(3, 2))
    area = (v[1, 0] - v[0, 0]) * (v[2, 1] - v[0, 1]) - (v[2, 0] - v[0, 0]) * (v[1, 1] - v[0, 1])
    return v if area > 0 else v[::-1]


@pytest.mark.parametrize("span", [2, 12, 40, 120])
def test_batches_hold_every_covered_pixel_once_in_row_order(span):
    rng = np.random.default_rng(4242 + span)
    split_rows = 0
    for _ in range(60):
        v = random_triangle(rng, span)
        edges = edges_of(v)
        x_lo, y_lo = 0, 0
        x_hi, y_hi = TILE - 1, TILE - 1
        xs, ys, sizes, floats_match = packed(*edges, x_lo, x_hi, y_lo, y_hi)
        want_x, want_y = expected(edges, x_lo, x_hi, y_lo, y_hi)
        assert np.array_equal(xs, want_x) and np.array_equal(ys, want_y)
        assert floats_match
        assert sizes.sum() == len(want_x)
        assert np.all(sizes[:-1] == BATCH) and (len(sizes) == 0 or 0 < sizes[-1] <= BATCH)
        ends = np.cumsum(sizes)[:-1]     # a row carried on into the next batch
        split_rows += int(np.sum(ys[ends - 1] == ys[np.minimum(ends, len(ys) - 1)]))
    if span >= 40:
        assert split_rows > 0            # the case the batches must get right was exercised
