"""The values a conformant GPU may legitimately produce where refrender's own value is not
the only one: refrender renders the stages again under the freedoms GL leaves
(docs/porting.md, "The envelope"), and each render is a candidate.

- Sample points. Two snapped copies of a vertex (the port's grid, 2^-GL_SUBPIXEL_BITS, and
  refrender's, 2^-8) differ by at most s = 2^-(b+1) + 2^-9 per axis, delta = s sqrt 2 in
  all, so a port's value at a pixel centre is refrender's surface at a point within delta of
  it. sample_points covers that disc with a grid (passes.clip_shift moves the geometry).
- Coverage. Every triangle grown and shrunk by delta (raster.State.coverage_offset): a
  centre within delta of an edge may be covered or not (dEQP's COVERAGE_PARTIAL).
- Depth ties: the sand and the rocks drawn alone, where their depths are within reach.
- Texture footprints (refrender.port.footprint): the sand's uv box; the animated objects'
  textures replaced by their texels' minima and maxima.
- Blended layers (refrender.port.intervals): each animated stage's fragments blended as
  intervals, layer by layer, over those textures' ranges, the grown and shrunk coverage and
  the occlusion test at every sample point.
- The port's own G-buffer: the window stages rendered over it (when the run has all 24
  G-buffer stages), so each window stage is judged on its own pass.
- NEAREST cube-map texel selection: where the final pass's lookup falls within
  2^-uvw_bits texel of a texel border, the G-buffer shifted one texel towards it.

candidates(...) -> {stage name: [Candidate]}: a value passes when it lies within the
profile's tolerance of the range spanned by refrender's value and the candidates
(refrender.port.judge).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from refrender.port import footprint, intervals, layout
from refrender.port.run import reference_image, reference_stages
from refrender.raster.sampling import cube_face_st
from refrender.scene.frame import passes
from refrender.scene.shaders import final as SF


def snap_distance(profile, port_subpixel_bits=None) -> float:
    """How far (pixels) a vertex snapped to the port's grid may lie from refrender's snapped
    copy, along both axes together: sqrt 2 times the per-axis bound s (module doc)."""
    bits = profile.subpixel_bits if port_subpixel_bits is None else port_subpixel_bits
    return 2.0 ** 0.5 * (2.0 ** -(bits + 1) + 2.0 ** -(profile.reference_subpixel_bits + 1))


def sample_points(shift_px: float, snap_px: float, grid: int) -> list[tuple[float, float]]:
    """The sub-pixel displacements (pixels) refrender renders at: a square grid of spacing
    d = shift_px / grid over [-shift_px, shift_px]^2, less the origin and the points farther
    than snap_px + d / sqrt 2 from it. Every point of the disc of radius snap_px (where a port's
    sample point on a surface may be) then lies within d / sqrt 2 of one of them or of the
    origin: the nearest grid corner of the cell it lies in is at most that far from it."""
    d = shift_px / grid
    keep = snap_px + d * 0.5 ** 0.5 + 1e-12
    return [(i * d, j * d) for j in range(-grid, grid + 1) for i in range(-grid, grid + 1)
            if (i or j) and (i * i + j * j) ** 0.5 * d <= keep]


def farthest(profile, port_subpixel_bits=None) -> float:
    """The largest distance (pixels) of sample_points from the pixel centre."""
    shift = profile.snap_shift(port_subpixel_bits)
    return max(np.hypot(dx, dy) for dx, dy in sample_points(shift, snap_distance(profile, port_subpixel_bits),
                                                             profile.grid))


def reach(shift_px: float, grid: int) -> float:
    """How far (pixels) the port's sample point on a surface may lie from the nearest of
    refrender's sample points on that surface (sample_points): d / sqrt 2."""
    return shift_px / grid * 0.5 ** 0.5


def snap_offsets(shift_px: float, snap_px: float, grid: int, size: int) -> list[tuple[float, float]]:
    """Clip-space offsets (passes.clip_shift) that move the geometry by sample_points."""
    return [(2.0 * dx / size, 2.0 * dy / size) for dx, dy in sample_points(shift_px, snap_px, grid)]


