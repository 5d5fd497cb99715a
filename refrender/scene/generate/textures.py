"""The 2D textures of the scene (docs/original.md sections 4 and 5): sand, green patches, rock,
seaweed strands, bubble disc (eq. 25) and sun-ray strip.

Every function returns uint8 (height, width, 4) RGBA8 data with row j = 0 at t = 0
(GL's first uploaded row). Colours are computed in float32 and stored as UNORM8
with GL's conversion round(c * 255) (GL 4.3 section 2.3.5.2). Noise textures are
tileable (texture_noise) because they are sampled with GL_REPEAT. The caustics
texture lives in voronoi.py. The formulas (palettes, noise frequencies, curves)
are refrender's choices and listed in docs/scene-choices.md.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from refrender.scene.generate.noise import texture_noise

F0 = np.float32(0.0)
F1 = np.float32(1.0)

SAND_COLOR = (0.52, 0.53, 0.47)  # greyish, desaturated: water absorbs the red
GREEN_COLOR = (0.10, 0.27, 0.09)  # dark green of the dirty patches
ROCK_BROWN = (0.33, 0.25, 0.17)
ROCK_GREY = (0.47, 0.47, 0.46)
ROCK_GREEN = (0.16, 0.32, 0.12)
RAY_COLOR = (0.62, 0.95, 0.90)  # light turquoise
# Seaweed strand shades (each strand draws one at random), linear RGB in [0, 1].
SEAWEED_PALETTE = np.array([
    [0.13, 0.36, 0.10], [0.20, 0.45, 0.12], [0.10, 0.30, 0.14],
    [0.27, 0.50, 0.16], [0.16, 0.40, 0.20], [0.30, 0.42, 0.10],
], dtype=np.float32)


def to_unorm8(values: np.ndarray) -> np.ndarray:
    """float in [0, 1] -> uint8 by round(c * 255) (GL's UNORM conversion), the product
    taken in float64 so that it is exact for float32 inputs."""
    v = np.clip(np.asarray(values, dtype=np.float64), 0.0, 1.0)
    return np.floor(v * 255.0 + 0.5).astype(np.uint8)


def smoothstep(e0: float, e1: float, x: np.ndarray) -> np.ndarray:
    """GLSL smoothstep in float32."""
    t = np.clip((x - np.float32(e0)) / np.float32(e1 - e0), F0, F1)
    return t * t * (np.float32(3.0) - np.float32(2.0) * t)


def _rgba(rgb: np.ndarray, alpha: np.ndarray) -> np.ndarray:
    return to_unorm8(np.concatenate([rgb, alpha[..., None]], axis=-1))


def _tinted(color, shade: np.ndarray) -> np.ndarray:
    """(h, w, 3) float32: ``color`` times a per-texel brightness ``shade``."""
    return np.asarray(color, dtype=np.float32)[None, None, :] * shade[..., None]


def _noise(size: int, perm: np.ndarray, octaves: int, freq: int) -> np.ndarray:
    return texture_noise(size, perm, octaves, freq).astype(np.float32)


def sand_texture(size: int, perm_tone: np.ndarray, perm_grain: np.ndarray) -> np.ndarray:
    """Sand: two noise layers on the sand colour, a soft tone (4 cells, 4 octaves) and a
    fine grain (32 cells, 2 octaves): rgb = SAND * (0.88 + 0.3 tone) * (0.92 + 0.25 grain)."""
    tone = _noise(size, perm_tone, 4, 4)
    grain = _noise(size, perm_grain, 2, 32)
    shade = (np.float32(0.88) + np.float32(0.3) * tone) * (np.float32(0.92) + np.float32(0.25) * grain)
    return _rgba(_tinted(SAND_COLOR, shade), np.ones((size, size), np.float32))


def green_texture(size: int, perm_patch: np.ndarray, perm_shade: np.ndarray) -> np.ndarray:
    """Green patches: dark green, alpha = smoothstep(0.02, 0.30, patch noise) (soft dirty
    patches, 3 cells, 4 octaves); rgb varies by 0.8 + 0.4 * shade noise (8 cells, 3 octaves)."""
    patch = _noise(size, perm_patch, 4, 3)
    shade = np.float32(0.8) + np.float32(0.4) * _noise(size, perm_shade, 3, 8)
    return _rgba(_tinted(GREEN_COLOR, shade), smoothstep(0.02, 0.30, patch))


def rock_texture(size: int, perm_brown: np.ndarray, perm_grey: np.ndarray, perm_green: np.ndarray) -> np.ndarray:
    """Rock: three layers mixed like the fragment shader's two ``mix`` calls,

        rgb = mix(mix(brown, grey, grey.a), green, green.a)

    brown opaque with 0.8 + 0.4 * noise (16 cells, 3 octaves); grey.a = smoothstep(-0.05, 0.25, n)
    (4 cells, 4 octaves); green.a = 0.85 * smoothstep(0.10, 0.35, n) (6 cells, 4 octaves)."""
    brown = _tinted(ROCK_BROWN, np.float32(0.8) + np.float32(0.4) * _noise(size, perm_brown, 3, 16))
    grey_a = smoothstep(-0.05, 0.25, _noise(size, perm_grey, 4, 4))[..., None]
    green_a = (np.float32(0.85) * smoothstep(0.10, 0.35, _noise(size, perm_green, 4, 6)))[..., None]
    grey = np.asarray(ROCK_GREY, np.float32)
    green = np.asarray(ROCK_GREEN, np.float32)
    rgb = brown + (grey - brown) * grey_a          # mix(brown, grey, grey.a)
    rgb = rgb + (green - rgb) * green_a            # mix(., green, green.a)
    return _rgba(rgb, np.ones((size, size), np.float32))


def bubble_texture(size: int) -> np.ndarray:
    """Bubble disc, eq. (25): with (x, y) the texel centre relative to the texture centre
    and r = size / 2, alpha = 0 outside x^2 + y^2 > r^2, else sqrt(x^2 + y^2) / size;
    white everywhere (so LINEAR filtering at the rim does not darken it)."""
    c = np.arange(size, dtype=np.float64) + 0.5 - size / 2.0
    x, y = np.meshgrid(c, c)  # x along columns (s), y along rows (t)
    rr = x * x + y * y
    r = size / 2.0
    alpha = np.where(rr > r * r, 0.0, np.sqrt(rr) / size)
    return _rgba(np.ones((size, size, 3)), alpha)


SNOW_TEX_SIZE = 16      # texels: the largest flake is 16 pixels (scene/shaders/animated.py)
SNOW_COLOR = (0.9, 0.95, 1.0)
SNOW_ALPHA = 0.85


def snow_texture(size: int = SNOW_TEX_SIZE) -> np.ndarray:
    """A marine-snow flake: a soft disc. With q = (x^2 + y^2) / r^2 (texel centre relative to the
    texture centre, r = size / 2), alpha = SNOW_ALPHA * (1 - q)^2 inside the disc, 0 outside;
    SNOW_COLOR everywhere (so LINEAR filtering at the rim does not darken it)."""
    c = np.arange(size, dtype=np.float64) + 0.5 - size / 2.0
    x, y = np.meshgrid(c, c)
    q = (x * x + y * y) / (size / 2.0) ** 2
    alpha = np.where(q >= 1.0, 0.0, SNOW_ALPHA * (1.0 - q) ** 2)
    return _rgba(np.broadcast_to(np.asarray(SNOW_COLOR), (size, size, 3)), alpha)


FISH_TEX = (64, 32, 4)   # width, height, layers (fin poses) of the fish texture array
FISH_BODY = (0.95, 0.55, 0.15)
FISH_FIN = (1.0, 0.85, 0.35)


def fish_texture(width: int = FISH_TEX[0], height: int = FISH_TEX[1], poses: int = FISH_TEX[2]) -> np.ndarray:
    """(poses, height, width, 4) RGBA8: a fish seen from the side, head toward +s, one layer per
    pose of its tail fin (docs/assets.md). With (x, y) the texel centre in [-1, 1]^2 (x along s):
    the body is the ellipse ((x - 0.1) / 0.62)^2 + (y / 0.42)^2 < 1 (FISH_BODY, darker toward its
    back, y < 0 the belly); the tail the triangle behind x < -0.45 with |y - b x'| < 0.9 x',
    x' = (-0.45 - x) / 0.5 < 1, its bend b = 0.6 sin(2 pi k / poses) for pose k (FISH_FIN);
    opaque inside, alpha 0 outside; an eye (dark) at (0.5, 0.1), radius 0.08."""
    x = (np.arange(width, dtype=np.float64) + 0.5) / width * 2.0 - 1.0
    y = (np.arange(height, dtype=np.float64) + 0.5) / height * 2.0 - 1.0
    xx, yy = np.meshgrid(x, y)
    out = []
    for k in range(poses):
        body = ((xx - 0.1) / 0.62) ** 2 + (yy / 0.42) ** 2 < 1.0
        xt = (-0.45 - xx) / 0.5
        bend = 0.6 * np.sin(2.0 * np.pi * k / poses)
        tail = (xt > 0.0) & (xt < 1.0) & (np.abs(yy - bend * xt) < 0.9 * xt)
        shade = 0.75 + 0.25 * yy
        rgb = np.where(body[..., None], np.asarray(FISH_BODY) * shade[..., None], np.asarray(FISH_FIN))
        eye = (xx - 0.5) ** 2 + (yy - 0.1) ** 2 < 0.08 ** 2
        rgb = np.where(eye[..., None], 0.1, rgb)
        alpha = np.where(body | tail, 1.0, 0.0)
        out.append(_rgba(rgb, alpha))
    return np.stack(out)


def ray_texture(width: int, height: int) -> np.ndarray:
    """Sun-ray strip: light turquoise; s runs across the ray, t along it. Alpha falls toward
    the two long edges (s = 0, 1) as (4 s (1 - s))^2 and is constant along t."""
    s = (np.arange(width, dtype=np.float64) + 0.5) / width
    across = 4.0 * s * (1.0 - s)
    alpha = np.broadcast_to(across * across, (height, width))
    rgb = np.broadcast_to(np.asarray(RAY_COLOR), (height, width, 3))
    return _rgba(rgb, alpha)


@njit(cache=True)
def _trace_strands(rgba, x0, heights, half_width, shades, jitter, damping):
    """Shoot one particle per strand up from the bottom edge (row 0) and paint its path.

    A strand is a particle with horizontal position x and velocity vx, one texel up per
    step (explicit Euler, eq. 11-13 with a random force): x += vx; vx = damping*vx + jitter.
    At height y it covers texels whose centre is within the half-width, which tapers to
    35 % at the strand's top; edges bounce it back inside. Later strands paint over earlier.
    """
    h, w = rgba.shape[0], rgba.shape[1]
    for s in range(x0.shape[0]):
        x = x0[s]
        vx = 0.0
        top = min(h, int(math.ceil(heights[s])))
        for y in range(top):
            frac = y / heights[s]
            hw = half_width * (1.0 - 0.65 * frac)
            lo = max(0, int(math.floor(x - hw - 0.5)))
            hi = min(w - 1, int(math.ceil(x + hw - 0.5)))
            for i in range(lo, hi + 1):
                if abs(i + 0.5 - x) <= hw:
                    for c in range(3):
                        rgba[y, i, c] = shades[s, c]
                    rgba[y, i, 3] = 1.0
            x += vx
            vx = damping * vx + jitter[s, y]
            if x < hw:
                x = hw
                vx = abs(vx)
            elif x > w - hw:
                x = w - hw
                vx = -abs(vx)


def seaweed_texture(rng: np.random.Generator, width: int, height: int, strands: int,
                    strand_width: float, max_height: float) -> np.ndarray:
    """Seaweed: transparent, then ``strands`` particle-traced strands (see _trace_strands),
    each ``strand_width`` texels wide at its foot and between 0.55 and 1 times
    ``max_height`` texels high, in one palette shade. Transparent texels carry the
    palette's mean colour so LINEAR filtering leaves no dark fringe."""
    half = max(0.5, strand_width / 2.0)
    x0 = rng.uniform(half, max(half, width - half), size=strands)
    heights = rng.uniform(0.55, 1.0, size=strands) * max_height
    shades = SEAWEED_PALETTE[rng.integers(0, len(SEAWEED_PALETTE), size=strands)].astype(np.float64)
    jitter = rng.normal(0.0, 0.08, size=(strands, height))
    rgba = np.zeros((height, width, 4), dtype=np.float64)
    rgba[..., :3] = SEAWEED_PALETTE.mean(axis=0)
    _trace_strands(rgba, x0, np.maximum(heights, 1e-6), half, shades, jitter, 0.92)
    return to_unorm8(rgba)
