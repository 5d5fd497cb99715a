"""The animation: bubbles, sun rays and seaweed, frame-indexed (docs/original.md sections 3 and 5).

Time is ``frame * timeStep``; nothing reads the wall clock. ``Animation.at(k)``
returns what frame k draws: it steps the particle systems from the nearest state
it has at or before k (frame 0, the last frame computed, or a checkpoint), with
the same step function whatever the start, so frame k is the same whether
rendered alone or after frames 0..k-1 (tests/scene/test_animation.py checks it).
The particle systems have no closed form (the respawns draw from one Generator in
particle order), so the first visit of frame k costs k steps; later visits, and
other Animations of the same config in the process, start from a checkpoint
(CHECKPOINT_EVERY frames apart). ``state_at(k)`` gives the whole simulation state
at frame k as a ``SimState``, which ``to_bytes``/``from_bytes`` serialise and
``Animation.restore`` resumes from: a task that renders frames k..k+n starts
there without replaying frames 0..k-1 (docs/scene.md, "Animation").
refrender.scene.config.limits bounds k (the work of the first visit).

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

Marine snow (off by default, snowCount = 0): flakes sinking through a cube of water
around the viewer, in closed form (``snow_at``): no state, so any frame costs the same.

Fish (off by default, fishCount = 0): each swims a horizontal circle at a constant speed,
its fins cycling through the texture array's poses, in closed form (``fish_at``).

Currents (off by default, currentSpeed = 0): a horizontal flow of depth and time that
carries the bubbles and bends the seaweed (frame/currents.py).

Random draws for jitter and respawns come from two Generators seeded from
cfg.seed with spawn keys of their own, consumed in particle order each frame.
"""

from __future__ import annotations

import hashlib
import io
import json
import math
import zipfile
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from refrender.errors import UserError
from refrender.scene.frame import currents
from refrender.scene.generate import particles

GRAVITY = 9.81  # m/s^2 (eq. 5)
WATER_DENSITY = 1000.0  # kg/m^3 (eq. 6)
P_ATM = 101325.0  # Pa at the water surface
SWAY_ANGLE = math.radians(30.0)  # direction of the sway in the xz plane

# spawn keys of the animation's Generators (the assets use others)
_BUBBLE_KEY, _RAY_KEY = 1001, 1002

CHECKPOINT_EVERY = 1024  # frames between checkpoints, at first (doubled when they take too much memory)
CHECKPOINT_BYTES = 256 * 2 ** 20  # memory the checkpoints of one animation may take
CHECKPOINT_CONFIGS = 4  # animations (configs) whose checkpoints the process keeps

f32 = np.float32

# The arrays of a SimState, in this order: (name, columns or 0 for a vector)
STATE_ARRAYS = (("b_pos", 3), ("b_vel", 3), ("b_r0", 0), ("b_mass", 0), ("b_p0", 0), ("b_radius", 0),
                ("rays", len(particles.RAY_COLUMNS)))


@dataclass
class FrameState:
    """What the animated pass draws at one frame (all float32)."""

    frame: int
    bubbles: np.ndarray  # (bubblesPerGen, 4): offset xyz from the generator, radius
    rays: np.ndarray  # (raysNum, 4): position xyz, visibility (back to front)
    sway: np.ndarray  # (2,): dx, dz of the seaweed's top vertices
    snow: np.ndarray  # (snowCount, 4): flake position xyz, size factor (back to front)
    fish: np.ndarray  # (fishCount, 7): position xyz, velocity x z, fin pose (layer), length (back to front)


