"""Texture sampling for shaders: the numba functions a shader calls (GL 4.3 §8.13-8.17, §11.1.3.2).

What a shader sees, mirroring GLSL:

    texture_2d(h, s, t)          texture(sampler2D, vec2(s, t))
    texture_3d(h, s, t, r)       texture(sampler3D, vec3(s, t, r))
    texture_cube(h, x, y, z)     texture(samplerCube, vec3(x, y, z))
    texel_fetch_2d(h, i, j)      texelFetch(sampler2D, ivec2(i, j), 0)
    texel_fetch_3d(h, i, j, k)   texelFetch(sampler3D, ivec3(i, j, k), 0)

each returning a 4-tuple of float32. `h` is `Texture.handle()`, a TextureHandle (below).
Called with f32x8 coordinates (a lanes shader, lanes.py) they return four f32x8, the same
bits lane by lane (lanes_sampling.py).

The rules followed (every choice is argued in docs/semantics.md (Textures and sampling)):
- unnormalised coordinates u = w_t * s, v = h_t * t, w = d_t * r (eq. 8.7, no offsets);
- NEAREST: texel (wrap(floor(u)), wrap(floor(v)), ...) (§8.14.2);
- LINEAR, float path (float formats; UNORM8 with CLAMP_TO_BORDER or MIRRORED_REPEAT):
  i0 = wrap(floor(u - 1/2)), i1 = wrap(floor(u - 1/2) + 1), alpha = frac(u - 1/2), filtered
  as nested lerps a + alpha*(b - a) in s, then t, then r: eq. 8.9 / 8.10 rearranged, as
  llvmpipe's float path does it (unfused here);
- LINEAR, fixed-point path (UNORM8 with only REPEAT / CLAMP_TO_EDGE): llvmpipe's 8.8
  fixed-point weights and 8-bit lerps (_fixed_coord, fixed_filter.py), bit-identical to llvmpipe;
- wrap() of table 8.19 for REPEAT, CLAMP_TO_EDGE, CLAMP_TO_BORDER, MIRRORED_REPEAT; an
  index outside the image (only CLAMP_TO_BORDER produces one) reads the border colour;
- cube maps: face by table 8.18 with ties to Z, then Y, then X, and s = s_c * (0.5/|m_a|) + 0.5
  (llvmpipe's rounding of (s_c/|m_a| + 1)/2); non-seamless (§8.13.1): each face is filtered
  alone with its wrap modes;
- an incomplete texture (a *_MIPMAP_* minification filter on our single-level textures,
  §8.17) samples (0, 0, 0, 1) (§11.1.3.5), texelFetch included;
- UNORM8 texels convert as c * (1/255) in float32 (eq. 2.1, written the llvmpipe way).

All arithmetic is float32; there is no allocation and no Python object on these paths.
"""

import math

import numpy as np
from typing import NamedTuple

from numba import njit, types
from numba.extending import overload

from refrender.raster.borrow import array_at
from refrender.raster.constants import CLAMP_TO_BORDER, CLAMP_TO_EDGE, MIRRORED_REPEAT, REPEAT, TEXTURE_2D, TEXTURE_3D
from refrender.raster.fixed_filter import filter_texels
from refrender.raster.lanes import f32x8



class _HandleFields(NamedTuple):
    address: int        # storage's data pointer
    layers: int         # storage.shape: (layers, height, width, channels)
    height: int
    width: int
    channels: int
    kind: object        # a zero of the storage dtype (np.uint8 or np.float32): types the view
    target: int
    filter: int         # FILTER_*
    fixed: int          # 1: LINEAR goes through the 8.8 fixed-point path, see _fixed_coord
    wrap_s: int         # GL enums
    wrap_t: int
    wrap_r: int
    border: tuple       # 4 float32, clamped to the format and as the format's components
    scale: object       # float32: 1/255 for UNORM8, 1 for float formats


