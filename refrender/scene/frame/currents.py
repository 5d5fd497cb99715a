"""Water currents: a horizontal flow that moves the bubbles and bends the seaweed
(docs/scene.md, "Currents"; the original's future work, docs/original.md section 7).

The current is a horizontal velocity that changes with depth and time, the same at every
(x, z), so that the bubbles of every generator, which share one set of offsets (they are
instances of one particle set), drift alike:

    v(y, t) = currentSpeed * (perlin2(y * currentScale, t * currentChange),
                              perlin2(y * currentScale + 0.5, t * currentChange + 100.5))

in world units per second, with ``perlin2`` the 2D gradient noise of
refrender/scene/generate/noise.py (|perlin2| <= 1, so |v| <= currentSpeed * sqrt 2 in the
worst case) over a permutation of its own (a Generator seeded from cfg.seed with spawn
key CURRENT_KEY), in float64. A flow that depends on y alone has no divergence in the
horizontal plane: it moves water, it does not pile it up. ``currentSpeed = 0`` (the
default) turns it off, and then nothing here runs: the default scene is the original's.

- bubbles: each step adds dt * v(y, t) to the horizontal position after eq. (13), in
  float32 (v rounded to float32 once), with y the bubble's world height (-bDepth + its
  offset) and t = frame * timeStep of the frame being stepped from;
- seaweed: the tops' sway (frame/animation.sway) adds swCurrentBend * v(-swDepth, t) (a
  bend that follows the current at the planting depth), t = frame * timeStep.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from refrender.scene.generate.noise import PERM_SIZE, make_permutation, perlin2_points

CURRENT_KEY = 1003   # spawn key of the currents' Generator (the animation's are 1001, 1002)
SECOND = (0.5, 100.5)  # where the second component's noise is read, against the first's


@lru_cache(maxsize=8)
def _permutation(seed: int) -> np.ndarray:
    return make_permutation(np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(CURRENT_KEY,))))


def on(cfg) -> bool:
    return float(cfg.currentSpeed) > 0.0


def velocity(cfg, y, t: float) -> np.ndarray:
    """v(y, t) (module doc) at the heights ``y`` (world units), float64 (n, 2): x, z."""
    y = np.asarray(y, np.float64).reshape(-1)
    perm = _permutation(cfg.seed)
    a = y * float(cfg.currentScale)
    s = np.full(len(y), float(t) * float(cfg.currentChange))
    u = perlin2_points(a, s, perm, PERM_SIZE)
    w = perlin2_points(a + SECOND[0], s + SECOND[1], perm, PERM_SIZE)
    return float(cfg.currentSpeed) * np.stack([u, w], axis=1)
