"""The scalar forms of the shader-facing lookups (one fragment at a time) and texelFetch
(GL 4.3 §8.14-8.15, §11.1.3.2, §11.1.3.5 for incomplete textures)."""

import numpy as np
from numba import njit
from numba.extending import overload

from refrender.raster.constants import CLAMP_TO_EDGE
from refrender.raster.engine.format_key import compare_of
from refrender.raster.sampling.fixed_path import fixed_2d, fixed_3d
from refrender.raster.sampling.float_path import sample_2d, sample_2d_compare, sample_3d, texel
from refrender.raster.sampling.handle import FILTER_INCOMPLETE, view
from refrender.raster.sampling.rules import cube_face_st, floor_int, layer_index, sanitize, wrap

F0 = np.float32(0.0)
F1 = np.float32(1.0)


@njit(cache=True, forceinline=True)
def texture_2d_scalar(h, s, t):
    """texture(sampler2D, vec2(s, t)) for one fragment: incomplete (0, 0, 0, 1), the fixed-point
    path where the handle says so, else the float path."""
    if h.filter == FILTER_INCOMPLETE:
        return F0, F0, F0, F1
    if h.fixed:
        return fixed_2d(h, 0, np.float32(s), np.float32(t))
    return sample_2d(h, 0, np.float32(s), np.float32(t))


@njit(cache=True, forceinline=True)
def texture_3d_scalar(h, s, t, r):
    """texture(sampler3D, vec3(s, t, r)) for one fragment."""
    if h.filter == FILTER_INCOMPLETE:
        return F0, F0, F0, F1
    if h.fixed:
        return fixed_3d(h, np.float32(s), np.float32(t), np.float32(r))
    return sample_3d(h, np.float32(s), np.float32(t), np.float32(r))


@njit(cache=True, forceinline=True)
def texture_cube_scalar(h, x, y, z):
    """texture(samplerCube, vec3(x, y, z)) for one fragment: the face of table 8.18, then a 2D
    lookup in that face alone (non-seamless, §8.13.1)."""
    if h.filter == FILTER_INCOMPLETE:
        return F0, F0, F0, F1
    face, s, t = cube_face_st(np.float32(x), np.float32(y), np.float32(z))
    if h.fixed:
        return fixed_2d(h, face, s, t)
    return sample_2d(h, face, s, t)


def _shadow(fmt, h, k, s, t, ref):
    """sample_2d_compare where the handle's key has a compare func, else the depth itself (a
    shadow sampler on a texture whose TEXTURE_COMPARE_MODE is NONE: undefined in GL 4.3
    §11.1.3.5; refrender returns d, the red component); chosen at compile time."""
    raise NotImplementedError("jitted code only")


@overload(_shadow, jit_options={"forceinline": True})
def _shadow_of_key(fmt, h, k, s, t, ref):
    if compare_of(fmt):
        return lambda fmt, h, k, s, t, ref: sample_2d_compare(h, k, s, t, ref)
    return lambda fmt, h, k, s, t, ref: sample_2d(h, k, s, t)[0]


@njit(cache=True, forceinline=True)
def texture_2d_shadow_scalar(h, s, t, ref):
    """texture(sampler2DShadow, vec3(s, t, ref)) for one fragment (§8.23.1): a float32, the
    comparison's result (NEAREST 0 or 1, LINEAR the filtered results); 0 for an incomplete
    texture (the red component of (0, 0, 0, 1), §11.1.3.5)."""
    if h.filter == FILTER_INCOMPLETE:
        return F0
    return _shadow(h.format, h, 0, np.float32(s), np.float32(t), np.float32(ref))


@njit(cache=True, forceinline=True)
def texture_2d_array_scalar(h, s, t, r):
    """texture(sampler2DArray, vec3(s, t, r)) for one fragment: layer rules.layer_index(r), then
    the 2D lookup in that layer alone (the fixed-point path where the handle says so)."""
    if h.filter == FILTER_INCOMPLETE:
        return F0, F0, F0, F1
    k = layer_index(np.float32(r), h.layers)
    if h.fixed:
        return fixed_2d(h, k, np.float32(s), np.float32(t))
    return sample_2d(h, k, np.float32(s), np.float32(t))


@njit(cache=True, forceinline=True)
def fetch(h, k, j, i):
    """texelFetch shared by 2D and 3D (§11.1.3.2).

    Incomplete: (0, 0, 0, 1) (§11.1.3.5). Out of range (undefined in GL 4.3): the format's
    zero texel, (0, 0, 0, 0) for RGBA and (0, 0, 0, 1) for RED and RG formats, as llvmpipe.
    """
    if h.filter == FILTER_INCOMPLETE:
        return F0, F0, F0, F1
    storage = view(h)
    if i < 0 or j < 0 or k < 0 or i >= storage.shape[2] or j >= storage.shape[1] or k >= storage.shape[0]:
        if storage.shape[3] < 4:
            return F0, F0, F0, F1
        return F0, F0, F0, F0
    return texel(h.format, storage, k, j, i, h.scale)


@njit(cache=True)
def texel_fetch_2d(h, i, j):
    """texelFetch(sampler2D, ivec2(i, j), 0) (§11.1.3.2): no filtering, no wrapping."""
    return fetch(h, 0, j, i)


@njit(cache=True)
def texel_fetch_3d(h, i, j, k):
    """texelFetch(sampler3D, ivec3(i, j, k), 0) (§11.1.3.2)."""
    return fetch(h, k, j, i)


@njit(cache=True)
def texel_fetch_2d_array(h, i, j, layer):
    """texelFetch(sampler2DArray, ivec3(i, j, layer), 0) (§11.1.3.2): the layer as given, not
    clamped; out of range like i and j (the zero texel)."""
    return fetch(h, layer, j, i)


@njit(cache=True)
def nearest_cube_texel(x, y, z, size):
    """(face, i, j): the texel a NEAREST, CLAMP_TO_EDGE lookup of a size x size cube map reads in
    direction (x, y, z) (table 8.18, eq. 8.7, table 8.19), i along s and j along t; the same
    operations as texture_cube's."""
    face, s, t = cube_face_st(np.float32(x), np.float32(y), np.float32(z))
    i = wrap(floor_int(sanitize(s * np.float32(size))), size, CLAMP_TO_EDGE)
    j = wrap(floor_int(sanitize(t * np.float32(size))), size, CLAMP_TO_EDGE)
    return face, i, j