class TextureHandle(_HandleFields):
    """What `Texture.handle()` returns and shaders receive: where the storage is, plus the sampling state.

    A plain (named) tuple of numbers on purpose. numba reference-counts every array it takes
    out of a tuple or a structure, with atomic operations that cost more than a bilinear
    lookup (measured: 37 ns a lookup through a StructRef handle in the draw's `textures`
    tuple, 18.5 ns through this one) and make threads sharing a handle stall each other. The
    samplers rebuild a view of the storage from `address` and the shape (`_view`, borrow.array_at):
    a numba array without a reference count, so a lookup does no atomic operation at all.

    The Python object keeps `storage` alive (attribute `keep`) for as long as the handle
    lives; a draw holds its `textures` tuple for the whole call. Do not keep a handle inside
    compiled code beyond the life of its Python object.
    """

    def __new__(cls, storage, target, filter, fixed, wrap_s, wrap_t, wrap_r, border, scale):
        if not storage.flags.c_contiguous or storage.ndim != 4 or storage.ctypes.data % 4:
            raise ValueError("TextureHandle: storage must be a C-contiguous, 4-byte aligned 4-D array")
        kind = np.uint8(0) if storage.dtype == np.uint8 else np.float32(0)
        self = super().__new__(cls, storage.ctypes.data, *storage.shape, kind, int(target), int(filter),
                               int(fixed), int(wrap_s), int(wrap_t), int(wrap_r),
                               tuple(np.float32(c) for c in border), np.float32(scale))
        self.keep = storage
        return self


@njit(cache=True, inline="always")
def _view(h):
    """The handle's storage, (layers, height, width, channels) (see TextureHandle)."""
    return array_at(h.address, h.kind, (h.layers, h.height, h.width, h.channels))


FILTER_INCOMPLETE = -1
FILTER_NEAREST = 0
FILTER_LINEAR = 1

F0 = np.float32(0.0)
F05 = np.float32(0.5)
F1 = np.float32(1.0)
# Coordinates are clamped to +-2^30 before the float -> int conversion: converting NaN,
# infinities or huge values to an integer is undefined in LLVM (and differs between
# CPUs). NaN is treated as -2^30.
COORD_LIMIT = np.float32(2.0**30)


@njit(cache=True)
def _sanitize(u):
    """u clamped to [-2^30, 2^30]; NaN becomes -2^30 (any fixed value keeps us deterministic)."""
    if u >= -COORD_LIMIT:
        if u <= COORD_LIMIT:
            return u
        return COORD_LIMIT
    return -COORD_LIMIT


@njit(cache=True)
def _floor(x):
    """floor(x) as an int64 for a sanitized x, without a libm call (faster than math.floor)."""
    i = np.int64(x)  # truncation toward zero
    if np.float32(i) > x:
        i -= 1
    return i


@njit(cache=True)
def _repeat(i, size):
    """fmod(i, size) of table 8.19 for an integer i: always in [0, size)."""
    if (size & (size - 1)) == 0:
        return i & (size - 1)  # two's complement AND is the floored modulo for powers of two
    return i % size  # numba follows Python: the result has the sign of size


@njit(cache=True)
def _mirror(i, size):
    """MIRRORED_REPEAT of table 8.19: (size-1) - mirror(fmod(i, 2*size) - size)."""
    a = i % (2 * size) - size
    if a < 0:
        a = -(1 + a)
    return size - 1 - a


@njit(cache=True)
def _wrap(i, size, mode):
    """wrap(i) of table 8.19 for one texel index (NEAREST)."""
    if mode == REPEAT:
        return _repeat(i, size)
    if mode == CLAMP_TO_EDGE:
        return min(max(i, 0), size - 1)
    if mode == CLAMP_TO_BORDER:
        return min(max(i, -1), size)  # -1 and size mean "border colour"
    return _mirror(i, size)


@njit(cache=True)
def _wrap_pair(i0, size, mode):
    """(wrap(i0), wrap(i0 + 1)) for LINEAR, with one modulo instead of two for REPEAT."""
    if mode == REPEAT:
        a = _repeat(i0, size)
        b = a + 1
        if b == size:
            b = 0
        return a, b
    if mode == CLAMP_TO_EDGE:
        return min(max(i0, 0), size - 1), min(max(i0 + 1, 0), size - 1)
    if mode == CLAMP_TO_BORDER:
        return min(max(i0, -1), size), min(max(i0 + 1, -1), size)
    return _mirror(i0, size), _mirror(i0 + 1, size)


@njit(cache=True, inline="always")
def _texel(storage, k, j, i, scale):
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


