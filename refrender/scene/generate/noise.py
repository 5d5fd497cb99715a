"""Perlin gradient noise in 2D and 3D, summed over octaves (docs/original.md section 3, eq. 1 and 2).

The lattice noise is Ken Perlin's "improved noise" (2002): a seeded permutation of
0..255 hashes each lattice corner to a gradient, the corner contributions
``g . (p - corner)`` are blended with the quintic fade ``6t^5 - 15t^4 + 10t^3``
(C2, so normals computed from the noise have no creases). Gradients: 2D uses the
eight directions (+-1, +-1), (+-1, 0), (0, +-1); 3D uses Perlin's twelve cube-edge
directions (four repeated to make sixteen). The noise is 0 at every lattice point.
Its range is [-1, 1] in 2D (reached at cell centres with aligned gradients); in 3D
it stays within about +-1.04.

Octaves follow docs/original.md eq. (1) and (2) *as written*:

    f_i = f_{i-1} / persistence,   a_i = a_{i-1} * persistence,   fbm = sum_i a_i noise(f_i x)

(persistence 0.5 gives the usual doubling of frequency and halving of amplitude,
which the 2D textures use to stay tileable). ``fbm_norm`` divides the sum by
``sum_i persistence^i`` so its range is +-a_0 whatever the persistence (the
terrain heights use it; otherwise persistence 2.9 would make the bottom 40 times
higher than its amplitude says).

Periodic noise: the lattice wraps every ``period`` cells (1..256); 256 is the
permutation's own period. Arithmetic is float64 inside numba (deterministic,
no fastmath); callers store float32.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

PERM_SIZE = 256


def make_permutation(rng: np.random.Generator) -> np.ndarray:
    """A seeded permutation of 0..255, repeated twice (int32[512]) so hashes need no wrap."""
    p = rng.permutation(PERM_SIZE).astype(np.int32)
    return np.concatenate([p, p])


@njit(cache=True)
def fade(t):
    """Perlin's quintic interpolant 6t^5 - 15t^4 + 10t^3 (C2 at 0 and 1)."""
    return t * t * t * (t * (t * 6.0 - 15.0) + 10.0)


@njit(cache=True)
def lerp(t, a, b):
    return a + t * (b - a)


@njit(cache=True)
def lattice(f, period):
    """Lattice index of the floored coordinate f, wrapped into [0, period). Coordinates
    beyond 2^53 (or not finite) have no meaningful cell: they map to 0 rather than
    overflowing the integer conversion and indexing outside the permutation."""
    if not abs(f) < 9.0e15:
        return 0
    return int(f) % period


@njit(cache=True)
def grad2(h, x, y):
    """Dot product of the hashed 2D gradient with (x, y)."""
    h = h & 7
    if h == 0:
        return x + y
    if h == 1:
        return -x + y
    if h == 2:
        return x - y
    if h == 3:
        return -x - y
    if h == 4:
        return x
    if h == 5:
        return -x
    if h == 6:
        return y
    return -y


@njit(cache=True)
def grad3(h, x, y, z):
    """Dot product of the hashed 3D gradient (Perlin 2002, 12 cube edges) with (x, y, z)."""
    h = h & 15
    u = x if h < 8 else y
    if h < 4:
        v = y
    elif h == 12 or h == 14:
        v = x
    else:
        v = z
    return (u if (h & 1) == 0 else -u) + (v if (h & 2) == 0 else -v)


@njit(cache=True)
def perlin2(x, y, perm, period):
    """2D gradient noise at (x, y); the lattice repeats every ``period`` cells."""
    fx = np.floor(x)
    fy = np.floor(y)
    xf = x - fx
    yf = y - fy
    xi = lattice(fx, period)
    yi = lattice(fy, period)
    xj = (xi + 1) % period
    yj = (yi + 1) % period
    u = fade(xf)
    v = fade(yf)
    n00 = grad2(perm[perm[xi] + yi], xf, yf)
    n10 = grad2(perm[perm[xj] + yi], xf - 1.0, yf)
    n01 = grad2(perm[perm[xi] + yj], xf, yf - 1.0)
    n11 = grad2(perm[perm[xj] + yj], xf - 1.0, yf - 1.0)
    return lerp(v, lerp(u, n00, n10), lerp(u, n01, n11))


@njit(cache=True)
def perlin2_points(xs, ys, perm, period):
    """perlin2 at each point (xs[k], ys[k]), float64."""
    out = np.empty(len(xs))
    for k in range(len(xs)):
        out[k] = perlin2(xs[k], ys[k], perm, period)
    return out


