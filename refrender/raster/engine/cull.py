"""Culling before the vertex shader, for speed only: which boxes of geometry lie certainly
outside the clip volume, so that a draw may leave their primitives out (draw_elements'
`primitives`) and spend no vertex shading, assembly or clipping on them.

Why the bytes cannot change: a triangle whose three vertices are all outside one clip plane
produces no fragment (GL 4.3 §13.5: clipping keeps only the part inside every plane), and
clip.clip_and_project drops exactly those by their clip codes. Leaving it out of the draw,
with every other primitive kept in submission order and under its own primitive and instance
id, therefore leaves every buffer and every pixel trace as they were.

The test errs only toward keeping. For a box [lo, hi] of world positions P and a clip
matrix M (the float32 values the vertex shader multiplies by, here in float64), the exact
distance to plane k (-w <= x <= w etc.: d = r_k . (P, 1), r_k a sum or difference of two rows
of M) is at most its maximum over the box, r_k . c + |r_k| . e (centre c, half-extent e).
The vertex shader computes d in float32: the clip position (four products and three sums,
each rounded), from a position rounded to float32 itself (for instanced geometry,
scale * p + offset), and then w - x. Each of those roundings moves d by at most 2^-24 times
the magnitudes involved, so the error is below 16 * 2^-24 * sum_j (|M_wj| + |M_xj|) * A_j
(A = per axis the largest magnitude the position's float32 arithmetic involves, by default
the box's largest |coordinate|, and 1), and MARGIN is a hundred times that.
A box is outside only when that maximum is below -MARGIN times that sum, so its every
vertex is outside the plane in the shader's float32 as well (a computed d < 0 is the clip
code's 'outside'; NaN or infinite bounds compare false and are kept).
"""

import numpy as np

MARGIN = 1e-4   # relative; the float32 error bound above is 16 * 2^-24, about 1e-6

# llvmpipe's plane order (clip.plane_distance): right, left, top, bottom, near, far:
# d = w - x, w + x, w - y, w + y, w + z, w - z
_PLANES = ((0, -1.0), (0, 1.0), (1, -1.0), (1, 1.0), (2, 1.0), (2, -1.0))


def boxes_outside(lo, hi, clip_matrix, magnitude=None) -> np.ndarray:
    """bool (n,): box i ([lo[i], hi[i]], float64 (n, 3) world positions) is certainly wholly
    outside one clip plane of clip position = clip_matrix @ (P, 1) (float64 (4, 4), row-major,
    the float32 matrix the shader uses). magnitude: float64 (n, 3), per axis the largest
    magnitude the shader's float32 position arithmetic meets in box i (e.g. |p| scale + |offset|
    for scale * p + offset); default max(|lo|, |hi|), right for positions used as they are."""
    lo = np.asarray(lo, np.float64)
    hi = np.asarray(hi, np.float64)
    m = np.asarray(clip_matrix, np.float64)
    centre = np.concatenate([(lo + hi) * 0.5, np.ones((len(lo), 1))], axis=1)
    extent = np.concatenate([(hi - lo) * 0.5, np.zeros((len(lo), 1))], axis=1)
    if magnitude is None:
        magnitude = np.maximum(np.abs(lo), np.abs(hi))
    size = np.concatenate([np.maximum(np.asarray(magnitude, np.float64), np.maximum(np.abs(lo), np.abs(hi))),
                           np.ones((len(lo), 1))], axis=1)
    outside = np.zeros(len(lo), bool)
    for axis, sign in _PLANES:
        r = m[3] + sign * m[axis]
        worst = centre @ r + extent @ np.abs(r)
        slack = MARGIN * (size @ (np.abs(m[3]) + np.abs(m[axis])))
        outside |= worst < -slack
    return outside