@njit(cache=True, inline="always")
def _texel_or_border(storage, k, j, i, scale, border):
    """_texel, or the border colour where CLAMP_TO_BORDER gave index -1 or size (§8.14.2)."""
    if i < 0 or j < 0 or k < 0 or i >= storage.shape[2] or j >= storage.shape[1] or k >= storage.shape[0]:
        return border
    return _texel(storage, k, j, i, scale)


@njit(cache=True, inline="always")
def _lerp4(a, b, w):
    """a + w*(b - a) per component (float32): exact when a == b, like llvmpipe's lp_build_lerp."""
    return (
        a[0] + w * (b[0] - a[0]),
        a[1] + w * (b[1] - a[1]),
        a[2] + w * (b[2] - a[2]),
        a[3] + w * (b[3] - a[3]),
    )


# ---- LINEAR on UNORM8 with REPEAT / CLAMP_TO_EDGE: llvmpipe's 8.8 fixed-point (AoS) path ----
# llvmpipe (lp_bld_sample_aos.c) filters 8-bit texels with 8-bit weights and returns an 8-bit
# result k, converted as k * (1/255). We reproduce it bit for bit so that RGBA8 bilinear and
# trilinear samples match the OpenGL twin exactly (exact float weights differ from it by up
# to 1.7 UNORM8 steps); see docs/semantics.md (Textures and sampling).

F256 = np.float32(256.0)


@njit(cache=True, inline="always")
def _fixed_coord(s, size, mode):
    """(i0, i1, weight): texel pair and 8-bit weight for LINEAR along one axis (REPEAT or CLAMP_TO_EDGE).

    c = round_to_nearest_even(s * size * 256) - 128 (the -1/2 of eq. 8.8), i0 = c >> 8,
    weight = c & 255, then table 8.19's wrap on the integer texel pair. Non-power-of-two REPEAT
    wraps first in float: c from fract(s) * size * 256, then i0 = -1 becomes size - 1. Every index
    returned is in [0, size) whatever s is (NaN and infinities included).
    """
    if mode == REPEAT and (size & (size - 1)) != 0:
        # fract(s) in [0, 1]: exact for |s| < 2^30, 0 beyond (float32 values >= 2^24 are integers)
        # and for NaN and infinities, so that every index below is in range
        f = s - np.float32(_floor(s)) if abs(s) < COORD_LIMIT else F0
        c = np.int64(np.rint(_sanitize(f * np.float32(size) * F256))) - 128
        i0 = c >> 8
        if i0 < 0:
            i0 = size - 1
        i1 = i0 + 1
        if i1 == size:
            i1 = 0
        return i0, i1, c & 255
    c = np.int64(np.rint(_sanitize(s * np.float32(size * 256)))) - 128
    i0 = c >> 8
    if mode == REPEAT:
        return i0 & (size - 1), (i0 + 1) & (size - 1), c & 255
    return min(max(i0, 0), size - 1), min(max(i0 + 1, 0), size - 1), c & 255


@njit(cache=True, inline="always")
def _fixed_filter(h, offsets, weights):
    """filter_texels on the handle's storage: RGBA8 read as one 32-bit word a texel, R8 as bytes."""
    if h.channels == 1:
        return filter_texels(h.address, np.uint8(0), offsets, weights, h.scale)
    return filter_texels(h.address, np.uint32(0), offsets, weights, h.scale)


@njit(cache=True, inline="always")
def _fixed_2d(h, k, s, t):
    """Bilinear lookup in layer k by the 8.8 fixed-point path: lerp in s, then in t."""
    i0, i1, ws = _fixed_coord(s, h.width, h.wrap_s)
    j0, j1, wt = _fixed_coord(t, h.height, h.wrap_t)
    row0 = (k * h.height + j0) * h.width
    row1 = (k * h.height + j1) * h.width
    return _fixed_filter(h, (row0 + i0, row0 + i1, row1 + i0, row1 + i1), (ws, wt))