@njit(cache=True)
def _texel_borders(u, size, width):
    """Per window pixel (row = window y): 4 flags, the NEAREST lookup of its view direction
    lies within `width` texel of the border towards s-1, s+1, t-1, t+1."""
    out = np.zeros((size, size, 4), np.bool_)
    n = np.float64(size)
    for y in range(size):
        for x in range(size):
            d = SF.compute_vector(u, np.float32(x + 0.5), np.float32(y + 0.5))
            face, s, t = cube_face_st(d[0], d[1], d[2])
            fs = s * n - np.floor(s * n)
            ft = t * n - np.floor(t * n)
            out[y, x, 0] = fs < width
            out[y, x, 1] = fs > 1.0 - width
            out[y, x, 2] = ft < width
            out[y, x, 3] = ft > 1.0 - width
    return out


def texel_borders(scene, shot, width: float) -> np.ndarray:
    """(size, size, 4) bool in the layout's orientation (row 0 = top): see _texel_borders."""
    frame, yaw, pitch, size = shot
    u = passes.final_uniforms(scene, frame, yaw, pitch, size, SF.ALL_TERMS)
    return np.ascontiguousarray(_texel_borders(u, size, np.float64(width))[::-1])


def shifted_gbuffer(g: passes.GBuffer, axis: int, step: int) -> passes.GBuffer:
    """A copy of g whose texel (s, t) holds g's texel one step along `axis` (2: s, 1: t),
    clamped at the face's border, as if NEAREST had picked the neighbour."""
    out = passes.GBuffer(g.size)
    for name, array in g.arrays().items():
        src = np.take(array, np.clip(np.arange(g.size) + step, 0, g.size - 1), axis=axis)
        target = out.depth if name == "depth" else getattr(out, name).storage
        target[...] = src
    return out


@dataclass(frozen=True)
class Candidate:
    """One more value a conformant GPU may produce at some values of a stage.

    values: a render of the stage (the layout's orientation), or the low end of an interval;
    high: the interval's high end (None: values is one render); admit: (n, n) bool, where it
    counts (None: everywhere); widen: the range around it grows by reach times its local
    slope (judge.local_slope), for a render of the same surfaces at other sample points;
    why: a word for the figures (shift, coverage, port-gbuffer, texel-border, footprint,
    blend-interval)."""
    values: np.ndarray
    why: str
    admit: np.ndarray | None = None
    widen: bool = True
    high: np.ndarray | None = None


def gbuffer_from_run(arrays: dict, size: int):
    """A passes.GBuffer holding a run's G-buffer stages (None unless all 24 are there)."""
    names = {(s.face, s.attachment): s.name for s in layout.stages() if s.is_face}
    if any(n not in arrays for n in names.values()):
        return None
    g = passes.GBuffer(size)
    for (face, attachment), name in names.items():
        target = g.depth if attachment == "depth" else getattr(g, attachment).storage
        target[face] = arrays[name]
    return g


TIE_OBJECTS = (("sea", "sand"), ("sea", "rocks"))


def _depth_ties(scene, size, faces, out, advance):
    """Where the sand and a rock lie at nearly the same depth (where a rock meets the sand),
    the depth test may pick either (GL 4.3 section 13.6.1: depth is interpolated from the
    port's snapped vertices, in its own precision): at the texels where the two surfaces'
    depths differ by less than the depth range the sample-point renders span there (plus the
    depth24 tolerance), each surface drawn alone is a candidate."""
    alone = [passes.gbuffer_pass(scene, size, objects=objects)[0].arrays() for objects in TIE_OBJECTS]
    advance("static pass")
    ref = scene.gbuffer(size).depth.astype(np.int64)
    depth_spread = {}
    for stage in faces:
        if stage.attachment == "depth":
            vals = [c.values.astype(np.int64) for c in out[stage.name] if c.why in ("shift", "coverage")]
            depth_spread[stage.face] = np.max([np.abs(v - ref[stage.face]) for v in vals], axis=0) if vals else 0
    for stage in faces:
        spread = depth_spread.get(stage.face)
        if spread is None:
            spread = np.zeros_like(ref[stage.face])
        d0, d1 = (a["depth"][stage.face].astype(np.int64) for a in alone)
        both = (alone[0]["position"][stage.face][..., 3] > 0) & (alone[1]["position"][stage.face][..., 3] > 0)
        tie = both & (np.abs(d0 - d1) <= spread + 2 * TIE_UNITS)
        for a in alone:
            out[stage.name].append(Candidate(np.ascontiguousarray(a[stage.attachment][stage.face]), "depth-tie",
                                             tie, widen=True))