@dataclass(frozen=True)
class SimState:
    """The whole simulation at the start of one frame: every particle array and both
    Generators' states. ``key`` names the animation it belongs to (the config's digest,
    winSize aside, and the start buffers), so that a state is never resumed by another scene."""

    frame: int
    key: str
    arrays: dict  # STATE_ARRAYS name -> array (copies, never shared with live state)
    rngs: tuple  # (bubble Generator state, ray Generator state): numpy bit_generator.state dicts

    def nbytes(self) -> int:
        return sum(a.nbytes for a in self.arrays.values())

    def to_bytes(self) -> bytes:
        """An .npz (no pickle): the arrays plus a JSON header with frame, key and Generator states."""
        header = json.dumps({"frame": self.frame, "key": self.key, "rngs": list(self.rngs)})
        buf = io.BytesIO()
        np.savez(buf, header=np.frombuffer(header.encode("utf-8"), np.uint8), **self.arrays)
        return buf.getvalue()

    @classmethod
    def from_bytes(cls, data: bytes) -> "SimState":
        try:
            with np.load(io.BytesIO(data), allow_pickle=False) as npz:
                header = json.loads(npz["header"].tobytes().decode("utf-8"))
                arrays = {name: npz[name] for name, _ in STATE_ARRAYS}
            return cls(int(header["frame"]), str(header["key"]), arrays, tuple(header["rngs"]))
        except (OSError, EOFError, ValueError, KeyError, TypeError, zipfile.BadZipFile) as exc:
            raise UserError(f"SimState.from_bytes: not a refrender simulation state ({exc})") from None


class _Count:
    """The config as the particle generators see it, with one count changed (for respawns):
    a view, because building a Config per frame would validate every keyword again."""

    def __init__(self, cfg, **counts):
        self._cfg = cfg
        self.__dict__.update(counts)

    def __getattr__(self, name):
        return getattr(self._cfg, name)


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

    # --- state ---
    def snapshot(self, key: str) -> SimState:
        arrays = {name: getattr(self, name).copy() for name, _ in STATE_ARRAYS}
        return SimState(self.frame, key, arrays, (self.bubble_rng.bit_generator.state,
                                                  self.ray_rng.bit_generator.state))

    def restore(self, state: SimState) -> None:
        for name, _ in STATE_ARRAYS:
            setattr(self, name, np.array(state.arrays[name], copy=True))
        self.bubble_rng.bit_generator.state = state.rngs[0]
        self.ray_rng.bit_generator.state = state.rngs[1]
        self.frame = state.frame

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
        if currents.on(cfg):  # the current carries the bubble (frame/currents.py)
            t = self.frame * float(cfg.timeStep)
            v = currents.velocity(cfg, -float(cfg.bDepth) + self.b_pos[:, 1].astype(np.float64), t).astype(np.float32)
            new_pos[:, 0] += dt * v[:, 0]
            new_pos[:, 2] += dt * v[:, 1]
        self.b_vel = self.b_vel + dt * acc  # eq. (11, 12)
        self.b_vel[:, 0] += kick * jitter[:, 0]
        self.b_vel[:, 2] += kick * jitter[:, 1]
        self.b_pos = new_pos
        gone = np.flatnonzero(self.b_pos[:, 1] > f32(cfg.bubbleRise))
        if len(gone):
            fresh = particles.bubble_start(_Count(cfg, bubblesPerGen=len(gone)), self.bubble_rng)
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
            fresh = particles.ray_start(_Count(self.cfg, raysNum=len(gone)), self.ray_rng)
            fresh[:, vis] = f32(0.0)
            fresh[:, direction] = f32(1.0)
            r[gone] = fresh

    def step(self):
        self._step_bubbles()
        self._step_rays()
        self.frame += 1



def snow_at(cfg, start: np.ndarray, frame: int) -> np.ndarray:
    """The marine snow at a frame: float32 (snowCount, 4), position xyz and size factor, back to
    front. Each flake sinks at snowSink times its factor and wraps around the cube of half side
    R = snowRadius: y = ((y0 - sink t + R) mod 2R) - R at t = frame * timeStep, in float64 and
    rounded once (Python's modulo: the result has the divisor's sign, so it lies in [0, 2R))."""
    t = frame * float(cfg.timeStep)
    r = float(cfg.snowRadius)
    p = start[:, 0:3].astype(np.float64)
    sink = float(cfg.snowSink) * start[:, 3].astype(np.float64)
    p[:, 1] = np.mod(p[:, 1] - sink * t + r, 2.0 * r) - r
    rows = np.concatenate([p, start[:, 4:5].astype(np.float64)], axis=1).astype(np.float32)
    # back to front, as the rays: the viewer is at the origin, so the order does not depend on the camera
    d = (rows[:, 0:3].astype(np.float64) ** 2).sum(axis=1)
    return rows[np.argsort(-d, kind="stable")]


