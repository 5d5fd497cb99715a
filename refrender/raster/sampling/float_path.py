"""The float path of LINEAR and NEAREST (GL 4.3 §8.14.2 eq. 8.8-8.10): float formats, sRGB8
(decoded per texel, then filtered in float), and UNORM8 with CLAMP_TO_BORDER or MIRRORED_REPEAT,
or NEAREST. Exact float32 weights, nested lerps
a + alpha * (b - a) in s, then t, then r, unfused (docs/semantics.md, Textures and sampling).
Not inlined into shaders: the fixed-point path is the common one."""

import numpy as np
from numba import njit
from numba.extending import overload

from refrender.raster import formats
from refrender.raster.engine.approx import fma32
from refrender.raster.engine.format_key import compare_of, key_of
from refrender.raster.formats import SRGB8_TO_LINEAR

from refrender.raster import constants as C
from refrender.raster.constants import CLAMP_TO_BORDER
from refrender.raster.sampling.handle import FILTER_LINEAR, view
from refrender.raster.sampling.rules import F05, floor_int, linear_axis, nearest_index, sanitize, wrap_pair

F0 = np.float32(0.0)
F1 = np.float32(1.0)


def texel(fmt, storage, k, j, i, scale):
    """Texel (i, j) of layer k as float32 RGBA (indices already in range), converted by the format
    whose key `fmt` is (the handle's format field: chosen at compile time, engine/format_key.py):

    - UNORM8 (RGBA8, RG8, R8): c * scale, scale = 1/255 (eq. 2.1 as llvmpipe computes it);
      float formats (RGBA32F, R32F): c * 1, the stored value;
    - the base format's missing components (the texture base-format conversion of §8.21 /
      table 15.1): RED (r, 0, 0, 1), RG (r, g, 0, 1);
    - SRGB8_ALPHA8: R, G, B through formats.SRGB8_TO_LINEAR (§8.24, llvmpipe's approximation),
      alpha c * scale; decoded here, before any filtering (§8.24: conversion applies to each texel
      before filtering; llvmpipe does the same).
    """
    raise NotImplementedError("jitted code only")


def _texel_rgba(fmt, storage, k, j, i, scale):
    return (
        np.float32(storage[k, j, i, 0]) * scale,
        np.float32(storage[k, j, i, 1]) * scale,
        np.float32(storage[k, j, i, 2]) * scale,
        np.float32(storage[k, j, i, 3]) * scale,
    )


def _texel_rg(fmt, storage, k, j, i, scale):
    return np.float32(storage[k, j, i, 0]) * scale, np.float32(storage[k, j, i, 1]) * scale, F0, F1


def _texel_red(fmt, storage, k, j, i, scale):
    return np.float32(storage[k, j, i, 0]) * scale, F0, F0, F1


def _texel_srgb(fmt, storage, k, j, i, scale):
    return (
        SRGB8_TO_LINEAR[storage[k, j, i, 0]],
        SRGB8_TO_LINEAR[storage[k, j, i, 1]],
        SRGB8_TO_LINEAR[storage[k, j, i, 2]],
        np.float32(storage[k, j, i, 3]) * scale,
    )


@overload(texel, jit_options={"forceinline": True})
def _texel_of_format(fmt, storage, k, j, i, scale):
    f = formats.by_enum(key_of(fmt))
    if f.kind == "srgb":
        return _texel_srgb
    return {1: _texel_red, 2: _texel_rg, 4: _texel_rgba}[f.channels]


@njit(cache=True, forceinline=True)
def texel_or_border(fmt, storage, k, j, i, scale, border):
    """texel, or the border colour where CLAMP_TO_BORDER gave index -1 or size (§8.14.2)."""
    if i < 0 or j < 0 or k < 0 or i >= storage.shape[2] or j >= storage.shape[1] or k >= storage.shape[0]:
        return border
    return texel(fmt, storage, k, j, i, scale)


@njit(cache=True, forceinline=True)
def lerp4(a, b, w):
    """a + w*(b - a) per component (float32): exact when a == b, like llvmpipe's lp_build_lerp."""
    return (
        a[0] + w * (b[0] - a[0]),
        a[1] + w * (b[1] - a[1]),
        a[2] + w * (b[2] - a[2]),
        a[3] + w * (b[3] - a[3]),
    )


def _fused_lerp4(fmt, a, b, w):
    return (
        fma32(w, b[0] - a[0], a[0]),
        fma32(w, b[1] - a[1], a[1]),
        fma32(w, b[2] - a[2], a[2]),
        fma32(w, b[3] - a[3], a[3]),
    )


def filter_lerp4(fmt, a, b, w):
    """The float path's lerp for the format whose key `fmt` is (compile time): lerp4, unfused, for
    the float and UNORM8 formats (what refrender has always done: their bytes stay as they are);
    fused, fma(w, b - a, a), for SRGB8_ALPHA8, llvmpipe's lp_build_lerp on an FMA CPU, since the
    decoded sRGB values land near the 8-bit rounding boundaries where the two differ (measured:
    unfused, 3 of 851 RGBA8 pixels one step off llvmpipe; fused, none)."""
    raise NotImplementedError("jitted code only")