@njit(cache=True)
def perlin3(x, y, z, perm, period):
    """3D gradient noise at (x, y, z); the lattice repeats every ``period`` cells."""
    fx = np.floor(x)
    fy = np.floor(y)
    fz = np.floor(z)
    xf = x - fx
    yf = y - fy
    zf = z - fz
    xi = lattice(fx, period)
    yi = lattice(fy, period)
    zi = lattice(fz, period)
    xj = (xi + 1) % period
    yj = (yi + 1) % period
    zj = (zi + 1) % period
    u = fade(xf)
    v = fade(yf)
    w = fade(zf)
    a0 = perm[perm[xi] + yi]
    a1 = perm[perm[xi] + yj]
    b0 = perm[perm[xj] + yi]
    b1 = perm[perm[xj] + yj]
    n000 = grad3(perm[a0 + zi], xf, yf, zf)
    n100 = grad3(perm[b0 + zi], xf - 1.0, yf, zf)
    n010 = grad3(perm[a1 + zi], xf, yf - 1.0, zf)
    n110 = grad3(perm[b1 + zi], xf - 1.0, yf - 1.0, zf)
    n001 = grad3(perm[a0 + zj], xf, yf, zf - 1.0)
    n101 = grad3(perm[b0 + zj], xf - 1.0, yf, zf - 1.0)
    n011 = grad3(perm[a1 + zj], xf, yf - 1.0, zf - 1.0)
    n111 = grad3(perm[b1 + zj], xf - 1.0, yf - 1.0, zf - 1.0)
    x00 = lerp(u, n000, n100)
    x10 = lerp(u, n010, n110)
    x01 = lerp(u, n001, n101)
    x11 = lerp(u, n011, n111)
    return lerp(w, lerp(v, x00, x10), lerp(v, x01, x11))


@njit(cache=True)
def octave_period(freq, tile):
    """Lattice period of one octave: ``freq`` cells per unit tile, or the permutation's 256."""
    if tile and freq < PERM_SIZE:
        return max(1, int(freq + 0.5))
    return PERM_SIZE


@njit(cache=True)
def fbm2(x, y, perm, octaves, persistence, freq, ampl, tile):
    """Octave sum of 2D noise by eq. (1), (2). ``tile``: periodic over the unit square."""
    total = 0.0
    f = freq
    a = ampl
    for _ in range(octaves):
        total += a * perlin2(x * f, y * f, perm, octave_period(f, tile))
        f = f / persistence
        a = a * persistence
    return total


@njit(cache=True)
def fbm3(x, y, z, perm, octaves, persistence, freq, ampl, tile):
    """Octave sum of 3D noise by eq. (1), (2). ``tile``: periodic over the unit cube."""
    total = 0.0
    f = freq
    a = ampl
    for _ in range(octaves):
        total += a * perlin3(x * f, y * f, z * f, perm, octave_period(f, tile))
        f = f / persistence
        a = a * persistence
    return total


@njit(cache=True)
def amplitude_sum(octaves, persistence):
    """sum_{i < octaves} persistence^i: the ratio of the octave sum's range to a_0's."""
    total = 0.0
    a = 1.0
    for _ in range(octaves):
        total += a
        a = a * persistence
    return total


@njit(cache=True, parallel=True)
def fbm2_grid(xs, ys, perm, octaves, persistence, freq, ampl, tile, normalise):
    """fbm2 on the grid (xs[i], ys[j]) -> float64[len(ys), len(xs)] (row j = ys[j]).

    ``normalise`` divides by amplitude_sum so the range is +-ampl (see module doc).
    """
    out = np.empty((ys.shape[0], xs.shape[0]))
    scale = 1.0 / amplitude_sum(octaves, persistence) if normalise else 1.0
    for j in prange(ys.shape[0]):
        for i in range(xs.shape[0]):
            out[j, i] = fbm2(xs[i], ys[j], perm, octaves, persistence, freq, ampl, tile) * scale
    return out


@njit(cache=True, parallel=True)
def fbm3_points(xs, ys, zs, perm, octaves, persistence, freq, ampl, normalise):
    """fbm3 at the points (xs[k], ys[k], zs[k]) -> float64[len(xs)] (``normalise`` as fbm2_grid)."""
    out = np.empty(xs.shape[0])
    scale = 1.0 / amplitude_sum(octaves, persistence) if normalise else 1.0
    for k in prange(xs.shape[0]):
        out[k] = fbm3(xs[k], ys[k], zs[k], perm, octaves, persistence, freq, ampl, False) * scale
    return out


def texture_noise(size: int, perm: np.ndarray, octaves: int, freq: int) -> np.ndarray:
    """Tileable noise for a size x size texture, range about +-1: texel centres
    (i + 0.5) / size, doubling octaves (persistence 0.5) from ``freq`` cells per tile."""
    if freq < 1 or freq * 2 ** (octaves - 1) > PERM_SIZE:
        raise ValueError("texture noise frequencies must be integers 1..256 cells per tile")
    centres = (np.arange(size, dtype=np.float64) + 0.5) / size
    return fbm2_grid(centres, centres, perm, octaves, 0.5, float(freq), 1.0, True, True)
