"""Tileable 3D Voronoi distances and the caustics texture (docs/original.md section 3, eq. 3 and 4).

Generators lie in the cube [0, whd)^3; a texel (i, j, k) stands for its centre
(i + 0.5, j + 0.5, k + 0.5). Distances wrap in every axis (eq. 4):

    d(a, b) = sqrt( sum_k min(|a_k - b_k|, whd - |a_k - b_k|)^2 )

so the texture tiles under GL_REPEAT. For each texel we need F1 and F2, the
distances to the nearest and the second-nearest generator.

Two constructions give the same bytes:
- ``voronoi_f1_f2`` (the one the assets use): scipy's periodic k-d tree
  (``cKDTree(boxsize=whd)``) finds, for each block of texels (8^3, or about one
  generator spacing on a side when generators are denser), every generator
  that can be among the two nearest of any texel in the block (all generators
  within F2(block centre) + 2 * half-diagonal of it, by the triangle inequality);
  a numba loop then evaluates eq. 4 against those candidates only.
- ``voronoi_f1_f2_brute``: the original's loop over every generator for every
  texel (tests and the benchmark only).
Both evaluate eq. 4 with the same arithmetic, so F1 and F2 agree to the bit.

Caustic intensity (a **choice** of docs/original.md; docs/scene-choices.md): real
caustics are bright thin lines around darker cells, and F2 - F1 is 0 exactly on
a cell boundary. With ``s = whd / pointsNum^(1/3)`` the mean generator spacing,

    e = (F2 - F1) / s,   line = 1 - smoothstep(0, CAUSTIC_WIDTH, e),
    alpha = CAUSTIC_FLOOR + (1 - CAUSTIC_FLOOR) * line^2

stored as UNORM8 round(alpha * 255).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange
from scipy.spatial import cKDTree

BLOCK_MAX = 8  # texels per block edge in the k-d tree construction, at most
CAUSTIC_WIDTH = 0.22  # line half-width, in units of the mean generator spacing
CAUSTIC_FLOOR = 0.08  # intensity inside the cells (never fully black)


def voronoi_points(rng: np.random.Generator, count: int, whd: int) -> np.ndarray:
    """``count`` generators uniform in [0, whd)^3, float64 (count, 3)."""
    pts = rng.uniform(0.0, float(whd), size=(count, 3))
    # uniform() can round up to the bound; the k-d tree wants [0, boxsize).
    return np.where(pts >= whd, 0.0, pts)


@njit(cache=True)
def wrapped_sq_distance(ax, ay, az, p, whd):
    """Squared eq. (4) distance from (ax, ay, az) to generator p (float64[3])."""
    dx = abs(ax - p[0])
    dy = abs(ay - p[1])
    dz = abs(az - p[2])
    dx = min(dx, whd - dx)
    dy = min(dy, whd - dy)
    dz = min(dz, whd - dz)
    return dx * dx + dy * dy + dz * dz


@njit(cache=True, parallel=True)
def _f1_f2_blocks(points, whd, block, cand_start, cand_index, f1, f2):
    """F1, F2 (squared, then rooted) of every texel, block by block.

    Block b covers texels [bi*block, ...) in each axis; its candidate generators
    are cand_index[cand_start[b]:cand_start[b+1]]. f1, f2: float64[whd, whd, whd]
    indexed [k, j, i] (layer, row, column).
    """
    nb = (whd + block - 1) // block
    box = float(whd)
    for b in prange(nb * nb * nb):
        bk = b // (nb * nb)
        bj = (b // nb) % nb
        bi = b % nb
        c0 = cand_start[b]
        c1 = cand_start[b + 1]
        for k in range(bk * block, min(whd, (bk + 1) * block)):
            for j in range(bj * block, min(whd, (bj + 1) * block)):
                for i in range(bi * block, min(whd, (bi + 1) * block)):
                    best1 = np.inf
                    best2 = np.inf
                    for c in range(c0, c1):
                        d = wrapped_sq_distance(i + 0.5, j + 0.5, k + 0.5, points[cand_index[c]], box)
                        if d < best1:
                            best2 = best1
                            best1 = d
                        elif d < best2:
                            best2 = d
                    f1[k, j, i] = np.sqrt(best1)
                    f2[k, j, i] = np.sqrt(best2)


def _run_blocks(points, whd, block, candidates):
    start = np.zeros(len(candidates) + 1, dtype=np.int64)
    start[1:] = np.cumsum([len(c) for c in candidates])
    index = np.concatenate([np.asarray(c, dtype=np.int64) for c in candidates])
    f1 = np.empty((whd, whd, whd))
    f2 = np.empty((whd, whd, whd))
    _f1_f2_blocks(np.ascontiguousarray(points, dtype=np.float64), int(whd), int(block), start, index, f1, f2)
    return f1, f2


def voronoi_f1_f2(points: np.ndarray, whd: int) -> tuple[np.ndarray, np.ndarray]:
    """F1, F2 of every texel centre (float64 (whd, whd, whd), [k, j, i]) via the periodic k-d tree."""
    points = np.asarray(points, dtype=np.float64)
    # Blocks about one generator spacing wide keep the candidate lists short.
    block = int(min(BLOCK_MAX, max(2.0, whd / len(points) ** (1.0 / 3.0))))
    nb = (whd + block - 1) // block
    lo = np.arange(nb) * block
    hi = np.minimum(lo + block, whd)
    centre_1d = (lo + hi) / 2.0  # midpoint of the block's texel centres' span
    half_1d = (hi - lo) / 2.0
    ck, cj, ci = np.meshgrid(centre_1d, centre_1d, centre_1d, indexing="ij")
    hk, hj, hi_ = np.meshgrid(half_1d, half_1d, half_1d, indexing="ij")
    centres = np.stack([ci.ravel(), cj.ravel(), ck.ravel()], axis=1)  # (x, y, z) = (i, j, k)
    half_diag = np.sqrt(hi_.ravel() ** 2 + hj.ravel() ** 2 + hk.ravel() ** 2)
    tree = cKDTree(points, boxsize=float(whd))
    k = min(2, len(points))
    dist, _ = tree.query(centres, k=k)
    far = dist if k == 1 else dist[:, -1]
    # Slack for rounding in the tree's own distance arithmetic.
    radius = far + 2.0 * half_diag + 1e-9 * whd
    candidates = tree.query_ball_point(centres, radius, return_sorted=True)
    return _run_blocks(points, whd, block, candidates)


def voronoi_f1_f2_brute(points: np.ndarray, whd: int) -> tuple[np.ndarray, np.ndarray]:
    """The same F1, F2 by testing every generator for every texel (one block = the whole cube)."""
    return _run_blocks(points, whd, whd, [np.arange(len(points))])


def caustic_alpha(f1: np.ndarray, f2: np.ndarray, whd: int, count: int) -> np.ndarray:
    """Caustic intensity UNORM8 from F1, F2 (module doc); a single generator gives flat cells."""
    spacing = whd / float(count) ** (1.0 / 3.0)
    e = (f2 - f1) / spacing  # inf - F1 = inf with one generator: no lines
    t = np.clip(e / CAUSTIC_WIDTH, 0.0, 1.0)
    line = 1.0 - t * t * (3.0 - 2.0 * t)
    alpha = CAUSTIC_FLOOR + (1.0 - CAUSTIC_FLOOR) * line * line
    return np.floor(alpha * 255.0 + 0.5).astype(np.uint8)


def caustics_texture(rng: np.random.Generator, whd: int, count: int, brute: bool = False) -> np.ndarray:
    """The caustics texture data: uint8 (whd, whd, whd, 4), RGB white, Voronoi in alpha."""
    points = voronoi_points(rng, count, whd)
    f1, f2 = (voronoi_f1_f2_brute if brute else voronoi_f1_f2)(points, whd)
    data = np.full((whd, whd, whd, 4), 255, dtype=np.uint8)
    data[..., 3] = caustic_alpha(f1, f2, whd, count)
    return data
