"""Blended layers carried as intervals, for the gpu profile's envelope (docs/porting.md,
"The envelope": "Blended layers").

The animated objects are blended with SRC_ALPHA, ONE_MINUS_SRC_ALPHA, FUNC_ADD on RGBA8
(GL 4.3 section 17.3.8, table 17.1 and 17.2):

    colour   c' = c_s a_s + c_d (1 - a_s)
    alpha    a' = a_s a_s + a_d (1 - a_s)

A conformant GPU's source values at a fragment are not refrender's: its LINEAR lookup of the
object's texture lies anywhere between the smallest and the largest texel within
`texel_radius` texels (footprint.FootprintScene), and a fragment near an edge may be
covered or not. The alpha is not monotonic in a_s (its least value over a_s is at
a_s = a_d / 2), and every layer of a stack chooses its own values, so renders with every
layer at one corner of its range (the stand-ins) do not bound the composite. Here each
pixel's value is an interval instead, carried through the blend fragment by fragment:

- blend_box: the exact least and greatest c' and a' over a box of (c_s, a_s, c_d, a_d).
  c' is increasing in c_s and in c_d (a_s and 1 - a_s are not negative) and linear in a_s,
  so its extremes are at the box's corners: low (c_s, c_d) with a_s at an end, high the
  same. a' is increasing in a_d and convex in a_s (d2a'/da_s2 = 2): its greatest value is
  at an end of the a_s range (a_d high), its least at a_s = a_d / 2 clamped into the range
  (a_d low).
- Rounding: GL blends "as if in floating point" and converts to UNORM8 rounding either way
  (section 2.3.4, eq. 2.3); llvmpipe converts the source to 8 bits first. So each source
  range is widened by half an LSB and each layer's result rounded outwards (floor of the
  low end, ceiling of the high end), for any number of layers.
- blend_bounds: the fragments of an animated stage, every one of them in the order it was
  blended (the raster's every-fragment trace), from the objects drawn with every triangle
  grown by delta (each fragment a port may have, raster.State.coverage_offset) over the
  stand-in textures: colour low and high (alpha high), alpha low, with the occlusion test
  off (a G-buffer whose positions have w = 0), so that every fragment has its source range.
  The occlusion test (the static scene nearer than the fragment's point) is then taken from
  the alpha-high stand-in drawn over the real G-buffer at the centre and at each of the
  sample points (a port's fragment is refrender's surface at a point within delta): a
  fragment it writes at none of them blends as nothing (alpha 0 over the whole footprint, or
  behind the static scene wherever the port's point may be). A fragment that the shrunk
  triangles cover and that is written at the centre and discarded at no sample point is
  certainly there, with a_s at least its alpha-low value; any other may be absent, which
  blends as a_s = 0 (c' = c_d, a' = a_d), so its a_s range starts at 0.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from refrender import raster as gl
from refrender.raster.draw import TRACE_EVERY
from refrender.scene.frame import passes

SOURCE_SLACK = 0.5      # LSB: a source value converted to 8 bits before the blend (llvmpipe)
ROUNDING_EPS = 1e-7     # LSB: float64 error of the products below, kept outside the floor / ceiling
WRITTEN = 2             # raster's every-fragment trace: the fragment was written


@njit(cache=True)
def blend_box(d_lo, d_hi, cs_lo, cs_hi, as_lo, as_hi, out_lo, out_hi):
    """The least and greatest SRC_ALPHA, ONE_MINUS_SRC_ALPHA blend (module doc) over the box
    d in [d_lo, d_hi] (RGBA), c_s in [cs_lo, cs_hi] (RGB), a_s in [as_lo, as_hi], all in
    [0, 1]; writes out_lo, out_hi (RGBA), exact (no rounding)."""
    for c in range(3):
        lo0 = cs_lo[c] * as_lo + d_lo[c] * (1.0 - as_lo)
        lo1 = cs_lo[c] * as_hi + d_lo[c] * (1.0 - as_hi)
        hi0 = cs_hi[c] * as_lo + d_hi[c] * (1.0 - as_lo)
        hi1 = cs_hi[c] * as_hi + d_hi[c] * (1.0 - as_hi)
        out_lo[c] = min(lo0, lo1)
        out_hi[c] = max(hi0, hi1)
    a = min(max(0.5 * d_lo[3], as_lo), as_hi)          # the vertex of a^2 + d (1 - a), clamped
    out_lo[3] = a * a + d_lo[3] * (1.0 - a)
    out_hi[3] = max(as_lo * as_lo + d_hi[3] * (1.0 - as_lo), as_hi * as_hi + d_hi[3] * (1.0 - as_hi))


@njit(cache=True)
def _fold(pix, cs_lo, cs_hi, as_lo, as_hi, lo, hi):
    """Blend the fragments (in order; pix: each one's pixel, a row of lo / hi) into the pixels'
    intervals lo, hi ((P, 4) float64, 0-255), rounding each layer outwards to UNORM8."""
    d_lo, d_hi = np.empty(4), np.empty(4)
    c_lo, c_hi = np.empty(3), np.empty(3)
    o_lo, o_hi = np.empty(4), np.empty(4)
    slack = SOURCE_SLACK / 255.0
    for j in range(pix.shape[0]):
        p = pix[j]
        for c in range(4):
            d_lo[c], d_hi[c] = lo[p, c] / 255.0, hi[p, c] / 255.0
        for c in range(3):
            c_lo[c] = min(max(cs_lo[j, c] - slack, 0.0), 1.0)
            c_hi[c] = min(max(cs_hi[j, c] + slack, 0.0), 1.0)
        a_lo = min(max(as_lo[j] - slack, 0.0), 1.0)
        a_hi = min(max(as_hi[j] + slack, 0.0), 1.0)
        blend_box(d_lo, d_hi, c_lo, c_hi, a_lo, a_hi, o_lo, o_hi)
        for c in range(4):
            lo[p, c] = min(max(np.floor(o_lo[c] * 255.0 - ROUNDING_EPS), 0.0), 255.0)
            hi[p, c] = min(max(np.ceil(o_hi[c] * 255.0 + ROUNDING_EPS), 0.0), 255.0)


def fold(start: np.ndarray, pix, cs_lo, cs_hi, as_lo, as_hi):
    """The intervals (lo, hi) of pixels starting at `start` ((P, 4), 0-255) after the fragments
    (pix (m,), cs_lo / cs_hi (m, 3), as_lo / as_hi (m,), sources in [0, 1]) in order."""
    lo = np.array(start, np.float64).reshape(-1, 4).copy()
    hi = lo.copy()
    _fold(np.ascontiguousarray(pix, np.int64), np.ascontiguousarray(cs_lo, np.float64),
          np.ascontiguousarray(cs_hi, np.float64), np.ascontiguousarray(as_lo, np.float64),
          np.ascontiguousarray(as_hi, np.float64), lo, hi)
    return lo, hi


def _fragments(scene, g, obj, shot, coverage=None, clip_offset=None):
    """Every fragment of one animated object's draws (drawn alone: a fragment's values do not
    depend on what lies below it), in blending order: (draw index, triangle, pixel row of the
    (n * n) window, result, colour) arrays."""
    fb = gl.Framebuffer(shot.size, shot.size, colors=[gl.RGBA8], depth=None)
    records = passes.animated_pass(scene, fb, g, *shot[:3], (obj,), trace=TRACE_EVERY,
                                   coverage_offset=coverage, clip_offset=clip_offset)
    n = shot.size
    parts = [(np.full(len(r["x"]), k, np.int64), r["triangle"], r["y"] * n + r["x"], r["result"], r["color"])
             for k, (_, r) in enumerate(records)]
    if not parts:
        return (np.zeros(0, np.int64),) * 4 + (np.zeros((0, 4), np.float32),)
    return tuple(np.concatenate([p[i] for p in parts]) for i in range(5))


def _keys(draw, tri, pix):
    return (draw << 56) | (tri << 24) | pix


def unoccluding(g):
    """A copy of G-buffer g whose positions all have w = 0: the animated objects' occlusion test
    (animated.glsl's occluded: p.w > 0 and ...) then never discards, and nothing else of their
    shaders reads the G-buffer."""
    out = passes.GBuffer(g.size)
    for name, array in g.arrays().items():
        target = out.depth if name == "depth" else getattr(out, name).storage
        target[...] = array
    out.position.storage[..., 3] = 0.0
    return out


RENDERS = 5     # object_layers' renders besides one per sample point (refrender.port.compare.stage_work)


def object_layers(scene, g, obj, shot, radius: int, delta: float, clip_offsets=(), advance=None):
    """One animated object's layers (module doc), in blending order: (pixel row of the (n * n)
    window, source colour low (m, 3), high (m, 3), source alpha low (m,), high (m,)), sources in
    [0, 1], each fragment that may blend with a_s > 0 once. From G-buffer g; radius: the profile's
    texel_radius; delta: the snapping distance; clip_offsets: the sample points' geometry shifts
    (passes.clip_shift), where the occlusion test is taken too."""
    from refrender.port.footprint import FootprintScene

    advance = advance or (lambda note="": None)
    open_g = unoccluding(g)
    renders = {}
    for name, colour_high, alpha_high in (("c_lo", False, True), ("c_hi", True, True), ("a_lo", False, False)):
        renders[name] = _fragments(FootprintScene(scene, radius, colour_high, alpha_high), open_g, obj, shot, delta)
        advance(obj)
    draw, tri, pix, _, _ = renders["c_hi"]
    for other in ("c_lo", "a_lo"):      # the same geometry: the same fragments in the same order
        if not all(np.array_equal(a, b) for a, b in zip(renders[other][:3], (draw, tri, pix))):
            raise RuntimeError("object_layers: the stand-in renders' fragments differ")
    keys = _keys(draw, tri, pix)
    s_draw, s_tri, s_pix, _, _ = _fragments(scene, g, obj, shot, -delta)
    covered = np.isin(keys, _keys(s_draw, s_tri, s_pix))            # by the shrunk triangles
    advance(obj)
    # The occlusion test, at the centre (grown triangles) and at each sample point: a fragment the
    # alpha-high stand-in writes at one of them may be there; one it discards at one may not.
    high = FootprintScene(scene, radius, True, True)
    seen = np.zeros(len(keys), bool)
    kept = covered.copy()
    for offset in (None, *clip_offsets):
        o_draw, o_tri, o_pix, o_result, _ = _fragments(high, g, obj, shot, delta if offset is None else None, offset)
        o_keys = _keys(o_draw, o_tri, o_pix)
        written = o_result == WRITTEN
        seen |= np.isin(keys, o_keys[written])
        kept &= ~np.isin(keys, o_keys[~written])
        if offset is None:
            kept &= np.isin(keys, o_keys[written])
        advance(obj)
    lit = np.flatnonzero((renders["c_hi"][3] == WRITTEN) & seen)    # may have a_s > 0
    c_lo, c_hi, a_lo = renders["c_lo"][4], renders["c_hi"][4], renders["a_lo"][4]
    as_lo = np.where(kept & (renders["a_lo"][3] == WRITTEN), a_lo[:, 3], 0.0)
    return pix[lit], c_lo[lit, :3], c_hi[lit, :3], as_lo[lit], c_hi[lit, 3]


def blend_bounds(scene, g, stage, shot, radius: int, delta: float, clip_offsets=(), advance=None, layers=None):
    """(lo, hi): (n, n, 4) float64 (0-255, the layout's orientation, row 0 = top), the range
    of every value a conformant GPU may blend at each pixel of an animated stage (module doc),
    from G-buffer g (object_layers' arguments). layers: {object: object_layers(...)}, filled
    with the objects it lacks, to share them between stages."""
    layers = {} if layers is None else layers
    n = shot.size
    mine = [obj for obj in passes.ANIMATED_OBJECTS if obj in stage.objects]   # in drawing order
    for obj in mine:
        if obj not in layers:
            layers[obj] = object_layers(scene, g, obj, shot, radius, delta, clip_offsets, advance)
    pix, c_lo, c_hi, as_lo, as_hi = (np.concatenate([layers[obj][i] for obj in mine]) for i in range(5))
    order = np.argsort(pix, kind="stable")                  # per pixel, in blending order
    fb, _ = passes.final_pass(scene, g, *shot, stage.terms)
    start = fb.color[0].reshape(-1, 4)                      # row = window y * n + x
    lo, hi = fold(start, pix[order], c_lo[order], c_hi[order], as_lo[order], as_hi[order])
    lo, hi = lo.reshape(n, n, 4)[::-1], hi.reshape(n, n, 4)[::-1]
    return np.ascontiguousarray(lo), np.ascontiguousarray(hi)
