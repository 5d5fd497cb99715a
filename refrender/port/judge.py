"""One stage of a port against refrender under a profile (docs/porting.md, "Reading the verdict").

Every value (a pixel's or texel's channels) gets one of the golden harness's mask states:
EXACT (the same bytes), WITHIN (|port - refrender| <= the profile's tolerance in every
channel), LENIENT (outside that, but within the tolerance of the range that refrender's
raster variants span: refrender.port.variants) or FAILED. A stage passes when at most the
profile's max_failing values fail.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from refrender.golden.compare import EXACT, FAILED, LENIENT, WITHIN

CHANNELS = {"unorm8": "RGBA", "float32": "xyzw", "depth24": "k"}


@dataclass
class StageResult:
    stage: object
    passed: bool
    mask: np.ndarray          # (n, n) uint8 of EXACT / WITHIN / LENIENT / FAILED
    figures: dict


def _channels(a: np.ndarray) -> np.ndarray:
    return a[..., None] if a.ndim == 2 else a


def _same_bytes(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    a8 = np.ascontiguousarray(_channels(a)).view(np.uint8)
    b8 = np.ascontiguousarray(_channels(b)).view(np.uint8)
    return (a8 == b8).all(axis=-1)


def tolerance(stage, ref: np.ndarray, profile) -> np.ndarray:
    """The per-value bound, broadcastable to the stage's (n, n, c) float64 values."""
    if stage.fmt == "unorm8":
        return np.float64(profile.unorm8)
    if stage.fmt == "depth24":
        return np.float64(profile.depth24)
    magnitude = np.abs(ref[..., :3]).max(axis=-1, keepdims=True).astype(np.float32)
    return profile.ulps * np.spacing(magnitude).astype(np.float64)


def _ulp_distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """|a - b| in float32 ulps (ordered bit patterns; -0 and +0 are 1 apart)."""
    def ordered(x):
        bits = np.ascontiguousarray(x, np.float32).view(np.int32).astype(np.int64)
        return np.where(bits < 0, np.int64(-(1 << 31)) - bits, bits)
    return np.abs(ordered(a) - ordered(b))


def local_slope(a: np.ndarray) -> np.ndarray:
    """Per value, |dv/dx| + |dv/dy| of the surface it lies on: along each axis the smaller of
    the two one-sided differences (the side across an edge is the larger one)."""
    def axis_slope(axis):
        d = np.abs(np.diff(a, axis=axis))
        pad = [(0, 0)] * a.ndim
        pad[axis] = (1, 0)
        back = np.pad(d, pad, mode="edge")
        pad[axis] = (0, 1)
        return np.minimum(back, np.pad(d, pad, mode="edge"))
    return axis_slope(0) + axis_slope(1)


def judge(stage, ref: np.ndarray, port: np.ndarray, profile, candidates=(), reach: float = 0.0,
          far: float = 0.0) -> StageResult:
    """The verdict and figures of one stage (module doc). reach: how far (pixels) the port's
    sample point on a surface may lie from refrender's or a displaced render's on the same
    surface (refrender.port.variants); the range around each of them grows by reach times
    its local slope. far: the farthest of those sample points (pixels): a candidate farther
    from refrender's value than the tolerance plus far times the local slope shows a jump (an
    edge, a footprint, a tie), and makes the value partial (docs/porting.md, "The verdict")."""
    r = _channels(ref).astype(np.float64)
    p = _channels(port).astype(np.float64)
    tol = tolerance(stage, ref, profile)
    exact = _same_bytes(ref, port)
    # a zero bound means the same bytes (-0.0 is not +0.0, a NaN is not a NaN of other bits)
    within = exact if not np.any(tol) else (np.abs(p - r) <= tol).all(axis=-1)
    slack = reach * local_slope(r) if reach else 0.0
    lo, hi = r - slack, r + slack
    spread = np.zeros_like(r)        # how far the candidates' own values lie from refrender's
    for cand in candidates:
        c = _channels(cand.values).astype(np.float64)
        c_hi = c if cand.high is None else _channels(cand.high).astype(np.float64)
        c_slack = reach * local_slope(c) if (reach and cand.widen and cand.high is None) else 0.0
        c_lo, c_hi = c - c_slack, c_hi + c_slack
        if cand.admit is not None:
            c_lo = np.where(cand.admit[..., None], c_lo, r)
            c_hi = np.where(cand.admit[..., None], c_hi, r)
        np.minimum(lo, c_lo, out=lo)
        np.maximum(hi, c_hi, out=hi)
        gap = np.maximum(np.abs(c - r), np.abs(c_hi - r))
        np.maximum(spread, gap if cand.admit is None else np.where(cand.admit[..., None], gap, 0.0), out=spread)
    in_range = ((p >= lo - tol) & (p <= hi + tol)).all(axis=-1) if len(candidates) else within
    # partial: where refrender's own candidates disagree beyond the tolerance (an edge within the
    # snapping distance, a texture footprint, a texel border): dEQP's COVERAGE_PARTIAL
    smooth = tol + far * local_slope(r) if far else tol
    partial = (spread > smooth).any(axis=-1) if len(candidates) else np.zeros(exact.shape, bool)
    mask = np.full(exact.shape, FAILED, np.uint8)
    mask[in_range] = LENIENT
    mask[within] = WITHIN
    mask[exact] = EXACT
    failing = mask == FAILED
    failed = int(failing.sum())
    failed_partial = int((failing & partial).sum())
    budget = int(np.floor(profile.partial_per_size * mask.shape[0]))
    figures = _figures(stage, ref, port, mask, r, p)
    figures["failed"] = failed
    figures["failed_partial"] = failed_partial
    figures["partial"] = int(partial.sum())
    figures["partial_budget"] = budget
    figures["failures"] = _failures(stage, ref, port, mask, lo - tol, hi + tol)
    figures["bias"] = bias = _bias(stage, r, p, ~partial, profile)
    passed = (failed - failed_partial <= profile.max_failing and failed_partial <= budget
              and bias.get("passed", True))
    return StageResult(stage, passed, mask, figures)


