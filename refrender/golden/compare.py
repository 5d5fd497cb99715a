"""Image and array comparison modes, after dEQP's tcuImageCompare (VK-GL-CTS).

- ``Exact()``: the default and the only mode for the CPU reference: decoded pixels
  identical, float arrays identical by bits (NaN == NaN when the bits agree).
- ``Threshold(channel=1, position_deviation=0, max_failing_pixels=0, window=None,
  array_ulps=0, array_int_max_abs=0)``:
  for GPU ports. A pixel passes when every channel's |Δ| <= channel (dEQP
  intThresholdCompare; 1 = 2^(8-8), dEQP's getColorThreshold for 8-bit targets).
  With position_deviation=d it may instead pass when a pixel within ±d px in the
  *other* image matches within the threshold, checked in both directions (dEQP
  intThresholdPositionDeviationCompare, searches clamped to the image;
  accept_out_of_bounds=True accepts the d-wide border as dEQP's
  acceptOutOfBoundsAsAnyValue does). The image passes when at most
  max_failing_pixels fail (dEQP ...ErrorThresholdCompare) and, with window=(W, M),
  at most M fail in any W x W window (Skia Gold sample_area, pixelmatch windowSize).
- ``Fuzzy(threshold=0.05)``: a port of dEQP fuzzyCompare, see fuzzy.py.
- ``compare_arrays(expected, actual, ulps=0, int_max_abs=0)``: bits, or for float
  arrays at most ``ulps`` units in the last place (dEQP floatUlpThresholdCompare:
  denormals flushed, NaN == NaN), for integer arrays (DEPTH24 values, ids) at most
  ``int_max_abs`` apart (dEQP's integer threshold compares).

Every image comparison returns a per-pixel mask with four states (mask.py): EXACT,
WITHIN (threshold), LENIENT (passed only through position deviation or the fuzzy
neighbourhood search) and FAILED.
All arithmetic is integer (or, in fuzzy.py, float32 like dEQP), so verdicts are
deterministic.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from refrender.golden.fuzzy import fuzzy_compare
from refrender.golden.mask import EXACT, FAILED, LENIENT, WITHIN

CHANNEL_NAMES = "RGBA"


@dataclass(frozen=True)
class Exact:
    mode = "exact"


@dataclass(frozen=True)
class Threshold:
    channel: int | tuple = 1  # one |Δ| bound for all channels, or one per channel
    position_deviation: int = 0
    max_failing_pixels: int = 0
    window: tuple | None = None  # (size W, max failing M in any W x W window)
    accept_out_of_bounds: bool = False
    array_ulps: int = 0  # float arrays: within this many ULPs (0 = bit-exact)
    array_int_max_abs: int = 0  # integer arrays (DEPTH24 ...): |Δ| at most this (0 = exact)
    mode = "threshold"


@dataclass(frozen=True)
class Fuzzy:
    threshold: float = 0.05  # dEQP: valid images usually score < 0.01; use 0.02 to 0.05
    mode = "fuzzy"


def profile_description(profile) -> dict:
    return {"mode": profile.mode, **asdict(profile)}


@dataclass
class Comparison:
    passed: bool
    mask: np.ndarray | None  # (h, w) uint8 of EXACT/WITHIN/LENIENT/FAILED; None on shape mismatch
    stats: dict


def difference_stats(expected: np.ndarray, actual: np.ndarray) -> dict:
    """Profile-independent numbers: max |Δ| per channel, differing pixels, the first one."""
    delta = np.abs(expected.astype(np.int16) - actual.astype(np.int16))
    differs = delta.max(axis=2) > 0
    count = int(differs.sum())
    names = CHANNEL_NAMES[: expected.shape[2]]
    stats = {
        "max_abs_diff": {c: int(delta[..., i].max()) for i, c in enumerate(names)},
        "differing_pixels": count,
        "differing_percent": round(100.0 * count / differs.size, 4),
        "rms": round(float(np.sqrt(np.mean(delta.astype(np.float64) ** 2))), 6),
        "first_difference": None,
    }
    if count:
        row, x = (int(v) for v in np.argwhere(differs)[0])
        stats["first_difference"] = {
            "x": x, "row_from_top": row, "gl_window_y": expected.shape[0] - 1 - row,
            "expected": expected[row, x].tolist(), "actual": actual[row, x].tolist(),
        }
    return stats


def _within(a: np.ndarray, b: np.ndarray, channel) -> np.ndarray:
    return (np.abs(a.astype(np.int16) - b.astype(np.int16)) <= np.asarray(channel)).all(axis=2)


def _found_within_deviation(pixels: np.ndarray, other: np.ndarray, channel: int, d: int) -> np.ndarray:
    """True where some pixel of ``other`` within ±d (clamped to the image) matches ``pixels``."""
    h, w = pixels.shape[:2]
    padded = np.pad(other, ((d, d), (d, d), (0, 0)), mode="edge")
    inside = np.pad(np.ones((h, w), bool), d, mode="constant", constant_values=False)
    found = np.zeros((h, w), bool)
    for dy in range(-d, d + 1):
        for dx in range(-d, d + 1):
            window = (slice(d + dy, d + dy + h), slice(d + dx, d + dx + w))
            found |= inside[window] & _within(pixels, padded[window], channel)
    return found


def max_in_window(failed: np.ndarray, size: int) -> int:
    """The largest number of True pixels in any size x size window (integral image)."""
    h, w = failed.shape
    sh, sw = min(size, h), min(size, w)
    integral = np.zeros((h + 1, w + 1), np.int64)
    integral[1:, 1:] = failed.astype(np.int64).cumsum(0).cumsum(1)
    sums = (integral[sh:, sw:] - integral[:-sh, sw:] - integral[sh:, :-sw] + integral[:-sh, :-sw])
    return int(sums.max())


def _threshold(expected, actual, profile: Threshold) -> Comparison:
    mask = np.full(expected.shape[:2], EXACT, np.uint8)
    differs = (expected != actual).any(axis=2)
    within = _within(expected, actual, profile.channel)
    mask[differs & within] = WITHIN
    bad = ~within
    d = profile.position_deviation
    if d > 0:
        lenient = bad & _found_within_deviation(expected, actual, profile.channel, d) \
            & _found_within_deviation(actual, expected, profile.channel, d)
        if profile.accept_out_of_bounds:
            border = np.ones_like(bad)
            border[d:-d or None, d:-d or None] = False
            lenient |= bad & border
        mask[lenient] = LENIENT
        bad &= ~lenient
    mask[bad] = FAILED
    failing = int(bad.sum())
    stats = {"failing_pixels": failing, "failing_percent": round(100.0 * failing / bad.size, 4),
             "lenient_pixels": int((mask == LENIENT).sum())}
    passed = failing <= profile.max_failing_pixels
    if profile.window is not None:
        size, most = profile.window
        stats["max_failing_in_window"] = max_in_window(bad, size)
        passed = passed and stats["max_failing_in_window"] <= most
    return Comparison(passed, mask, stats)


def compare_images(expected: np.ndarray, actual: np.ndarray, profile=None) -> Comparison:
    """Compare two uint8 (h, w, c) images under a profile (default Exact())."""
    profile = profile or Exact()
    if expected.shape != actual.shape:
        return Comparison(False, None, {
            "profile": profile_description(profile),
            "shape_mismatch": {"expected": list(expected.shape), "actual": list(actual.shape)}})
    stats = {"profile": profile_description(profile), **difference_stats(expected, actual)}
    if isinstance(profile, Exact):
        mask = np.where((expected != actual).any(axis=2), FAILED, EXACT).astype(np.uint8)
        result = Comparison(stats["differing_pixels"] == 0, mask, {})
    elif isinstance(profile, Threshold):
        result = _threshold(expected, actual, profile)
    elif isinstance(profile, Fuzzy):
        score, mask = fuzzy_compare(expected, actual)
        result = Comparison(score <= profile.threshold, mask, {"fuzzy_score": score})
    else:
        raise TypeError(f"unknown comparison profile {profile!r}")
    result.stats = {**stats, **result.stats}
    return result


def _ordered_float_bits(values: np.ndarray) -> np.ndarray:
    """Float bits as integers that count ULPs monotonically (-0 and +0 both 0)."""
    int_type = np.int32 if values.dtype.itemsize == 4 else np.int64
    flushed = np.where(np.abs(values) < np.finfo(values.dtype).tiny, 0, values).astype(values.dtype)
    bits = flushed.view(int_type).astype(np.int64)
    # Sign-magnitude to two's complement: a negative float's bits b mean -(b - INT_MIN).
    return np.where(bits < 0, np.int64(np.iinfo(int_type).min) - bits, bits)


def _int_distance(expected: np.ndarray, actual: np.ndarray) -> np.ndarray:
    """|expected - actual| of two integer arrays, exact for every value of their dtype.

    Both are viewed as the unsigned type of their width: the larger minus the smaller,
    taken modulo 2^bits, is the true distance (it always fits), with no overflow."""
    unsigned = np.dtype(f"u{expected.dtype.itemsize}")
    e, a = expected.astype(unsigned), actual.astype(unsigned)
    return np.where(expected >= actual, e - a, a - e)


def compare_arrays(expected: np.ndarray, actual: np.ndarray, ulps: int = 0, int_max_abs: int = 0) -> Comparison:
    """Bit-exact array comparison (or within ``ulps`` for float arrays, ``int_max_abs`` for integer ones)."""
    if expected.dtype != actual.dtype or expected.shape != actual.shape:
        return Comparison(False, None, {"dtype_or_shape_mismatch": {
            "expected": [expected.dtype.name, list(expected.shape)],
            "actual": [actual.dtype.name, list(actual.shape)]}})
    e_bytes = np.ascontiguousarray(expected).view(np.uint8).reshape(expected.shape + (-1,))
    a_bytes = np.ascontiguousarray(actual).view(np.uint8).reshape(actual.shape + (-1,))
    differs = (e_bytes != a_bytes).any(axis=-1)
    count = int(differs.sum())
    stats = {"differing_values": count, "differing_percent": round(100.0 * count / max(differs.size, 1), 4),
             "first_difference": None, "max_abs_diff": 0.0}
    if count:
        index = tuple(int(i) for i in np.argwhere(differs)[0])
        stats["first_difference"] = {"index": list(index), "expected": expected[index].item(),
                                     "actual": actual[index].item()}
        both_finite = differs & np.isfinite(expected) & np.isfinite(actual) \
            if expected.dtype.kind == "f" else differs
        if both_finite.any():
            gap = np.abs(expected[both_finite].astype(np.float64) - actual[both_finite].astype(np.float64))
            stats["max_abs_diff"] = float(gap.max())
    passed = count == 0
    if ulps and expected.dtype.kind == "f" and count:
        e_nan, a_nan = np.isnan(expected), np.isnan(actual)
        distance = np.abs(_ordered_float_bits(expected) - _ordered_float_bits(actual))
        ok = (e_nan & a_nan) | (~e_nan & ~a_nan & (distance <= ulps))
        stats["max_ulps"] = int(distance[~e_nan & ~a_nan].max()) if (~e_nan & ~a_nan).any() else 0
        stats["failing_values"] = int((~ok).sum())
        passed = stats["failing_values"] == 0
    if int_max_abs and expected.dtype.kind in "iu" and count:
        distance = _int_distance(expected, actual)
        stats["max_int_diff"] = int(distance.max())
        stats["failing_values"] = int((distance > int_max_abs).sum())
        passed = stats["failing_values"] == 0
    return Comparison(passed, None, stats)
