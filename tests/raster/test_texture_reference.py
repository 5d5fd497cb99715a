"""An independent float64 re-derivation of GL 4.3 texture sampling, for the texture tests (no tests here).

Straight from the spec: eq. 8.7 (u = w_t * s), §8.14.2 NEAREST (floor; REPEAT on a size that is
not a power of two in the equivalent form floor(size * fract(s)), nearest_repeat_npot) and LINEAR
(eq. 8.9, 8.10 with i0 = floor(u - 1/2), alpha = frac(u - 1/2)), table 8.19 (wrap), table 8.18 with
s = (s_c/|m_a| + 1)/2 (cube maps), border texels for CLAMP_TO_BORDER. Plain numpy over
arrays of coordinates, sharing no code with refrender.raster.sampling.
"""

import numpy as np

from refrender.raster import constants as C


def wrap(i, size, mode):
    """Table 8.19 on integer texel indices (numpy arrays)."""
    if mode == C.REPEAT:
        return np.mod(i, size)
    if mode == C.CLAMP_TO_EDGE:
        return np.clip(i, 0, size - 1)
    if mode == C.CLAMP_TO_BORDER:
        return np.clip(i, -1, size)
    if mode == C.MIRRORED_REPEAT:
        a = np.mod(i, 2 * size) - size
        return (size - 1) - np.where(a >= 0, a, -(1 + a))
    raise ValueError(mode)


def nearest_repeat_npot(coord, size):
    """NEAREST, REPEAT, a size that is not a power of two: wrap(floor(u)) = fmod(floor(s * size), size)
    is, in exact arithmetic, floor(size * fract(s)); computed in that form with fract(s) and the
    product rounded to float32 where llvmpipe rounds them (fract(s) clamped to the largest float32
    below 1, lp_build_fract_safe), in the role the float32 rounding of u plays for the other modes."""
    s = np.asarray(coord, np.float32)
    with np.errstate(invalid="ignore"):
        f = (s - np.floor(s)).astype(np.float32)
    f = np.where(np.isnan(f), np.float32(1 - 2.0**-24), np.minimum(f, np.float32(1 - 2.0**-24))).astype(np.float32)
    return np.floor((f * np.float32(size)).astype(np.float32)).astype(np.int64)


def texels(values, k, j, i, border):
    """values[k, j, i] (float64 RGBA), or the border colour where an index is outside."""
    layers, height, width = values.shape[:3]
    inside = (i >= 0) & (i < width) & (j >= 0) & (j < height) & (k >= 0) & (k < layers)
    out = np.empty(i.shape + (4,))
    out[:] = border
    out[inside] = values[k[inside], j[inside], i[inside]]
    return out


def as_rgba(storage, border=(0.0, 0.0, 0.0, 0.0)):
    """(values, border) in float64 RGBA: UNORM8 as c/255 (eq. 2.1), one channel as (r, 0, 0, 1),
    the border clamped to [0, 1] for UNORM8 (§8.14.2) and taken as the format's components."""
    unorm = storage.dtype == np.uint8
    values = storage.astype(np.float64) / 255.0 if unorm else storage.astype(np.float64)
    border = np.array(border, dtype=np.float64)
    if unorm:
        border = np.clip(border, 0.0, 1.0)
    if storage.shape[3] == 1:
        values = np.concatenate([values, np.zeros(values.shape[:3] + (2,)), np.ones(values.shape[:3] + (1,))], 3)
        border = np.array([border[0], 0.0, 0.0, 1.0])
    return values, border