@njit(cache=True, inline="always")
def _fixed_3d(h, s, t, r):
    """Trilinear lookup by the 8.8 fixed-point path: lerp in s, then t, then r."""
    i0, i1, ws = _fixed_coord(s, h.width, h.wrap_s)
    j0, j1, wt = _fixed_coord(t, h.height, h.wrap_t)
    k0, k1, wr = _fixed_coord(r, h.layers, h.wrap_r)
    row00 = (k0 * h.height + j0) * h.width
    row10 = (k0 * h.height + j1) * h.width
    row01 = (k1 * h.height + j0) * h.width
    row11 = (k1 * h.height + j1) * h.width
    offsets = (row00 + i0, row00 + i1, row10 + i0, row10 + i1, row01 + i0, row01 + i1, row11 + i0, row11 + i1)
    return _fixed_filter(h, offsets, (ws, wt, wr))


@njit(cache=True)
def _sample_2d(h, k, s, t):
    """NEAREST or float-path LINEAR lookup in layer k (a 2D texture's only layer or one cube face).
    Not inlined: the fixed-point path, inlined into the shader, is the common one."""
    storage, scale, border, wrap_s, wrap_t = _view(h), h.scale, h.border, h.wrap_s, h.wrap_t
    width = storage.shape[2]
    height = storage.shape[1]
    u = _sanitize(s * np.float32(width))
    v = _sanitize(t * np.float32(height))
    if h.filter != FILTER_LINEAR:
        i = _wrap(_floor(u), width, wrap_s)
        j = _wrap(_floor(v), height, wrap_t)
        return _texel_or_border(storage, k, j, i, scale, border)
    x = u - F05
    y = v - F05
    ix = _floor(x)
    iy = _floor(y)
    alpha = x - np.float32(ix)
    beta = y - np.float32(iy)
    i0, i1 = _wrap_pair(ix, width, wrap_s)
    j0, j1 = _wrap_pair(iy, height, wrap_t)
    if wrap_s == CLAMP_TO_BORDER or wrap_t == CLAMP_TO_BORDER:
        t00 = _texel_or_border(storage, k, j0, i0, scale, border)
        t10 = _texel_or_border(storage, k, j0, i1, scale, border)
        t01 = _texel_or_border(storage, k, j1, i0, scale, border)
        t11 = _texel_or_border(storage, k, j1, i1, scale, border)
    else:  # every index is inside the image: no checks on the common path
        t00 = _texel(storage, k, j0, i0, scale)
        t10 = _texel(storage, k, j0, i1, scale)
        t01 = _texel(storage, k, j1, i0, scale)
        t11 = _texel(storage, k, j1, i1, scale)
    return _lerp4(_lerp4(t00, t10, alpha), _lerp4(t01, t11, alpha), beta)


@njit(cache=True)
def _sample_3d(h, s, t, r):
    """NEAREST or float-path trilinear LINEAR lookup (eq. 8.10) in a 3D texture (not inlined)."""
    storage, scale, border = _view(h), h.scale, h.border
    wrap_s, wrap_t, wrap_r = h.wrap_s, h.wrap_t, h.wrap_r
    width = storage.shape[2]
    height = storage.shape[1]
    depth = storage.shape[0]
    u = _sanitize(s * np.float32(width))
    v = _sanitize(t * np.float32(height))
    w = _sanitize(r * np.float32(depth))
    if h.filter != FILTER_LINEAR:
        i = _wrap(_floor(u), width, wrap_s)
        j = _wrap(_floor(v), height, wrap_t)
        k = _wrap(_floor(w), depth, wrap_r)
        return _texel_or_border(storage, k, j, i, scale, border)
    x = u - F05
    y = v - F05
    z = w - F05
    ix = _floor(x)
    iy = _floor(y)
    iz = _floor(z)
    alpha = x - np.float32(ix)
    beta = y - np.float32(iy)
    gamma = z - np.float32(iz)
    i0, i1 = _wrap_pair(ix, width, wrap_s)
    j0, j1 = _wrap_pair(iy, height, wrap_t)
    k0, k1 = _wrap_pair(iz, depth, wrap_r)
    if wrap_s == CLAMP_TO_BORDER or wrap_t == CLAMP_TO_BORDER or wrap_r == CLAMP_TO_BORDER:
        t000 = _texel_or_border(storage, k0, j0, i0, scale, border)
        t100 = _texel_or_border(storage, k0, j0, i1, scale, border)
        t010 = _texel_or_border(storage, k0, j1, i0, scale, border)
        t110 = _texel_or_border(storage, k0, j1, i1, scale, border)
        t001 = _texel_or_border(storage, k1, j0, i0, scale, border)
        t101 = _texel_or_border(storage, k1, j0, i1, scale, border)
        t011 = _texel_or_border(storage, k1, j1, i0, scale, border)
        t111 = _texel_or_border(storage, k1, j1, i1, scale, border)
    else:
        t000 = _texel(storage, k0, j0, i0, scale)
        t100 = _texel(storage, k0, j0, i1, scale)
        t010 = _texel(storage, k0, j1, i0, scale)
        t110 = _texel(storage, k0, j1, i1, scale)
        t001 = _texel(storage, k1, j0, i0, scale)
        t101 = _texel(storage, k1, j0, i1, scale)
        t011 = _texel(storage, k1, j1, i0, scale)
        t111 = _texel(storage, k1, j1, i1, scale)
    slice0 = _lerp4(_lerp4(t000, t100, alpha), _lerp4(t010, t110, alpha), beta)
    slice1 = _lerp4(_lerp4(t001, t101, alpha), _lerp4(t011, t111, alpha), beta)
    return _lerp4(slice0, slice1, gamma)


