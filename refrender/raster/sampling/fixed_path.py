"""The 8.8 fixed-point LINEAR path: UNORM8 textures (RGBA8, RG8, R8) whose wraps are REPEAT or CLAMP_TO_EDGE
(llvmpipe's AoS path, lp_bld_sample_aos.c), bit-identical to llvmpipe. Coordinates by
rules.fixed_coord, texels filtered by engine/fixed_filter.py's 16-bit vector lerps.
Inlined into the shaders that call texture_*: a call would cost a third of a lookup."""

from numba import njit

from refrender.raster.engine.fixed_filter import filter_texels
from refrender.raster.sampling.handle import fixed_word
from refrender.raster.sampling.rules import fixed_coord


# llvmpipe (lp_bld_sample_aos.c) filters 8-bit texels with 8-bit weights and returns an 8-bit
# result k, converted as k * (1/255). We reproduce it bit for bit so that RGBA8 bilinear and
# trilinear samples match the OpenGL twin exactly (exact float weights differ from it by up
# to 1.7 UNORM8 steps); see docs/semantics.md (Textures and sampling).


@njit(cache=True, forceinline=True)
def fixed_filter(h, offsets, weights):
    """filter_texels on the handle's storage: RGBA8 read as one 32-bit word a texel, RG8 as 16-bit
    words, R8 as bytes (handle.fixed_word, by the format key)."""
    return filter_texels(h.address, fixed_word(h.format), offsets, weights, h.scale)


@njit(cache=True, forceinline=True)
def fixed_2d(h, k, s, t):
    """Bilinear lookup in layer k by the 8.8 fixed-point path: lerp in s, then in t."""
    i0, i1, ws = fixed_coord(s, h.width, h.wrap_s)
    j0, j1, wt = fixed_coord(t, h.height, h.wrap_t)
    row0 = (k * h.height + j0) * h.width
    row1 = (k * h.height + j1) * h.width
    return fixed_filter(h, (row0 + i0, row0 + i1, row1 + i0, row1 + i1), (ws, wt))


@njit(cache=True, forceinline=True)
def fixed_3d(h, s, t, r):
    """Trilinear lookup by the 8.8 fixed-point path: lerp in s, then t, then r."""
    i0, i1, ws = fixed_coord(s, h.width, h.wrap_s)
    j0, j1, wt = fixed_coord(t, h.height, h.wrap_t)
    k0, k1, wr = fixed_coord(r, h.layers, h.wrap_r)
    row00 = (k0 * h.height + j0) * h.width
    row10 = (k0 * h.height + j1) * h.width
    row01 = (k1 * h.height + j0) * h.width
    row11 = (k1 * h.height + j1) * h.width
    offsets = (row00 + i0, row00 + i1, row10 + i0, row10 + i1, row01 + i0, row01 + i1, row11 + i0, row11 + i1)
    return fixed_filter(h, offsets, (ws, wt, wr))
