"""The animation: bubbles, sun rays and seaweed, frame-indexed (SCENE.md sections 3 and 5).

Time is ``frame * timeStep``; nothing reads the wall clock. ``Animation.at(k)``
returns the state of frame k: it steps the particle systems from frame 0 (or
from the last frame it computed, when that is earlier), with the same step
function either way, so frame k is the same whether rendered alone or after
frames 0..k-1 (tests/scene/test_animation.py checks both).

Bubbles (eq. 5, 6, 11-13, 23, 26, 27): forces gravity m g, buoyancy V rho g and a
linear drag -c m v (an affector of our own: without it buoyancy would accelerate
a bubble without bound), plus Brownian jitter of the horizontal velocity.
Explicit Euler, the position step using the old velocity (eq. 13). The radius
follows Boyle's law for the ideal gas of eq. 23 at constant temperature: with
pressure p = p_atm + rho g (depth below the surface), r = r0 (p0 / p)^(1/3). A
bubble rising above bubbleRise respawns at its generator.

Sun rays (eq. 21, 22): the visibility rises by ``step`` up to maxVisibility, falls
back to zero, then the ray respawns elsewhere with a new lifetime.

Seaweed: the top vertices move by swSwayStep every frame until they pass
swSwayLimit, then turn back (a triangle wave of the frame number).

Random draws for jitter and respawns come from two Generators seeded from
cfg.seed with spawn keys of their own, consumed in particle order each frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from refrender.scene import particles

GRAVITY = 9.81  # m/s^2 (eq. 5)
WATER_DENSITY = 1000.0  # kg/m^3 (eq. 6)
P_ATM = 101325.0  # Pa at the water surface
SWAY_ANGLE = math.radians(30.0)  # direction of the sway in the xz plane

# spawn keys of the animation's Generators (the assets use others)
_BUBBLE_KEY, _RAY_KEY = 1001, 1002

f32 = np.float32


@dataclass
class FrameState:
    """What the animated pass draws at one frame (all float32)."""

    frame: int
    bubbles: np.ndarray  # (bubblesPerGen, 4): offset xyz from the generator, radius
    rays: np.ndarray  # (raysNum, 4): position xyz, visibility (back to front)
    sway: np.ndarray  # (2,): dx, dz of the seaweed's top vertices


class _Systems:
    """Mutable particle state, stepped one frame at a time."""

    def __init__(self, cfg, assets):
        self.cfg = cfg
        self.frame = 0
        self.bubble_rng = np.random.default_rng(np.random.SeedSequence(cfg.seed, spawn_key=(_BUBBLE_KEY,)))
        self.ray_rng = np.random.default_rng(np.random.SeedSequence(cfg.seed, spawn_key=(_RAY_KEY,)))
        b = assets.buffers["bubble_start"].astype(np.float32)
        self.b_pos = b[:, 0:3].copy()
        # 'phase': how far through its rise the bubble is at frame 0
        self.b_pos[:, 1] += b[:, 8] * f32(cfg.bubbleRise)
        self.b_vel = b[:, 3:6].copy()
        self.b_r0 = b[:, 6].copy()
        self.b_mass = b[:, 7].copy()
        self.b_p0 = self._pressure(np.zeros_like(self.b_r0))
        self.b_radius = self._radius(self.b_pos[:, 1])
        r = assets.buffers["ray_start"].astype(np.float32)
        self.rays = r.copy()

    # --- bubbles ---
    def _pressure(self, offset_y):
        """p = p_atm + rho g depth, depth of the bubble below the surface y = wLvlHeight."""
        cfg = self.cfg
        depth = np.float64(cfg.wLvlHeight) - (np.float64(-cfg.bDepth) + offset_y.astype(np.float64))
        return P_ATM + WATER_DENSITY * GRAVITY * np.maximum(depth, 0.0)

    def _radius(self, offset_y):
        ratio = self.b_p0 / self._pressure(offset_y)
        return (self.b_r0 * np.array([math.pow(q, 1.0 / 3.0) for q in ratio])).astype(np.float32)

    def _step_bubbles(self):
        cfg = self.cfg
        dt = f32(cfg.timeStep)
        n = len(self.b_r0)
        if n == 0:
            return
        # a = F / m (eq. 12) with F = V rho g - m g (eq. 5, 6) - c m v (drag)
        r = self.b_radius
        volume = f32(4.0 / 3.0 * math.pi) * (r * r * r)
        buoy = (volume * f32(WATER_DENSITY) / self.b_mass - f32(1.0)) * f32(GRAVITY)
        acc = -f32(cfg.bubbleDrag) * self.b_vel
        acc[:, 1] += buoy
        jitter = self.bubble_rng.standard_normal((n, 2)).astype(np.float32)
        kick = f32(cfg.bubbleJitter) * f32(math.sqrt(cfg.timeStep))
        new_pos = self.b_pos + dt * self.b_vel  # eq. (13): the old velocity
        self.b_vel = self.b_vel + dt * acc  # eq. (11, 12)
        self.b_vel[:, 0] += kick * jitter[:, 0]
        self.b_vel[:, 2] += kick * jitter[:, 1]
        self.b_pos = new_pos
        gone = np.flatnonzero(self.b_pos[:, 1] > f32(cfg.bubbleRise))
        if len(gone):
            fresh = particles.bubble_start(cfg.replace(bubblesPerGen=len(gone)), self.bubble_rng)
            self.b_pos[gone] = fresh[:, 0:3]
            self.b_vel[gone] = fresh[:, 3:6]
            self.b_r0[gone] = fresh[:, 6]
            self.b_mass[gone] = fresh[:, 7]
            self.b_p0[gone] = self._pressure(fresh[:, 1])
        self.b_radius = self._radius(self.b_pos[:, 1])

    # --- rays ---
    def _step_rays(self):
        r = self.rays
        if len(r) == 0:
            return
        vis, vmax, step, direction = 4, 5, 6, 7
        r[:, vis] += r[:, direction] * r[:, step]  # eq. (22)
        top = r[:, vis] >= r[:, vmax]
        r[top, vis] = r[top, vmax]
        r[top, direction] = f32(-1.0)
        gone = np.flatnonzero(r[:, vis] <= f32(0.0))
        if len(gone):
            fresh = particles.ray_start(self.cfg.replace(raysNum=len(gone)), self.ray_rng)
            fresh[:, vis] = f32(0.0)
            fresh[:, direction] = f32(1.0)
            r[gone] = fresh

    def step(self):
        self._step_bubbles()
        self._step_rays()
        self.frame += 1


def frame_at_time(cfg, t: float) -> int:
    """The frame shown at simulated time t: the nearest one (halves round up)."""
    return max(0, int(math.floor(t / float(cfg.timeStep) + 0.5)))


def sway(cfg, frame: int) -> np.ndarray:
    """Offset of the seaweed's top vertices: +swSwayStep per frame up to the limit, then back."""
    step, limit = float(cfg.swSwayStep), float(cfg.swSwayLimit)
    if step <= 0.0 or limit <= 0.0:
        return np.zeros(2, np.float32)
    half = max(1, math.ceil(limit / step))  # frames from 0 to the limit
    p = frame % (4 * half)
    k = p if p <= half else (2 * half - p if p <= 3 * half else p - 4 * half)
    d = step * k
    return np.array([d * math.cos(SWAY_ANGLE), d * math.sin(SWAY_ANGLE)], np.float32)


class Animation:
    """Frame-indexed simulation of the scene's moving parts."""

    def __init__(self, cfg, assets):
        self.cfg = cfg
        self.assets = assets
        self._systems = None

    def at(self, frame: int) -> FrameState:
        frame = int(frame)
        if frame < 0:
            raise ValueError(f"frame must be >= 0, got {frame}")
        if self._systems is None or self._systems.frame > frame:
            self._systems = _Systems(self.cfg, self.assets)
        s = self._systems
        while s.frame < frame:
            s.step()
        bubbles = np.concatenate([s.b_pos, s.b_radius[:, None]], axis=1).astype(np.float32)
        rays = s.rays[:, [0, 1, 2, 4]].copy()
        # back to front: the viewer is at the origin, so distance does not depend on the camera
        d = (rays[:, 0:3].astype(np.float64) ** 2).sum(axis=1)
        rays = rays[np.argsort(-d, kind="stable")]
        return FrameState(frame, bubbles, rays, sway(self.cfg, frame))