@overload(filter_lerp4, jit_options={"forceinline": True})
def _filter_lerp4_of_format(fmt, a, b, w):
    if formats.by_enum(key_of(fmt)).kind == "srgb":
        return _fused_lerp4
    return lambda fmt, a, b, w: lerp4(a, b, w)


@njit(cache=True)
def sample_2d(h, k, s, t):
    """NEAREST or float-path LINEAR lookup in layer k (a 2D texture's only layer or one cube face).
    Not inlined: the fixed-point path, inlined into the shader, is the common one."""
    storage, fmt, scale, border, wrap_s, wrap_t = view(h), h.format, h.scale, h.border, h.wrap_s, h.wrap_t
    width = storage.shape[2]
    height = storage.shape[1]
    if h.filter != FILTER_LINEAR:
        i = nearest_index(s, width, wrap_s)
        j = nearest_index(t, height, wrap_t)
        return texel_or_border(fmt, storage, k, j, i, scale, border)
    u = sanitize(s * np.float32(width))
    v = sanitize(t * np.float32(height))
    x = u - F05
    y = v - F05
    ix = floor_int(x)
    iy = floor_int(y)
    alpha = x - np.float32(ix)
    beta = y - np.float32(iy)
    i0, i1 = wrap_pair(ix, width, wrap_s)
    j0, j1 = wrap_pair(iy, height, wrap_t)
    if wrap_s == CLAMP_TO_BORDER or wrap_t == CLAMP_TO_BORDER:
        t00 = texel_or_border(fmt, storage, k, j0, i0, scale, border)
        t10 = texel_or_border(fmt, storage, k, j0, i1, scale, border)
        t01 = texel_or_border(fmt, storage, k, j1, i0, scale, border)
        t11 = texel_or_border(fmt, storage, k, j1, i1, scale, border)
    else:  # every index is inside the image: no checks on the common path
        t00 = texel(fmt, storage, k, j0, i0, scale)
        t10 = texel(fmt, storage, k, j0, i1, scale)
        t01 = texel(fmt, storage, k, j1, i0, scale)
        t11 = texel(fmt, storage, k, j1, i1, scale)
    return filter_lerp4(fmt, filter_lerp4(fmt, t00, t10, alpha), filter_lerp4(fmt, t01, t11, alpha), beta)


@njit(cache=True)
def sample_3d(h, s, t, r):
    """NEAREST or float-path trilinear LINEAR lookup (eq. 8.10) in a 3D texture (not inlined)."""
    storage, fmt, scale, border = view(h), h.format, h.scale, h.border
    wrap_s, wrap_t, wrap_r = h.wrap_s, h.wrap_t, h.wrap_r
    width = storage.shape[2]
    height = storage.shape[1]
    depth = storage.shape[0]
    if h.filter != FILTER_LINEAR:
        i = nearest_index(s, width, wrap_s)
        j = nearest_index(t, height, wrap_t)
        k = nearest_index(r, depth, wrap_r)
        return texel_or_border(fmt, storage, k, j, i, scale, border)
    u = sanitize(s * np.float32(width))
    v = sanitize(t * np.float32(height))
    w = sanitize(r * np.float32(depth))
    x = u - F05
    y = v - F05
    z = w - F05
    ix = floor_int(x)
    iy = floor_int(y)
    iz = floor_int(z)
    alpha = x - np.float32(ix)
    beta = y - np.float32(iy)
    gamma = z - np.float32(iz)
    i0, i1 = wrap_pair(ix, width, wrap_s)
    j0, j1 = wrap_pair(iy, height, wrap_t)
    k0, k1 = wrap_pair(iz, depth, wrap_r)
    if wrap_s == CLAMP_TO_BORDER or wrap_t == CLAMP_TO_BORDER or wrap_r == CLAMP_TO_BORDER:
        t000 = texel_or_border(fmt, storage, k0, j0, i0, scale, border)
        t100 = texel_or_border(fmt, storage, k0, j0, i1, scale, border)
        t010 = texel_or_border(fmt, storage, k0, j1, i0, scale, border)
        t110 = texel_or_border(fmt, storage, k0, j1, i1, scale, border)
        t001 = texel_or_border(fmt, storage, k1, j0, i0, scale, border)
        t101 = texel_or_border(fmt, storage, k1, j0, i1, scale, border)
        t011 = texel_or_border(fmt, storage, k1, j1, i0, scale, border)
        t111 = texel_or_border(fmt, storage, k1, j1, i1, scale, border)
    else:
        t000 = texel(fmt, storage, k0, j0, i0, scale)
        t100 = texel(fmt, storage, k0, j0, i1, scale)
        t010 = texel(fmt, storage, k0, j1, i0, scale)
        t110 = texel(fmt, storage, k0, j1, i1, scale)
        t001 = texel(fmt, storage, k1, j0, i0, scale)
        t101 = texel(fmt, storage, k1, j0, i1, scale)
        t011 = texel(fmt, storage, k1, j1, i0, scale)
        t111 = texel(fmt, storage, k1, j1, i1, scale)
    slice0 = filter_lerp4(fmt, filter_lerp4(fmt, t000, t100, alpha), filter_lerp4(fmt, t010, t110, alpha), beta)
    slice1 = filter_lerp4(fmt, filter_lerp4(fmt, t001, t101, alpha), filter_lerp4(fmt, t011, t111, alpha), beta)
    return filter_lerp4(fmt, slice0, slice1, gamma)