FISH_POSES = 4   # layers of the fish texture (textures.FISH_TEX)


def fish_at(cfg, start: np.ndarray, frame: int) -> np.ndarray:
    """The fish at a frame: float32 (fishCount, 7), back to front: position xyz, velocity x and z,
    fin pose, length. At t = frame * timeStep (float64) a fish of circle centre c, radius r, start
    angle a0 and direction d (particles.fish_start) is at angle a = a0 + d * fishSpeed * t / r:
    position c + r (cos a, 0, sin a), velocity d * fishSpeed * (-sin a, cos a); its fin pose is
    floor(t * fishFinRate + pose_phase * 4) mod 4, the texture array's layer; each value rounded
    to float32 once."""
    t = frame * float(cfg.timeStep)
    s = start.astype(np.float64)
    centre, r, a0, d, pose = s[:, 0:3], s[:, 3], s[:, 4], s[:, 5], s[:, 6]
    a = a0 + d * float(cfg.fishSpeed) * t / r
    cos_a = np.array([math.cos(v) for v in a])
    sin_a = np.array([math.sin(v) for v in a])
    rows = np.zeros((len(s), 7))
    rows[:, 0] = centre[:, 0] + r * cos_a
    rows[:, 1] = centre[:, 1]
    rows[:, 2] = centre[:, 2] + r * sin_a
    rows[:, 3] = -d * float(cfg.fishSpeed) * sin_a
    rows[:, 4] = d * float(cfg.fishSpeed) * cos_a
    rows[:, 5] = np.mod(np.floor(t * float(cfg.fishFinRate) + pose * FISH_POSES), FISH_POSES)
    rows[:, 6] = float(cfg.fishSize)
    rows = rows.astype(np.float32)
    d2 = (rows[:, 0:3].astype(np.float64) ** 2).sum(axis=1)
    return rows[np.argsort(-d2, kind="stable")]


def frame_at_time(cfg, t: float) -> int:
    """The frame shown at simulated time t: the nearest one (halves round up). UserError
    where no frame is meant (timeStep 0) or the frame is beyond any that can be reached."""
    from refrender.scene.config.limits import MAX_FRAME

    if float(cfg.timeStep) == 0.0:
        raise UserError(f"--time {t:g}: timeStep is 0, so every frame is at time 0; give --frame instead")
    k = t / float(cfg.timeStep) + 0.5
    if not k < MAX_FRAME + 1:  # also inf and NaN
        raise UserError(f"--time {t:g}: frame {k:.6g} (time / timeStep={cfg.timeStep!r}) is beyond the "
                        f"last frame refrender simulates, {MAX_FRAME:,}")
    return max(0, int(math.floor(k)))


def sway(cfg, frame: int) -> np.ndarray:
    """Offset of the seaweed's top vertices: +swSwayStep per frame up to the limit, then back;
    with a current, plus swCurrentBend times the current at the planting depth
    (frame/currents.py), summed in float64 and rounded once."""
    step, limit = float(cfg.swSwayStep), float(cfg.swSwayLimit)
    dx = dz = 0.0
    if step > 0.0 and limit > 0.0:
        half = max(1, math.ceil(limit / step))  # frames from 0 to the limit
        p = frame % (4 * half)
        k = p if p <= half else (2 * half - p if p <= 3 * half else p - 4 * half)
        d = step * k
        dx, dz = d * math.cos(SWAY_ANGLE), d * math.sin(SWAY_ANGLE)
    if currents.on(cfg):
        v = currents.velocity(cfg, [-float(cfg.swDepth)], frame * float(cfg.timeStep))[0]
        dx, dz = dx + float(cfg.swCurrentBend) * v[0], dz + float(cfg.swCurrentBend) * v[1]
    return np.array([dx, dz], np.float32)