def _axis(coord, size, mode, linear):
    """Per axis: (index0, index1, weight of index1) for LINEAR, (index, index, 0) for NEAREST.

    u = w_t * s is rounded to float32 as a shader computes it (so that texel boundaries fall where
    they do in float32); everything after it is exact float64.
    """
    u = (np.asarray(coord, np.float32) * np.float32(size)).astype(np.float64)
    if not linear:
        if mode == C.REPEAT and size & (size - 1):
            i = nearest_repeat_npot(coord, size)
        else:
            i = wrap(np.floor(u).astype(np.int64), size, mode)
        return i, i, np.zeros_like(u)
    x = u - 0.5
    i0 = np.floor(x).astype(np.int64)
    return wrap(i0, size, mode), wrap(i0 + 1, size, mode), x - np.floor(x)


def sample_2d(values, border, s, t, linear, wrap_s, wrap_t, layer=None):
    """texture(sampler2D, (s, t)) in float64, eq. 8.9; `layer` picks a cube face per sample."""
    layers, height, width = values.shape[:3]
    k = np.zeros(len(s), np.int64) if layer is None else layer
    i0, i1, a = _axis(np.asarray(s, np.float64), width, wrap_s, linear)
    j0, j1, b = _axis(np.asarray(t, np.float64), height, wrap_t, linear)
    a, b = a[:, None], b[:, None]
    return ((1 - a) * (1 - b) * texels(values, k, j0, i0, border) + a * (1 - b) * texels(values, k, j0, i1, border)
            + (1 - a) * b * texels(values, k, j1, i0, border) + a * b * texels(values, k, j1, i1, border))


def sample_3d(values, border, s, t, r, linear, wrap_s, wrap_t, wrap_r):
    """texture(sampler3D, (s, t, r)) in float64, eq. 8.10."""
    depth, height, width = values.shape[:3]
    i = _axis(np.asarray(s, np.float64), width, wrap_s, linear)
    j = _axis(np.asarray(t, np.float64), height, wrap_t, linear)
    k = _axis(np.asarray(r, np.float64), depth, wrap_r, linear)
    out = np.zeros((len(s), 4))
    for dk in (0, 1):
        for dj in (0, 1):
            for di in (0, 1):
                weight = ((i[2] if di else 1 - i[2]) * (j[2] if dj else 1 - j[2]) * (k[2] if dk else 1 - k[2]))
                out += weight[:, None] * texels(values, k[dk], j[dj], i[di], border)
    return out


# Table 8.18: major axis -> (face, s_c, t_c) as functions of (x, y, z).
_FACES = {
    (0, +1): (0, lambda x, y, z: -z, lambda x, y, z: -y),
    (0, -1): (1, lambda x, y, z: +z, lambda x, y, z: -y),
    (1, +1): (2, lambda x, y, z: +x, lambda x, y, z: +z),
    (1, -1): (3, lambda x, y, z: +x, lambda x, y, z: -z),
    (2, +1): (4, lambda x, y, z: +x, lambda x, y, z: -y),
    (2, -1): (5, lambda x, y, z: -x, lambda x, y, z: -y),
}


def cube_face_st(directions):
    """(face, s, t) per direction by table 8.18 and s = (s_c/|m_a| + 1)/2, in float64.

    Directions must have a unique major axis (no ties): the tie rule is implementation-defined.
    """
    d = np.asarray(directions, np.float64)
    major = np.argmax(np.abs(d), axis=1)
    face = np.empty(len(d), np.int64)
    s = np.empty(len(d))
    t = np.empty(len(d))
    for n, (x, y, z) in enumerate(d):
        axis = major[n]
        sign = 1 if d[n, axis] >= 0 else -1
        f, sc, tc = _FACES[(axis, sign)]
        ma = abs(d[n, axis])
        face[n], s[n], t[n] = f, 0.5 * (sc(x, y, z) / ma + 1), 0.5 * (tc(x, y, z) / ma + 1)
    return face, s, t


def sample_cube(values, border, directions, linear, wrap_s, wrap_t):
    """texture(samplerCube, direction), non-seamless: one face, filtered alone (§8.13.1)."""
    face, s, t = cube_face_st(directions)
    return sample_2d(values, border, s, t, linear, wrap_s, wrap_t, layer=face)