TIE_UNITS = 4   # DEPTH24 units: the gpu profile's depth24 bound, for each surface


def candidates(scene, shot, select, profile, port_subpixel_bits=None, advance=None,
               port_arrays=None) -> dict:
    """The candidate values of every selected stage (module doc); {} without the raster rule.
    port_arrays: the run's stages; with all its G-buffer stages, the window stages are also
    rendered by refrender over the port's own G-buffer (its texel-border shifts too)."""
    if not profile.raster:
        return {}
    size = shot.size
    out = {s.name: [] for s in select}
    shift = profile.snap_shift(port_subpixel_bits)
    snap = snap_distance(profile, port_subpixel_bits)
    faces = [s for s in select if s.is_face]
    images = [s for s in select if not s.is_face]
    port_g = gbuffer_from_run(port_arrays or {}, size) if images else None

    advance = advance or (lambda note="": None)

    def add(arrays, why):
        for name, array in arrays.items():
            out[name].append(Candidate(array, why))

    positions = [scene.gbuffer(size).position.storage]     # per sample point: (6, n, n, 4)

    def add_faces(g, why):
        arrays = g.arrays()
        positions.append(arrays["position"])
        for stage in faces:
            out[stage.name].append(Candidate(np.ascontiguousarray(arrays[stage.attachment][stage.face]), why))

    displaced = ([("shift", {"clip_offset": offset}) for offset in snap_offsets(shift, snap, profile.grid, size)]
                 + [("coverage", {"coverage_offset": grow}) for grow in (snap, -snap)])
    for why, how in displaced:
        if faces:
            add_faces(passes.gbuffer_pass(scene, size, **how)[0], why)
            advance("static pass")
        if images:
            g = passes.gbuffer_pass(scene, size, **how)[0] if port_g is None else port_g
            add(reference_stages(scene, shot, images, g=g, advance=advance, **how), why)
    if faces:
        _depth_ties(scene, size, faces, out, advance)
    colours = [s for s in faces if s.attachment == "color"]
    if colours:
        stacked = np.stack(positions)                      # (S, 6, n, n, 4)
        on_sand = footprint.sand_mask(scene, stacked)
        for stage in colours:
            lo, hi, admit = footprint.sand_colour_bounds(scene, stacked[:, stage.face], on_sand[:, stage.face])
            out[stage.name].append(Candidate(lo, "footprint", admit, widen=False, high=hi))
    if not images:
        return out
    if port_g is not None:
        add(reference_stages(scene, shot, images, g=port_g, advance=advance), "port-gbuffer")
    g = scene.gbuffer(size) if port_g is None else port_g
    animated = [s for s in images if s.objects]
    if animated and profile.texel_radius:
        for colour_high in (False, True):
            for alpha_high in (False, True):
                stand_in = footprint.FootprintScene(scene, profile.texel_radius, colour_high, alpha_high)
                for stage in animated:
                    out[stage.name].append(Candidate(
                        reference_image(stand_in, g, stage, shot), "footprint"))
                    advance(stage.name)
        layers = {}                 # per object, shared by the stages that draw it
        for stage in animated:      # the stacked layers, each with its own values (refrender.port.intervals)
            lo, hi = intervals.blend_bounds(scene, g, stage, shot, profile.texel_radius, snap,
                                            snap_offsets(shift, snap, profile.grid, size), advance, layers)
            out[stage.name].append(Candidate(lo, "blend-interval", widen=False, high=hi))
    borders = texel_borders(scene, shot, 2.0 ** -profile.uvw_bits)
    for k, (axis, step) in enumerate(((2, -1), (2, 1), (1, -1), (1, 1))):
        shifted = shifted_gbuffer(g, axis, step)
        for name, array in reference_stages(scene, shot, images, g=shifted,
                                            advance=advance).items():
            out[name].append(Candidate(array, "texel-border", borders[..., k], widen=False))
    return out
