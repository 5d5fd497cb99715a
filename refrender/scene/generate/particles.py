"""Start states of the particle systems (docs/original.md sections 3 and 5): bubbles and sun rays.

Only the state at frame 0 is made here; the animation (refrender/scene/frame/animation.py)
integrates it (eq. 11-13) and respawns particles. Every column is documented in
docs/assets.md; the column names below are the contract.

Bubbles (one set, instanced at every generator): an offset from the generator in a
small sphere, a slow upward start velocity, a radius, the bubble's effective mass
(eq. 26, 27: m = rho V, V = 4/3 pi r^3) and a phase in [0, 1) saying how far through
its rise the bubble is at frame 0, so they do not all start together.

Sun rays (eq. 21, 22): a point on the water surface y = wLvlHeight, a lifetime in
frames, the visibility at frame 0, its maximum, the step of eq. 21
(maxVisibility / (2 lifetime)) and the direction the visibility moves (+1 rising,
-1 falling), so the rays start at random points of their cycle.

Marine snow (off by default, snowCount = 0): flakes uniform in the cube [-snowRadius,
snowRadius]^3 around the viewer, each with a sink-speed factor in [0.5, 1.5) and a size
factor in [0.5, 1.5); the animation moves them in closed form (frame/animation.py, snow_at).

Fish (off by default, fishCount = 0): each swims a horizontal circle around the viewer's
vertical axis; the circle's centre, radius, start angle, direction and fin-pose phase are
drawn here, and the animation moves them in closed form (frame/animation.py, fish_at).
"""

from __future__ import annotations

import math

import numpy as np

BUBBLE_RADIUS = (0.05, 0.15)  # start radius range, world units (metres)
BUBBLE_SPREAD = 0.4  # offsets lie within this radius of the generator
BUBBLE_RISE = (0.2, 0.5)  # start upward speed range, units per second
RAY_VISIBILITY = (0.25, 0.6)  # maxVisibility range

BUBBLE_COLUMNS = ("offset_x", "offset_y", "offset_z", "velocity_x", "velocity_y", "velocity_z",
                  "radius", "mass", "phase")
RAY_COLUMNS = ("x", "y", "z", "lifetime", "visibility", "max_visibility", "step", "direction")
SNOW_COLUMNS = ("x", "y", "z", "sink", "size")
SNOW_FACTOR = (0.5, 1.5)  # range of a flake's sink-speed and size factors
FISH_COLUMNS = ("centre_x", "centre_y", "centre_z", "radius", "phase", "direction", "pose_phase")
FISH_RADIUS = (4.0, 12.0)  # radius range of a fish's swimming circle, world units
FISH_DEPTH = (-12.0, 4.0)  # height range of the circles' centres (the viewer is at y = 0)


def bubble_start(cfg, rng: np.random.Generator) -> np.ndarray:
    """float32 (bubblesPerGen, 9) in BUBBLE_COLUMNS order."""
    n = cfg.bubblesPerGen
    # Offsets uniform in a ball: a direction (normalised Gaussian) times r = R u^(1/3).
    g = rng.normal(size=(n, 3))
    length = np.sqrt((g * g).sum(axis=1))
    direction = g / np.where(length > 0.0, length, 1.0)[:, None]
    r = BUBBLE_SPREAD * np.array([math.pow(u, 1.0 / 3.0) for u in rng.uniform(size=n)])
    offset = direction * r[:, None]
    velocity = np.zeros((n, 3))
    velocity[:, 1] = rng.uniform(*BUBBLE_RISE, size=n)
    radius = rng.uniform(*BUBBLE_RADIUS, size=n)
    # eq. 26, 27 with the effective density of a bubble (air plus the water it drags along):
    # air's own 1.2 kg/m^3 would give an acceleration of 8,000 m/s^2 (docs/scene.md)
    mass = cfg.bubbleDensity * (4.0 / 3.0) * math.pi * (radius * radius * radius)
    phase = rng.uniform(0.0, 1.0, size=n)
    cols = [offset, velocity, radius[:, None], mass[:, None], phase[:, None]]
    return np.concatenate(cols, axis=1).astype(np.float32)


def ray_start(cfg, rng: np.random.Generator) -> np.ndarray:
    """float32 (raysNum, 8) in RAY_COLUMNS order; x, z uniform by area within srFog."""
    n = cfg.raysNum
    r = cfg.srFog * np.sqrt(rng.uniform(size=n))
    a = rng.uniform(0.0, 2.0 * math.pi, size=n)
    x = r * np.array([math.cos(t) for t in a])
    z = r * np.array([math.sin(t) for t in a])
    y = np.full(n, cfg.wLvlHeight)
    lifetime = rng.integers(cfg.rayLifeMin, cfg.rayLifeMax + 1, size=n).astype(np.float64)
    max_vis = rng.uniform(*RAY_VISIBILITY, size=n)
    visibility = rng.uniform(size=n) * max_vis
    step = max_vis / (lifetime * 2.0)  # eq. (21)
    direction = np.where(rng.uniform(size=n) < 0.5, 1.0, -1.0)
    cols = [x, y, z, lifetime, visibility, max_vis, step, direction]
    return np.stack(cols, axis=1).astype(np.float32).reshape(n, len(RAY_COLUMNS))


def snow_start(cfg, rng: np.random.Generator) -> np.ndarray:
    """float32 (snowCount, 5) in SNOW_COLUMNS order: the position at time 0, uniform in the cube of
    half side snowRadius around the viewer, then the sink and size factors (uniform in SNOW_FACTOR)."""
    n = cfg.snowCount
    position = rng.uniform(-cfg.snowRadius, cfg.snowRadius, size=(n, 3))
    factors = rng.uniform(*SNOW_FACTOR, size=(n, 2))
    return np.concatenate([position, factors], axis=1).astype(np.float32).reshape(n, len(SNOW_COLUMNS))


def fish_start(cfg, rng: np.random.Generator) -> np.ndarray:
    """float32 (fishCount, 7) in FISH_COLUMNS order: a circle centred on the vertical axis through
    the viewer's (x, z) offset by up to 2 units, at a height in FISH_DEPTH, of a radius in
    FISH_RADIUS; the start angle in [0, 2 pi), the direction +1 or -1, the fin-pose phase in [0, 1)."""
    n = cfg.fishCount
    centre = np.stack([rng.uniform(-2.0, 2.0, size=n), rng.uniform(*FISH_DEPTH, size=n),
                       rng.uniform(-2.0, 2.0, size=n)], axis=1)
    radius = rng.uniform(*FISH_RADIUS, size=n)
    phase = rng.uniform(0.0, 2.0 * math.pi, size=n)
    direction = np.where(rng.uniform(size=n) < 0.5, 1.0, -1.0)
    pose = rng.uniform(size=n)
    cols = [centre, radius[:, None], phase[:, None], direction[:, None], pose[:, None]]
    return np.concatenate(cols, axis=1).astype(np.float32).reshape(n, len(FISH_COLUMNS))