# The three texture functions are inlined into the shader that calls them (a call costs about
# 4 ns, a third of a bilinear lookup), with the fixed-point path; the other paths stay calls.


@njit(cache=True, inline="always")
def cube_face_st(x, y, z):
    """(face, s, t) for direction (x, y, z) by table 8.18.

    Ties go to Z, then Y, then X (llvmpipe's lp_build_cube_lookup: Z if |z| >= max(|x|, |y|),
    else X if |x| > |y|, else Y); the sign of the major axis picks + or - (0 counts as +).
    s = s_c * (0.5/|m_a|) + 0.5, llvmpipe's rounding of the spec's (s_c/|m_a| + 1)/2.
    """
    ax = abs(x)
    ay = abs(y)
    az = abs(z)
    if az >= ax and az >= ay:
        if z >= F0:
            face, sc, tc, ma = 4, x, -y, az
        else:
            face, sc, tc, ma = 5, -x, -y, az
    elif ax > ay:
        if x >= F0:
            face, sc, tc, ma = 0, -z, -y, ax
        else:
            face, sc, tc, ma = 1, z, -y, ax
    else:
        if y >= F0:
            face, sc, tc, ma = 2, x, z, ay
        else:
            face, sc, tc, ma = 3, x, -z, ay
    if ma == F0:  # the direction (0, 0, 0): undefined in GL; the centre of +Z, not a division by 0
        return face, F05, F05
    ima = F05 / ma
    return face, sc * ima + F05, tc * ima + F05


@njit(cache=True, inline="always")
def texture_2d(h, s, t):
    """texture(sampler2D, vec2(s, t)) (§8.14-8.15, §11.1.3.5 for the incomplete case)."""
    return _texture_2d(h, s, t)


@njit(cache=True, inline="always")
def texture_3d(h, s, t, r):
    """texture(sampler3D, vec3(s, t, r)): NEAREST or trilinear LINEAR (eq. 8.10)."""
    return _texture_3d(h, s, t, r)


@njit(cache=True, inline="always")
def texture_cube(h, x, y, z):
    """texture(samplerCube, vec3(x, y, z)): face by table 8.18, then a 2D lookup in that face alone."""
    return _texture_cube(h, x, y, z)


# Each texture function has a scalar form (below) and a lanes form (eight fragments at once,
# lanes_sampling.py), chosen by the coordinates' type; both give the same bits lane by lane.


def _texture_2d(h, s, t):
    raise NotImplementedError("jitted code only")


def _texture_3d(h, s, t, r):
    raise NotImplementedError("jitted code only")


def _texture_cube(h, x, y, z):
    raise NotImplementedError("jitted code only")


def _texture_2d_scalar(h, s, t):
    if h.filter == FILTER_INCOMPLETE:
        return F0, F0, F0, F1
    if h.fixed:
        return _fixed_2d(h, 0, np.float32(s), np.float32(t))
    return _sample_2d(h, 0, np.float32(s), np.float32(t))


