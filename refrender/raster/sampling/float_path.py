"""The float path of LINEAR and NEAREST (GL 4.3 §8.14.2 eq. 8.8-8.10): float formats, and UNORM8
with CLAMP_TO_BORDER or MIRRORED_REPEAT, or NEAREST. Exact float32 weights, nested lerps
a + alpha * (b - a) in s, then t, then r, unfused (docs/semantics.md, Textures and sampling).
Not inlined into shaders: the fixed-point path is the common one."""

import numpy as np
from numba import njit

from refrender.raster.constants import CLAMP_TO_BORDER
from refrender.raster.sampling.handle import FILTER_LINEAR, view
from refrender.raster.sampling.rules import F05, floor_int, sanitize, wrap, wrap_pair

F0 = np.float32(0.0)
F1 = np.float32(1.0)


@njit(cache=True, forceinline=True)
def texel(storage, k, j, i, scale):
    """Texel (i, j) of layer k as float32 RGBA (indices already in range), UNORM8 as c * (1/255).

    One-channel formats read as (r, 0, 0, 1) (table 15.1's RED base format).
    """
    if storage.shape[3] == 1:
        return np.float32(storage[k, j, i, 0]) * scale, F0, F0, F1
    return (
        np.float32(storage[k, j, i, 0]) * scale,
        np.float32(storage[k, j, i, 1]) * scale,
        np.float32(storage[k, j, i, 2]) * scale,
        np.float32(storage[k, j, i, 3]) * scale,
    )


@njit(cache=True, forceinline=True)
def texel_or_border(storage, k, j, i, scale, border):
    """texel, or the border colour where CLAMP_TO_BORDER gave index -1 or size (§8.14.2)."""
    if i < 0 or j < 0 or k < 0 or i >= storage.shape[2] or j >= storage.shape[1] or k >= storage.shape[0]:
        return border
    return texel(storage, k, j, i, scale)


@njit(cache=True, forceinline=True)
def lerp4(a, b, w):
    """a + w*(b - a) per component (float32): exact when a == b, like llvmpipe's lp_build_lerp."""
    return (
        a[0] + w * (b[0] - a[0]),
        a[1] + w * (b[1] - a[1]),
        a[2] + w * (b[2] - a[2]),
        a[3] + w * (b[3] - a[3]),
    )


@njit(cache=True)
def sample_2d(h, k, s, t):
    """NEAREST or float-path LINEAR lookup in layer k (a 2D texture's only layer or one cube face).
    Not inlined: the fixed-point path, inlined into the shader, is the common one."""
    storage, scale, border, wrap_s, wrap_t = view(h), h.scale, h.border, h.wrap_s, h.wrap_t
    width = storage.shape[2]
    height = storage.shape[1]
    u = sanitize(s * np.float32(width))
    v = sanitize(t * np.float32(height))
    if h.filter != FILTER_LINEAR:
        i = wrap(floor_int(u), width, wrap_s)
        j = wrap(floor_int(v), height, wrap_t)
        return texel_or_border(storage, k, j, i, scale, border)
    x = u - F05
    y = v - F05
    ix = floor_int(x)
    iy = floor_int(y)
    alpha = x - np.float32(ix)
    beta = y - np.float32(iy)
    i0, i1 = wrap_pair(ix, width, wrap_s)
    j0, j1 = wrap_pair(iy, height, wrap_t)
    if wrap_s == CLAMP_TO_BORDER or wrap_t == CLAMP_TO_BORDER:
        t00 = texel_or_border(storage, k, j0, i0, scale, border)
        t10 = texel_or_border(storage, k, j0, i1, scale, border)
        t01 = texel_or_border(storage, k, j1, i0, scale, border)
        t11 = texel_or_border(storage, k, j1, i1, scale, border)
    else:  # every index is inside the image: no checks on the common path
        t00 = texel(storage, k, j0, i0, scale)
        t10 = texel(storage, k, j0, i1, scale)
        t01 = texel(storage, k, j1, i0, scale)
        t11 = texel(storage, k, j1, i1, scale)
    return lerp4(lerp4(t00, t10, alpha), lerp4(t01, t11, alpha), beta)


@njit(cache=True)
def sample_3d(h, s, t, r):
    """NEAREST or float-path trilinear LINEAR lookup (eq. 8.10) in a 3D texture (not inlined)."""
    storage, scale, border = view(h), h.scale, h.border
    wrap_s, wrap_t, wrap_r = h.wrap_s, h.wrap_t, h.wrap_r
    width = storage.shape[2]
    height = storage.shape[1]
    depth = storage.shape[0]
    u = sanitize(s * np.float32(width))
    v = sanitize(t * np.float32(height))
    w = sanitize(r * np.float32(depth))
    if h.filter != FILTER_LINEAR:
        i = wrap(floor_int(u), width, wrap_s)
        j = wrap(floor_int(v), height, wrap_t)
        k = wrap(floor_int(w), depth, wrap_r)
        return texel_or_border(storage, k, j, i, scale, border)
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
        t000 = texel_or_border(storage, k0, j0, i0, scale, border)
        t100 = texel_or_border(storage, k0, j0, i1, scale, border)
        t010 = texel_or_border(storage, k0, j1, i0, scale, border)
        t110 = texel_or_border(storage, k0, j1, i1, scale, border)
        t001 = texel_or_border(storage, k1, j0, i0, scale, border)
        t101 = texel_or_border(storage, k1, j0, i1, scale, border)
        t011 = texel_or_border(storage, k1, j1, i0, scale, border)
        t111 = texel_or_border(storage, k1, j1, i1, scale, border)
    else:
        t000 = texel(storage, k0, j0, i0, scale)
        t100 = texel(storage, k0, j0, i1, scale)
        t010 = texel(storage, k0, j1, i0, scale)
        t110 = texel(storage, k0, j1, i1, scale)
        t001 = texel(storage, k1, j0, i0, scale)
        t101 = texel(storage, k1, j0, i1, scale)
        t011 = texel(storage, k1, j1, i0, scale)
        t111 = texel(storage, k1, j1, i1, scale)
    slice0 = lerp4(lerp4(t000, t100, alpha), lerp4(t010, t110, alpha), beta)
    slice1 = lerp4(lerp4(t001, t101, alpha), lerp4(t011, t111, alpha), beta)
    return lerp4(slice0, slice1, gamma)