def _bias(stage, r, p, tight, profile) -> dict:
    """The systematic-error test of an 8-bit stage (docs/porting.md, "The bias test"): the mean
    of port - refrender per channel over the values whose envelope is tight (not partial) must
    lie within +-profile.bias_mean LSB, when there are at least profile.bias_values of them."""
    if stage.fmt != "unorm8" or not profile.bias_values:
        return {}
    n = int(tight.sum())
    out = {"values": n, "bound": profile.bias_mean, "min_values": profile.bias_values}
    if n < profile.bias_values:
        out["passed"] = True
        return out
    mean = (p - r)[tight].mean(axis=0)
    out["mean"] = {c: float(m) for c, m in zip(CHANNELS["unorm8"], mean)}
    out["passed"] = bool(np.all(np.abs(mean) <= profile.bias_mean))
    return out


def _first(stage, ref, port, where: np.ndarray):
    hits = np.argwhere(where)
    if not len(hits):
        return None
    row, x = (int(v) for v in hits[0])
    return {"x": x, "row": row, "where": stage.where(x, row, ref.shape[0]),
            "refrender": _channels(ref)[row, x].tolist(), "port": _channels(port)[row, x].tolist()}


FAILURES_LISTED = 20


def _failures(stage, ref, port, mask, low, high) -> list:
    """The first FAILURES_LISTED failing values (row-major): place, both values and the range
    the profile allowed there (per channel)."""
    out = []
    for row, x in np.argwhere(mask == FAILED)[:FAILURES_LISTED]:
        row, x = int(row), int(x)
        out.append({"x": x, "row": row, "where": stage.where(x, row, ref.shape[0]),
                    "refrender": _channels(ref)[row, x].tolist(), "port": _channels(port)[row, x].tolist(),
                    "low": [float(v) for v in np.broadcast_to(low, _channels(ref).shape)[row, x]],
                    "high": [float(v) for v in np.broadcast_to(high, _channels(ref).shape)[row, x]]})
    return out


def _figures(stage, ref, port, mask, r, p) -> dict:
    n = mask.size
    counts = {name: int((mask == state).sum())
              for name, state in (("exact", EXACT), ("within", WITHIN), ("lenient", LENIENT), ("failed", FAILED))}
    delta = np.abs(p - r)
    names = CHANNELS[stage.fmt]
    if stage.fmt == "float32":
        max_diff = {c: float(delta[..., i].max()) for i, c in enumerate(names)}
    else:
        max_diff = {c: int(delta[..., i].max()) for i, c in enumerate(names)}
    out = {"values": n, "counts": counts, "identical_share": counts["exact"] / n,
           "within_share": (n - counts["failed"]) / n, "max_abs_diff": max_diff,
           "first_difference": _first(stage, ref, port, mask != EXACT),
           "first_failure": _first(stage, ref, port, mask == FAILED)}
    if stage.fmt == "float32":
        out["max_ulps"] = int(_ulp_distance(ref, port).max())
    return out
