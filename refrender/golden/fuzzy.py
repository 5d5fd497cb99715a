"""A port of dEQP's fuzzyCompare (VK-GL-CTS framework/common/tcuFuzzyImageCompare.cpp).

For comparing GPU renders of heavily filtered or blended content (caustics, fog,
additive sun rays) with the CPU golden. Steps, as in dEQP:

1. Both images (RGB gets alpha 255) are blurred with the separable kernel
   [0.1, 0.8, 0.1], edges clamped, rounded back to 8 bits after each pass.
2. For each interior pixel (the 1-px border is not scored), the squared colour
   distance, after a dead zone of 4 per channel, to the nearest of: the pixel at
   the same place in the other image, its 8 neighbours, and 32 random bilinear
   samples within ±1 px. Taken in both directions; the smaller counts.
3. score = sum of (distance^2)^2 / 251^4 (251 = 255 - dead zone). No normalisation
   by area: dEQP's suggested thresholds (0.02 to 0.05) are for its image sizes.

Deviation from dEQP, on purpose: the random sample positions come from numpy's
PCG64 seeded 667 (dEQP: de::Random(667)): for each interior row, top to bottom,
32 (u, v) pairs per pixel for ref -> cmp, then for cmp -> ref, drawn whether the
search exits early or not; every interior pixel is scored (maxSampleSkip = 0).
Scores are therefore deterministic and close to dEQP's, not bit-identical to them.
The per-pixel search is a numba kernel in float32 with dEQP's evaluation order.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from refrender.golden.mask import EXACT, FAILED, LENIENT

DEAD_ZONE = 4
SEED = 667
SAMPLES = 32
KERNEL = (np.float32(0.1), np.float32(0.8), np.float32(0.1))
HALF, ONE, TWO = np.float32(0.5), np.float32(1.0), np.float32(2.0)


def _round_u8(values: np.ndarray) -> np.ndarray:
    # dEQP roundToUint8Sat: (int)(v + 0.5f) clamped to [0, 255]
    return np.clip(np.floor(values + np.float32(0.5)), 0, 255).astype(np.uint8)


def _blur_axis(pixels: np.ndarray, axis: int) -> np.ndarray:
    n = pixels.shape[axis]
    prev = np.take(pixels, np.clip(np.arange(n) - 1, 0, n - 1), axis=axis).astype(np.float32)
    here = pixels.astype(np.float32)
    nxt = np.take(pixels, np.clip(np.arange(n) + 1, 0, n - 1), axis=axis).astype(np.float32)
    # Same summation order as dEQP: kernel taps left to right, in float32.
    return _round_u8(prev * KERNEL[0] + here * KERNEL[1] + nxt * KERNEL[2])


def blur(image: np.ndarray) -> np.ndarray:
    """[0.1, 0.8, 0.1] separable blur of an RGB(A) uint8 image, returned as RGBA."""
    if image.shape[2] == 3:
        image = np.concatenate([image, np.full(image.shape[:2] + (1,), 255, np.uint8)], axis=2)
    return _blur_axis(_blur_axis(image, 1), 0)


@njit(cache=True)
def _dist2(p, q) -> int:
    """dEQP colorDistSquared: squared RGBA distance after the dead zone."""
    total = 0
    for c in range(4):
        d = abs(np.int32(p[c]) - np.int32(q[c])) - DEAD_ZONE
        if d > 0:
            total += d * d
    return total


@njit(cache=True)
def _bilinear_dist2(pixel, surface, u, v) -> int:
    """Distance from pixel to dEQP's bilinearSample of surface at pixel-space (u, v)."""
    h, w = surface.shape[0], surface.shape[1]
    us, vs = u - HALF, v - HALF
    fx, fy = np.float32(math.floor(us)), np.float32(math.floor(vs))
    a, b = us - fx, vs - fy
    i0, j0 = min(max(int(fx), 0), w - 1), min(max(int(fy), 0), h - 1)
    i1, j1 = min(max(int(fx) + 1, 0), w - 1), min(max(int(fy) + 1, 0), h - 1)
    total = 0
    for c in range(4):
        # dEQP's expression, evaluated left to right in float32, rounded to 8 bits.
        f = (np.float32(surface[j0, i0, c]) * (ONE - a) * (ONE - b)
             + np.float32(surface[j0, i1, c]) * a * (ONE - b)
             + np.float32(surface[j1, i0, c]) * (ONE - a) * b
             + np.float32(surface[j1, i1, c]) * a * b)
        sample = min(max(int(math.floor(f + HALF)), 0), 255)
        d = abs(np.int32(pixel[c]) - np.int32(sample)) - DEAD_ZONE
        if d > 0:
            total += d * d
    return total


@njit(cache=True)
def _row_min_dist2(pixels, surface, y, offsets, out):
    """dEQP distSquaredToNeighbor for the interior pixels of row y (out[x] = distance)."""
    w = surface.shape[1]
    for x in range(1, w - 1):
        p = pixels[y, x]
        best = _dist2(p, surface[y, x])
        for dy in range(-1, 2):
            for dx in range(-1, 2):
                if best > 0 and (dy != 0 or dx != 0):
                    best = min(best, _dist2(p, surface[y + dy, x + dx]))
        for k in range(SAMPLES):
            if best == 0:  # exact either way: the offsets are drawn whether used or not
                break
            u = np.float32(x) + offsets[x - 1, k, 0] * TWO - HALF
            v = np.float32(y) + offsets[x - 1, k, 1] * TWO - HALF
            best = min(best, _bilinear_dist2(p, surface, u, v))
        out[x] = best


def fuzzy_compare(expected: np.ndarray, actual: np.ndarray) -> tuple[float, np.ndarray]:
    """(score, mask) for two uint8 images of the same shape; pass when score <= threshold."""
    h, w = expected.shape[:2]
    ref, cmp = blur(expected), blur(actual)
    rng = np.random.default_rng(SEED)
    dist2 = np.zeros((h, w), np.int64)
    ref_to_cmp, cmp_to_ref = np.zeros(w, np.int64), np.zeros(w, np.int64)
    for y in range(1, h - 1):
        # Per row, top to bottom: the ref->cmp offsets, then the cmp->ref ones.
        _row_min_dist2(ref, cmp, y, rng.random((w - 2, SAMPLES, 2), dtype=np.float32), ref_to_cmp)
        _row_min_dist2(cmp, ref, y, rng.random((w - 2, SAMPLES, 2), dtype=np.float32), cmp_to_ref)
        dist2[y, 1:w - 1] = np.minimum(ref_to_cmp, cmp_to_ref)[1:w - 1]
    scale4 = float(255 - DEAD_ZONE) ** 4
    score = float(int((dist2 * dist2).sum()) / scale4)  # int64: exact, like dEQP's uint64 sum
    differs = (expected != actual).any(axis=2)
    mask = np.where(differs, LENIENT, EXACT).astype(np.uint8)
    mask[dist2 > 0] = FAILED
    return score, mask
