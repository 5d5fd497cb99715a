"""The values a conformant GPU may legitimately produce where refrender's own value is not
the only one: refrender renders displaced by the rasterization freedoms GL leaves
(docs/porting.md, "The gpu profile").

- Vertex snapping. A GL implementation snaps window coordinates to 2^-b of a pixel
  (b = GL_SUBPIXEL_BITS); refrender, as llvmpipe, to 2^-8. Two snapped copies of a vertex
  differ by at most s = 2^-(b+1) + 2^-9 per axis, so an edge moves by at most
  s (|n_x| + |n_y|) <= 2 s max(|n_x|, |n_y|) along its normal n, and the value at a pixel
  centre by at most 2 s max(|dv/dx|, |dv/dy|). The four renders with all geometry moved by
  +-2s along x and along y (passes.clip_shift) therefore contain, per pixel, both sides of
  every edge that passes within the snapping distance of the centre, with their depth test
  (dEQP's verifyTriangleGroupRasterization: such a pixel may be covered or not) and the
  interpolated values over that range (verifyTriangleGroupInterpolation's value range).
- NEAREST cube-map texel selection. The final pass and the animated objects read the
  G-buffer with NEAREST; where the lookup falls within 2^-uvw_bits texel of a texel border,
  the neighbouring texel is as valid. Those pixels may take the value computed from the
  G-buffer shifted by one texel towards that border.

candidates(...) -> {stage name: [(array, admit mask or None)]}: a value passes when it lies
within the profile's tolerance of the range spanned by refrender's value and the admitted
candidates (refrender.port.judge).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from refrender.port.run import reference_stages
from refrender.raster.sampling import cube_face_st
from refrender.scene.frame import passes
from refrender.scene.shaders import final as SF


def reach(shift_px: float) -> float:
    """How far (pixels) the port's sample point on a surface may lie from the nearest of
    refrender's and the displaced renders' sample points on that surface: the port's own
    displacement (at most s sqrt 2 = shift / sqrt 2) plus the variant's (shift)."""
    return shift_px * (1.0 + 0.5 ** 0.5)


def snap_offsets(shift_px: float, size: int) -> list[tuple[float, float]]:
    """Clip-space offsets (passes.clip_shift) that move geometry by +-shift_px along x and y."""
    d = 2.0 * shift_px / size
    return [(d, 0.0), (-d, 0.0), (0.0, d), (0.0, -d)]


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


def texel_borders(scene, size, frame, yaw, pitch, width: float) -> np.ndarray:
    """(size, size, 4) bool in the layout's orientation (row 0 = top): see _texel_borders."""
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


def candidates(scene, size, frame, yaw, pitch, select, profile, port_subpixel_bits=None, advance=None) -> dict:
    """The candidate values of every selected stage (module doc); {} without the raster rule."""
    if not profile.raster:
        return {}
    out = {s.name: [] for s in select}
    shift = profile.snap_shift(port_subpixel_bits)
    for offset in snap_offsets(shift, size):
        for name, array in reference_stages(scene, size, frame, yaw, pitch, select, clip_offset=offset,
                                            advance=advance).items():
            out[name].append((array, None))
    images = [s for s in select if not s.is_face]
    if not images:
        return out
    borders = texel_borders(scene, size, frame, yaw, pitch, 2.0 ** -profile.uvw_bits)
    g = scene.gbuffer(size)
    for k, (axis, step) in enumerate(((2, -1), (2, 1), (1, -1), (1, 1))):
        shifted = shifted_gbuffer(g, axis, step)
        for name, array in reference_stages(scene, size, frame, yaw, pitch, images, g=shifted,
                                            advance=advance).items():
            out[name].append((array, borders[..., k]))
    return out
