"""Texture footprints for the gpu profile: the values a LINEAR lookup of a minified texture
may take when the port's sample point lies anywhere refrender's sample points around it
reach (docs/porting.md, "The envelope").

Where a texture is minified (many texels to a pixel, as the sand near the horizon), a
sample point moved by a twentieth of a pixel picks texels several texels away: the value
jumps, and no slope of refrender's image bounds it. The bound instead comes from the
texels themselves, as dEQP's texture lookup verifier does (tcuTexLookupVerifier.cpp,
isLinearSampleResultValid: every texel quad the coordinate range reaches): the sand's uv
is an affine function of the world position (one mapping over the whole bottom:
geometry.SandSurface.mesh), so the uv of every sample point refrender rendered at a
texel (its G-buffer positions) spans a box, and a LINEAR lookup anywhere in that box lies
between the smallest and the largest value the bilinear function takes over the box
(_texel_range: found exactly; where the texture is minified, the extremes of the texels
the box reaches; where it is magnified, far less). The sand
texel's colour, mix(sand, vec4(green.rgb, 1), green.a).rgb (sand.frag), is bilinear in
(sand, green, green.a) per channel, so its range over the three ranges is taken at their
corners.
"""

from __future__ import annotations

import numpy as np
from numba import njit

SAND_HEIGHT_EPSILON = 1e-3      # world units: a G-buffer position this close to the sand mesh is sand


@njit(cache=True)
def _bilinear(tex, u, v, c):
    """Exact-weight LINEAR (GL 4.3 eq. 8.9, REPEAT) of channel c at texel-space (u, v) =
    (s * w - 1/2, t * h - 1/2)."""
    h, w = tex.shape[0], tex.shape[1]
    i0, j0 = int(np.floor(u)), int(np.floor(v))
    a, b = u - i0, v - j0
    i1, j1 = (i0 + 1) % w, (j0 + 1) % h
    i0, j0 = i0 % w, j0 % h
    return ((1.0 - a) * (1.0 - b) * tex[j0, i0, c] + a * (1.0 - b) * tex[j0, i1, c]
            + (1.0 - a) * b * tex[j1, i0, c] + a * b * tex[j1, i1, c])


@njit(cache=True)
def _texel_range(tex, lo_s, hi_s, lo_t, hi_t, out_lo, out_hi):
    """Per channel, the smallest and largest value LINEAR (REPEAT) takes anywhere in the box
    [lo_s, hi_s] x [lo_t, hi_t] of normalised coordinates. The bilinear function is linear
    along each texel row and column between texel centres, so its extremes over the box lie
    at the box's corners, where its edges cross a texel centre's row or column, or at the
    texel centres inside it (isLinearSampleResultValid's weight ranges, exactly): those are
    the points evaluated. With exact weights; an implementation's 8-bit or 16-bit weights
    differ by less than 1 LSB, which the profile's tolerance holds."""
    h, w = tex.shape[0], tex.shape[1]
    u0, u1 = lo_s * w - 0.5, hi_s * w - 0.5
    v0, v1 = lo_t * h - 0.5, hi_t * h - 0.5
    if u1 - u0 >= w:
        u0, u1 = 0.0, float(w)
    if v1 - v0 >= h:
        v0, v1 = 0.0, float(h)
    us = [u0, u1]
    for k in range(int(np.ceil(u0)), int(np.floor(u1)) + 1):
        us.append(float(k))
    vs = [v0, v1]
    for k in range(int(np.ceil(v0)), int(np.floor(v1)) + 1):
        vs.append(float(k))
    for c in range(4):
        out_lo[c] = 1e30
        out_hi[c] = -1e30
    for v in vs:
        for u in us:
            for c in range(4):
                x = _bilinear(tex, u, v, c)
                out_lo[c] = min(out_lo[c], x)
                out_hi[c] = max(out_hi[c], x)