# ---- depth texture comparison (§8.23.1): sampler2DShadow ----

def clamp_ref(fmt, ref):
    """D_ref as compared (§8.23.1): clamped to [0, 1] for a fixed-point depth format
    (DEPTH_COMPONENT24), NaN -> 0 (llvmpipe's lp_build_clamp_zero_one_nanzero in
    lp_build_sample_common); as given for DEPTH_COMPONENT32F."""
    raise NotImplementedError("jitted code only")


def _clamp_ref_unorm(fmt, ref):
    if ref > F0:
        return ref if ref < F1 else F1
    return F0


@overload(clamp_ref, jit_options={"forceinline": True})
def _clamp_ref_of_format(fmt, ref):
    if formats.by_enum(key_of(fmt)).dtype == np.float32:
        return lambda fmt, ref: ref
    return _clamp_ref_unorm


def compare_ref(fmt, ref, d):
    """D_ref FUNC D_t (§8.23.1 table 8.22) for the func in the key, chosen at compile time as
    llvmpipe compiles it into the shader variant (lp_build_sample_comparefunc): ordered
    comparisons (NaN gives false) except NOTEQUAL, which is unordered (NaN gives true)."""
    raise NotImplementedError("jitted code only")


_COMPARES = {
    C.NEVER: lambda fmt, ref, d: False,
    C.LESS: lambda fmt, ref, d: ref < d,
    C.EQUAL: lambda fmt, ref, d: ref == d,
    C.LEQUAL: lambda fmt, ref, d: ref <= d,
    C.GREATER: lambda fmt, ref, d: ref > d,
    C.NOTEQUAL: lambda fmt, ref, d: ref != d,
    C.GEQUAL: lambda fmt, ref, d: ref >= d,
    C.ALWAYS: lambda fmt, ref, d: True,
}


@overload(compare_ref, jit_options={"forceinline": True})
def _compare_ref_of_key(fmt, ref, d):
    return _COMPARES[compare_of(fmt)]


@njit(cache=True, forceinline=True)
def _tested(fmt, storage, k, j, i, scale, border, ref):
    """The comparison's result for texel (i, j) of layer k (or the border colour's red)."""
    return compare_ref(fmt, ref, texel_or_border(fmt, storage, k, j, i, scale, border)[0])


@njit(cache=True)
def sample_2d_compare(h, k, s, t, ref):
    """texture(sampler2DShadow, vec3(s, t, ref)) in layer k of a depth texture whose key has a
    compare func (§8.23.1): NEAREST returns the comparison of the texel NEAREST reads, 1.0 or
    0.0; LINEAR compares each of the four texels first and filters the 0/1 results as llvmpipe
    does (lp_build_sample_image_linear with lp_build_masklerp2d, lp_bld_sample_soa.c): with the
    weights a, b of rules.linear_axis, row0 = (a if t01 passes) + (1 - a if t00 passes), row1
    likewise, result = fma(b, row1 - row0, row0) (lp_build_lerp: a fused multiply-add)."""
    storage, fmt, scale, border = view(h), h.format, h.scale, h.border
    ref = clamp_ref(fmt, ref)
    width = storage.shape[2]
    height = storage.shape[1]
    if h.filter != FILTER_LINEAR:
        i = nearest_index(s, width, h.wrap_s)
        j = nearest_index(t, height, h.wrap_t)
        return F1 if _tested(fmt, storage, k, j, i, scale, border, ref) else F0
    i0, i1, a = linear_axis(s, width, h.wrap_s)
    j0, j1, b = linear_axis(t, height, h.wrap_t)
    na = F1 - a
    row0 = (a if _tested(fmt, storage, k, j0, i1, scale, border, ref) else F0) + \
        (na if _tested(fmt, storage, k, j0, i0, scale, border, ref) else F0)
    row1 = (a if _tested(fmt, storage, k, j1, i1, scale, border, ref) else F0) + \
        (na if _tested(fmt, storage, k, j1, i0, scale, border, ref) else F0)
    return fma32(b, row1 - row0, row0)