def _texture_3d_scalar(h, s, t, r):
    if h.filter == FILTER_INCOMPLETE:
        return F0, F0, F0, F1
    if h.fixed:
        return _fixed_3d(h, np.float32(s), np.float32(t), np.float32(r))
    return _sample_3d(h, np.float32(s), np.float32(t), np.float32(r))


def _texture_cube_scalar(h, x, y, z):
    if h.filter == FILTER_INCOMPLETE:
        return F0, F0, F0, F1
    face, s, t = cube_face_st(np.float32(x), np.float32(y), np.float32(z))
    if h.fixed:
        return _fixed_2d(h, face, s, t)
    return _sample_2d(h, face, s, t)


@overload(_texture_2d, inline="always")
def _choose_2d(h, s, t):
    if f32x8 in (s, t):
        from refrender.raster.lanes_sampling import texture_2d_lanes
        return texture_2d_lanes
    return _texture_2d_scalar


@overload(_texture_3d, inline="always")
def _choose_3d(h, s, t, r):
    if f32x8 in (s, t, r):
        from refrender.raster.lanes_sampling import texture_3d_lanes
        return texture_3d_lanes
    return _texture_3d_scalar


@overload(_texture_cube, inline="always")
def _choose_cube(h, x, y, z):
    if f32x8 in (x, y, z):
        from refrender.raster.lanes_sampling import texture_cube_lanes
        return texture_cube_lanes
    return _texture_cube_scalar


@njit(cache=True, inline="always")
def _fetch(h, k, j, i):
    """texelFetch shared by 2D and 3D (§11.1.3.2).

    Incomplete: (0, 0, 0, 1) (§11.1.3.5). Out of range (undefined in GL 4.3): the format's
    zero texel, (0, 0, 0, 0) for RGBA and (0, 0, 0, 1) for one-channel formats, as llvmpipe.
    """
    if h.filter == FILTER_INCOMPLETE:
        return F0, F0, F0, F1
    storage = _view(h)
    if i < 0 or j < 0 or k < 0 or i >= storage.shape[2] or j >= storage.shape[1] or k >= storage.shape[0]:
        if storage.shape[3] == 1:
            return F0, F0, F0, F1
        return F0, F0, F0, F0
    return _texel(storage, k, j, i, h.scale)


@njit(cache=True)
def texel_fetch_2d(h, i, j):
    """texelFetch(sampler2D, ivec2(i, j), 0) (§11.1.3.2): no filtering, no wrapping."""
    return _fetch(h, 0, j, i)


@njit(cache=True)
def texel_fetch_3d(h, i, j, k):
    """texelFetch(sampler3D, ivec3(i, j, k), 0) (§11.1.3.2)."""
    return _fetch(h, k, j, i)


# ---- array helpers for tests and tools (one lookup per row) ----


@njit(cache=True)
def handle_target(h):
    """The texture target a handle was made for (StructRef fields are not visible from Python)."""
    return h.target


@njit(cache=True)
def sample_many(h, coords, out):
    """out[n] = texture_2d/3d/cube(h, *coords[n]) by the handle's target: coords (N, 2) or (N, 3)."""
    target = h.target
    for n in range(coords.shape[0]):
        if target == TEXTURE_2D:
            texel = texture_2d(h, coords[n, 0], coords[n, 1])
        elif target == TEXTURE_3D:
            texel = texture_3d(h, coords[n, 0], coords[n, 1], coords[n, 2])
        else:
            texel = texture_cube(h, coords[n, 0], coords[n, 1], coords[n, 2])
        out[n, 0], out[n, 1], out[n, 2], out[n, 3] = texel


@njit(cache=True)
def fetch_many(h, indices, out):
    """out[n] = texel_fetch_2d/3d(h, *indices[n]): indices (N, 2) for 2D, (N, 3) for 3D."""
    target = h.target
    for n in range(indices.shape[0]):
        if target == TEXTURE_2D:
            texel = texel_fetch_2d(h, indices[n, 0], indices[n, 1])
        else:
            texel = texel_fetch_3d(h, indices[n, 0], indices[n, 1], indices[n, 2])
        out[n, 0], out[n, 1], out[n, 2], out[n, 3] = texel
