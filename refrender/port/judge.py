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


def judge(stage, ref: np.ndarray, port: np.ndarray, profile, candidates=(), reach: float = 0.0) -> StageResult:
    """The verdict and figures of one stage (module doc). reach: how far (pixels) the port's
    sample point on a surface may lie from refrender's or a displaced render's on the same
    surface (refrender.port.variants); the range around each of them grows by reach times
    its local slope."""
    r = _channels(ref).astype(np.float64)
    p = _channels(port).astype(np.float64)
    tol = tolerance(stage, ref, profile)
    exact = _same_bytes(ref, port)
    # a zero bound means the same bytes (-0.0 is not +0.0, a NaN is not a NaN of other bits)
    within = exact if not np.any(tol) else (np.abs(p - r) <= tol).all(axis=-1)
    slack = reach * local_slope(r) if reach else 0.0
    lo, hi = r - slack, r + slack
    for array, admit in candidates:
        c = _channels(array).astype(np.float64)
        if admit is None:
            c_slack = reach * local_slope(c) if reach else 0.0
            np.minimum(lo, c - c_slack, out=lo)
            np.maximum(hi, c + c_slack, out=hi)
        else:
            np.minimum(lo, np.where(admit[..., None], c, r), out=lo)
            np.maximum(hi, np.where(admit[..., None], c, r), out=hi)
    in_range = ((p >= lo - tol) & (p <= hi + tol)).all(axis=-1) if len(candidates) else within
    mask = np.full(exact.shape, FAILED, np.uint8)
    mask[in_range] = LENIENT
    mask[within] = WITHIN
    mask[exact] = EXACT
    failed = int((mask == FAILED).sum())
    figures = _figures(stage, ref, port, mask, r, p)
    figures["failed"] = failed
    return StageResult(stage, failed <= profile.max_failing, mask, figures)


def _first(stage, ref, port, where: np.ndarray):
    hits = np.argwhere(where)
    if not len(hits):
        return None
    row, x = (int(v) for v in hits[0])
    return {"x": x, "row": row, "where": stage.where(x, row, ref.shape[0]),
            "refrender": _channels(ref)[row, x].tolist(), "port": _channels(port)[row, x].tolist()}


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