class _Checkpoints:
    """SimStates of one animation every ``spacing`` frames; the spacing doubles (every other
    checkpoint dropped) when they would take more than CHECKPOINT_BYTES."""

    def __init__(self):
        self.spacing = CHECKPOINT_EVERY
        self.states: dict[int, SimState] = {}

    def add(self, state: SimState, force: bool = False) -> None:
        if state.frame == 0 or (state.frame % self.spacing and not force):
            return
        self.states[state.frame] = state
        while len(self.states) > 1 and sum(s.nbytes() for s in self.states.values()) > CHECKPOINT_BYTES:
            self.spacing *= 2
            self.states = {k: s for k, s in self.states.items() if k % self.spacing == 0}

    def before(self, frame: int) -> SimState | None:
        """The latest checkpoint at or before frame, or None."""
        best = max((k for k in self.states if k <= frame), default=None)
        return None if best is None else self.states[best]


_CHECKPOINTS: OrderedDict[str, _Checkpoints] = OrderedDict()  # animation key -> its checkpoints


def _checkpoints(key: str) -> _Checkpoints:
    """The process's checkpoints of one animation (the CHECKPOINT_CONFIGS most recently used)."""
    if key in _CHECKPOINTS:
        _CHECKPOINTS.move_to_end(key)
    else:
        _CHECKPOINTS[key] = _Checkpoints()
        while len(_CHECKPOINTS) > CHECKPOINT_CONFIGS:
            _CHECKPOINTS.popitem(last=False)
    return _CHECKPOINTS[key]


def _simulated_config(cfg):
    """The config as the simulation sees it: the size at its default, since nothing simulated
    depends on it, so that one state (and the checkpoints) serve renders at every size."""
    from refrender.scene.config import BY_NAME

    default = BY_NAME["winSize"].default
    return cfg if cfg.winSize == default else cfg.replace(winSize=default)


class Animation:
    """Frame-indexed simulation of the scene's moving parts."""

    def __init__(self, cfg, assets):
        self.cfg = cfg
        self.assets = assets
        self._systems = None
        h = hashlib.sha256(_simulated_config(cfg).digest().encode())
        for name in ("bubble_start", "ray_start", "snow_start", "fish_start"):  # all the animation reads of the assets
            h.update(np.ascontiguousarray(assets.buffers[name]).tobytes())
        self.key = h.hexdigest()

    def _advance(self, frame: int) -> _Systems:
        """The live systems at the start of ``frame``, stepped from the nearest state before it."""
        from refrender.scene.config.limits import check_frame

        frame = int(frame)
        if frame < 0:
            raise ValueError(f"frame must be >= 0, got {frame}")
        check_frame(self.cfg, frame, f"frame {frame:,}")
        points = _checkpoints(self.key)
        s = self._systems
        nearest = points.before(frame)
        if s is None or s.frame > frame or (nearest is not None and nearest.frame > s.frame):
            s = self._systems = _Systems(self.cfg, self.assets)
            if nearest is not None:
                s.restore(nearest)
        while s.frame < frame:
            s.step()
            if s.frame % points.spacing == 0:
                points.add(s.snapshot(self.key))
        return s

    def state_at(self, frame: int) -> SimState:
        """The simulation state at the start of ``frame`` (before it is drawn): serialise it
        with ``to_bytes`` and resume from it with ``restore`` (here or in another process)."""
        return self._advance(frame).snapshot(self.key)

    def restore(self, state: SimState) -> None:
        """Resume from a state of this animation (UserError for another config's state)."""
        if state.key != self.key:
            raise UserError(f"Animation.restore: the state (frame {state.frame}) belongs to another config "
                            "or other start buffers")
        self._systems = _Systems(self.cfg, self.assets)
        self._systems.restore(state)
        _checkpoints(self.key).add(state, force=True)

    def at(self, frame: int) -> FrameState:
        s = self._advance(frame)
        bubbles = np.concatenate([s.b_pos, s.b_radius[:, None]], axis=1).astype(np.float32)
        rays = s.rays[:, [0, 1, 2, 4]].copy()
        # back to front: the viewer is at the origin, so distance does not depend on the camera
        d = (rays[:, 0:3].astype(np.float64) ** 2).sum(axis=1)
        rays = rays[np.argsort(-d, kind="stable")]
        return FrameState(int(frame), bubbles, rays, sway(self.cfg, int(frame)),
                          snow_at(self.cfg, self.assets.buffers["snow_start"], int(frame)),
                          fish_at(self.cfg, self.assets.buffers["fish_start"], int(frame)))
