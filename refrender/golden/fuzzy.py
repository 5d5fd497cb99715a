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
PCG64 seeded 667 (dEQP: de::Random(667)), drawn 32 per pixel and direction without
dEQP's early exit, and every interior pixel is scored (maxSampleSkip = 0). Scores
are therefore deterministic and close to dEQP's, not bit-identical to them.
"""

from __future__ import annotations

import numpy as np

from refrender.golden.compare import EXACT, FAILED, LENIENT

DEAD_ZONE = 4
SEED = 667
SAMPLES = 32
ROWS_PER_CHUNK = 16  # bounds memory: chunk rows x width x SAMPLES bilinear taps
KERNEL = (np.float32(0.1), np.float32(0.8), np.float32(0.1))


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


def _dist2(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    delta = np.maximum(np.abs(a.astype(np.int32) - b.astype(np.int32)) - DEAD_ZONE, 0)
    return (delta * delta).sum(axis=-1)


def _bilinear(surface: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """dEQP bilinearSample at pixel-space (u, v): centres at +0.5, edges clamped."""
    h, w = surface.shape[:2]
    us, vs = u - np.float32(0.5), v - np.float32(0.5)
    x0, y0 = np.floor(us).astype(np.int64), np.floor(vs).astype(np.int64)
    a, b = (us - x0).astype(np.float32)[..., None], (vs - y0).astype(np.float32)[..., None]
    i0, i1 = np.clip(x0, 0, w - 1), np.clip(x0 + 1, 0, w - 1)
    j0, j1 = np.clip(y0, 0, h - 1), np.clip(y0 + 1, 0, h - 1)
    one = np.float32(1)
    f = (surface[j0, i0] * ((one - a) * (one - b)) + surface[j0, i1] * (a * (one - b))
         + surface[j1, i0] * ((one - a) * b) + surface[j1, i1] * (a * b))
    return _round_u8(f)


def _min_dist2_to_neighbourhood(rng, pixels, surface, rows, cols) -> np.ndarray:
    """Per interior pixel: nearest squared distance to surface's 3x3 plus random samples."""
    best = _dist2(pixels, surface[rows, cols])
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            if dy or dx:
                best = np.minimum(best, _dist2(pixels, surface[rows + dy, cols + dx]))
    offsets = rng.random((2,) + rows.shape + (SAMPLES,), dtype=np.float32)
    u = cols[..., None].astype(np.float32) + offsets[0] * np.float32(2) - np.float32(0.5)
    v = rows[..., None].astype(np.float32) + offsets[1] * np.float32(2) - np.float32(0.5)
    samples = _bilinear(surface.astype(np.float32), u, v)
    return np.minimum(best, _dist2(pixels[..., None, :], samples).min(axis=-1))


def fuzzy_compare(expected: np.ndarray, actual: np.ndarray) -> tuple[float, np.ndarray]:
    """(score, mask) for two uint8 images of the same shape; pass when score <= threshold."""
    h, w = expected.shape[:2]
    ref, cmp = blur(expected), blur(actual)
    rng = np.random.default_rng(SEED)
    dist2 = np.zeros((h, w), np.int64)
    for top in range(1, h - 1, ROWS_PER_CHUNK):
        rows, cols = np.mgrid[top:min(top + ROWS_PER_CHUNK, h - 1), 1:w - 1]
        ref_to_cmp = _min_dist2_to_neighbourhood(rng, ref[rows, cols], cmp, rows, cols)
        cmp_to_ref = _min_dist2_to_neighbourhood(rng, cmp[rows, cols], ref, rows, cols)
        dist2[rows, cols] = np.minimum(ref_to_cmp, cmp_to_ref)
    scale4 = float(255 - DEAD_ZONE) ** 4
    score = float(int((dist2 * dist2).sum()) / scale4)  # int64: exact, like dEQP's uint64 sum
    differs = (expected != actual).any(axis=2)
    mask = np.where(differs, LENIENT, EXACT).astype(np.uint8)
    mask[dist2 > 0] = FAILED
    return score, mask