@njit(cache=True)
def _sand_colour_bounds(positions, is_sand, sand, green, scale, offset, lo, hi, admit):
    """positions (S, n, n, 4) float32 and is_sand (S, n, n) bool: refrender's G-buffer
    positions of one face at S sample points; uv = position.xz * scale + offset. Writes the
    colour range of the sand texels (lo, hi: (n, n, 4) float64, 0-255) and admit (n, n)."""
    n = positions.shape[1]
    s_lo = np.empty(4)
    s_hi = np.empty(4)
    g_lo = np.empty(4)
    g_hi = np.empty(4)
    for y in range(n):
        for x in range(n):
            found = False
            u0 = v0 = 1e30
            u1 = v1 = -1e30
            for k in range(positions.shape[0]):
                if not is_sand[k, y, x]:
                    continue
                found = True
                u = np.float64(positions[k, y, x, 0]) * scale + offset
                v = np.float64(positions[k, y, x, 2]) * scale + offset
                u0, u1 = min(u0, u), max(u1, u)
                v0, v1 = min(v0, v), max(v1, v)
            if not found:
                continue
            admit[y, x] = True
            _texel_range(sand, u0, u1, v0, v1, s_lo, s_hi)
            _texel_range(green, u0, u1, v0, v1, g_lo, g_hi)
            for c in range(3):
                best_lo, best_hi = 1e30, -1e30
                for s in (s_lo[c], s_hi[c]):
                    for g in (g_lo[c], g_hi[c]):
                        for a in (g_lo[3] / 255.0, g_hi[3] / 255.0):
                            m = s + (g - s) * a
                            best_lo, best_hi = min(best_lo, m), max(best_hi, m)
                lo[y, x, c], hi[y, x, c] = best_lo, best_hi
            lo[y, x, 3] = hi[y, x, 3] = 255.0


def sand_mask(scene, positions: np.ndarray) -> np.ndarray:
    """(..., n, n) bool: the positions (w = 1) that lie on the triangulated sand."""
    from refrender.scene.generate.assets import sand_surface

    sand = sand_surface(scene.cfg)
    heights = sand.height_at(positions[..., 0], positions[..., 2])
    return (positions[..., 3] == 1.0) & (np.abs(positions[..., 1] - heights) < SAND_HEIGHT_EPSILON)


def sand_colour_bounds(scene, positions: np.ndarray, is_sand: np.ndarray):
    """(lo, hi, admit) of one face's colour attachment (module doc); positions (S, n, n, 4)."""
    cfg = scene.cfg
    scale = cfg.sandTexRepeat / (2.0 * cfg.sandExtent)
    offset = cfg.sandTexRepeat / 2.0
    n = positions.shape[1]
    lo = np.zeros((n, n, 4))
    hi = np.zeros((n, n, 4))
    admit = np.zeros((n, n), np.bool_)
    tex = scene.assets.textures
    _sand_colour_bounds(np.ascontiguousarray(positions, np.float32), np.ascontiguousarray(is_sand),
                        np.ascontiguousarray(tex["sand"].data[0]), np.ascontiguousarray(tex["green"].data[0]),
                        np.float64(scale), np.float64(offset), lo, hi, admit)
    return lo, hi, admit


# The animated objects' textures (passes.DRAWS: seaweed, bubble, ray, snow): refrender has no uv
# of their fragments to bound a lookup by, so their bound is a texel radius instead.
OBJECT_TEXTURES = ("seaweed", "bubble", "ray", "fish", "snow")


def _filtered(data: np.ndarray, radius: int, pick) -> np.ndarray:
    """Per channel, the smallest (pick = np.minimum) or largest value of the texels within
    `radius` texels along s and t (clamped at the border, as CLAMP_TO_EDGE)."""
    out = data.copy()
    h, w = data.shape[1], data.shape[2]
    for dj in range(-radius, radius + 1):
        rows = np.clip(np.arange(h) + dj, 0, h - 1)
        for di in range(-radius, radius + 1):
            cols = np.clip(np.arange(w) + di, 0, w - 1)
            pick(out, data[:, rows][:, :, cols], out=out)
    return out


class FootprintScene:
    """What passes.animated_pass reads of a Scene, with each animated object's texture
    replaced: its colour channels and its alpha each by the smallest or the largest texel
    within `radius` texels. A LINEAR lookup anywhere within radius - 1 texels of a
    coordinate lies between the two (it is a convex combination of four texels), so the
    four combinations (colour low or high, alpha low or high) bound one blended layer,
    src * a + dst * (1 - a), at its corners."""

    def __init__(self, scene, radius: int, colour_high: bool, alpha_high: bool):
        from refrender.scene.render import upload_texture

        self.cfg, self.assets, self.animation = scene.cfg, scene.assets, scene.animation
        self.time = scene.time
        self.textures = dict(scene.textures)
        for name in OBJECT_TEXTURES:
            asset = scene.assets.textures[name]
            lo, hi = _filtered(asset.data, radius, np.minimum), _filtered(asset.data, radius, np.maximum)
            data = (hi if colour_high else lo).copy()
            data[..., 3] = (hi if alpha_high else lo)[..., 3]
            self.textures[name] = upload_texture(_replace_data(asset, data))


def _replace_data(asset, data):
    from dataclasses import replace

    return replace(asset, data=np.ascontiguousarray(data))
