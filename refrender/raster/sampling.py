"""Texture sampling for shaders: the numba functions a shader calls (GL 4.3 §8.13-8.17, §11.1.3.2).

What a shader sees, mirroring GLSL:

    texture_2d(h, s, t)          texture(sampler2D, vec2(s, t))
    texture_3d(h, s, t, r)       texture(sampler3D, vec3(s, t, r))
    texture_cube(h, x, y, z)     texture(samplerCube, vec3(x, y, z))
    texel_fetch_2d(h, i, j)      texelFetch(sampler2D, ivec2(i, j), 0)
    texel_fetch_3d(h, i, j, k)   texelFetch(sampler3D, ivec3(i, j, k), 0)

each returning a 4-tuple of float32. `h` is `Texture.handle()`, a TextureHandle (below).

The rules followed (every choice is argued in docs/semantics.md (Textures and sampling)):
- unnormalised coordinates u = w_t * s, v = h_t * t, w = d_t * r (eq. 8.7, no offsets);
- NEAREST: texel (wrap(floor(u)), wrap(floor(v)), ...) (§8.14.2);
- LINEAR, float path (float formats; UNORM8 with CLAMP_TO_BORDER or MIRRORED_REPEAT):
  i0 = wrap(floor(u - 1/2)), i1 = wrap(floor(u - 1/2) + 1), alpha = frac(u - 1/2), filtered
  as nested lerps a + alpha*(b - a) in s, then t, then r: eq. 8.9 / 8.10 rearranged, as
  llvmpipe's float path does it (unfused here);
- LINEAR, fixed-point path (UNORM8 with only REPEAT / CLAMP_TO_EDGE): llvmpipe's 8.8
  fixed-point weights and 8-bit lerps (_fixed_coord, _lerp8), bit-identical to llvmpipe;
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
from numba import njit, types
from numba.experimental import structref

from refrender.raster.constants import CLAMP_TO_BORDER, CLAMP_TO_EDGE, MIRRORED_REPEAT, REPEAT, TEXTURE_2D, TEXTURE_3D



@structref.register
class TextureHandleType(types.StructRef):
    """numba type of a TextureHandle; one instance per storage dtype/shape kind."""

    def preprocess_fields(self, fields):
        return tuple((name, types.unliteral(typ)) for name, typ in fields)


class TextureHandle(structref.StructRefProxy):
    """What `Texture.handle()` returns and shaders receive: storage plus the sampling state.

    A StructRef rather than a plain tuple because numba's parallel loops (prange) reject tuples
    of tuples as captured variables, and a draw's `textures` tuple is used inside them; a
    StructRef is also disk-cacheable (a jitclass is not).

    Fields: storage (layers, height, width, channels) uint8/float32, the texture's own array
    (its shape gives the sizes); target, filter (FILTER_*), fixed (1: LINEAR goes through the
    8.8 fixed-point path, see _fixed_coord), wrap_s, wrap_t, wrap_r (GL enums) as int64; border (4 float32, clamped to the format and as the format's components);
    scale (float32: 1/255 for UNORM8, 1 for float formats).
    """

    def __new__(cls, storage, target, filter, fixed, wrap_s, wrap_t, wrap_r, border, scale):
        return structref.StructRefProxy.__new__(cls, storage, target, filter, fixed, wrap_s, wrap_t, wrap_r, border, scale)


HANDLE_FIELDS = ("storage", "target", "filter", "fixed", "wrap_s", "wrap_t", "wrap_r", "border", "scale")
structref.define_proxy(TextureHandle, TextureHandleType, list(HANDLE_FIELDS))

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
    wraps first in float: c from fract(s) * size * 256, then i0 = -1 becomes size - 1.
    """
    if mode == REPEAT and (size & (size - 1)) != 0:
        f = s - np.float32(_floor(_sanitize(s)))  # fract(s), in [0, 1]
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


# Two 8-bit channels per integer, 16 bits apart (r | b << 16 and g | a << 16), so that one
# multiply-add lerps two channels: every intermediate stays below 2^16 per channel.
LOW8 = np.int64(0x00FF00FF)
HALF = np.int64(0x00800080)


@njit(cache=True, inline="always")
def _texel8(storage, k, j, i):
    """Texel (i, j) of layer k as two channel pairs (r | b << 16, g | a << 16), channels 0..255;
    one-channel formats as (r, 0, 0, 255)."""
    if storage.shape[3] == 1:
        return np.int64(storage[k, j, i, 0]), np.int64(255 << 16)
    rb = np.int64(storage[k, j, i, 0]) | (np.int64(storage[k, j, i, 2]) << 16)
    ga = np.int64(storage[k, j, i, 1]) | (np.int64(storage[k, j, i, 3]) << 16)
    return rb, ga


@njit(cache=True, inline="always")
def _lerp8(a, b, w):
    """Per channel a + floor((w * (b - a) + 128) / 256), written (a * (256 - w) + b * w + 128) >> 8
    (the same integer, never negative): llvmpipe's rounded lerp (pmulhrsw). Stays in 0..255."""
    return (
        ((a[0] * (256 - w) + b[0] * w + HALF) >> 8) & LOW8,
        ((a[1] * (256 - w) + b[1] * w + HALF) >> 8) & LOW8,
    )


@njit(cache=True, inline="always")
def _unorm4(c, scale):
    """The two channel pairs as float32 RGBA, k * (1/255) each."""
    return (
        np.float32(c[0] & 255) * scale,
        np.float32(c[1] & 255) * scale,
        np.float32(c[0] >> 16) * scale,
        np.float32(c[1] >> 16) * scale,
    )


@njit(cache=True, inline="always")
def _fixed_2d(storage, k, s, t, wrap_s, wrap_t, scale):
    """Bilinear lookup in layer k by the 8.8 fixed-point path: lerp in s, then in t."""
    i0, i1, ws = _fixed_coord(s, storage.shape[2], wrap_s)
    j0, j1, wt = _fixed_coord(t, storage.shape[1], wrap_t)
    row0 = _lerp8(_texel8(storage, k, j0, i0), _texel8(storage, k, j0, i1), ws)
    row1 = _lerp8(_texel8(storage, k, j1, i0), _texel8(storage, k, j1, i1), ws)
    return _unorm4(_lerp8(row0, row1, wt), scale)


@njit(cache=True, inline="always")
def _fixed_3d(storage, s, t, r, wrap_s, wrap_t, wrap_r, scale):
    """Trilinear lookup by the 8.8 fixed-point path: lerp in s, then t, then r."""
    i0, i1, ws = _fixed_coord(s, storage.shape[2], wrap_s)
    j0, j1, wt = _fixed_coord(t, storage.shape[1], wrap_t)
    k0, k1, wr = _fixed_coord(r, storage.shape[0], wrap_r)
    slice0 = _lerp8(
        _lerp8(_texel8(storage, k0, j0, i0), _texel8(storage, k0, j0, i1), ws),
        _lerp8(_texel8(storage, k0, j1, i0), _texel8(storage, k0, j1, i1), ws),
        wt,
    )
    slice1 = _lerp8(
        _lerp8(_texel8(storage, k1, j0, i0), _texel8(storage, k1, j0, i1), ws),
        _lerp8(_texel8(storage, k1, j1, i0), _texel8(storage, k1, j1, i1), ws),
        wt,
    )
    return _unorm4(_lerp8(slice0, slice1, wr), scale)


@njit(cache=True, inline="always")
def _sample_2d(storage, k, s, t, linear, fixed, wrap_s, wrap_t, scale, border):
    """NEAREST or LINEAR lookup in layer k (a 2D texture's only layer or one cube face)."""
    if fixed:
        return _fixed_2d(storage, k, s, t, wrap_s, wrap_t, scale)
    width = storage.shape[2]
    height = storage.shape[1]
    u = _sanitize(s * np.float32(width))
    v = _sanitize(t * np.float32(height))
    if not linear:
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


@njit(cache=True, inline="always")
def _sample_3d(storage, s, t, r, linear, fixed, wrap_s, wrap_t, wrap_r, scale, border):
    """NEAREST or trilinear LINEAR lookup (eq. 8.10) in a 3D texture."""
    if fixed:
        return _fixed_3d(storage, s, t, r, wrap_s, wrap_t, wrap_r, scale)
    width = storage.shape[2]
    height = storage.shape[1]
    depth = storage.shape[0]
    u = _sanitize(s * np.float32(width))
    v = _sanitize(t * np.float32(height))
    w = _sanitize(r * np.float32(depth))
    if not linear:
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


@njit(cache=True)
def texture_2d(h, s, t):
    """texture(sampler2D, vec2(s, t)) (§8.14-8.15, §11.1.3.5 for the incomplete case)."""
    if h.filter == FILTER_INCOMPLETE:
        return F0, F0, F0, F1
    return _sample_2d(
        h.storage, 0, np.float32(s), np.float32(t), h.filter == FILTER_LINEAR, h.fixed, h.wrap_s, h.wrap_t, h.scale, h.border
    )


@njit(cache=True)
def texture_3d(h, s, t, r):
    """texture(sampler3D, vec3(s, t, r)): NEAREST or trilinear LINEAR (eq. 8.10)."""
    if h.filter == FILTER_INCOMPLETE:
        return F0, F0, F0, F1
    return _sample_3d(
        h.storage, np.float32(s), np.float32(t), np.float32(r), h.filter == FILTER_LINEAR, h.fixed,
        h.wrap_s, h.wrap_t, h.wrap_r, h.scale, h.border,
    )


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
    ima = F05 / ma
    return face, sc * ima + F05, tc * ima + F05


@njit(cache=True)
def texture_cube(h, x, y, z):
    """texture(samplerCube, vec3(x, y, z)): face by table 8.18, then a 2D lookup in that face alone."""
    if h.filter == FILTER_INCOMPLETE:
        return F0, F0, F0, F1
    face, s, t = cube_face_st(np.float32(x), np.float32(y), np.float32(z))
    return _sample_2d(h.storage, face, s, t, h.filter == FILTER_LINEAR, h.fixed, h.wrap_s, h.wrap_t, h.scale, h.border)


@njit(cache=True, inline="always")
def _fetch(h, k, j, i):
    """texelFetch shared by 2D and 3D (§11.1.3.2).

    Incomplete: (0, 0, 0, 1) (§11.1.3.5). Out of range (undefined in GL 4.3): the format's
    zero texel, (0, 0, 0, 0) for RGBA and (0, 0, 0, 1) for one-channel formats, as llvmpipe.
    """
    if h.filter == FILTER_INCOMPLETE:
        return F0, F0, F0, F1
    storage = h.storage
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
