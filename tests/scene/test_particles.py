"""Particle start states (docs/original.md sections 3, 5): bubbles (eq. 26, 27) and sun rays (eq. 21)."""

import math

import numpy as np
import pytest

from refrender.errors import UserError
from refrender.scene.generate import particles
from refrender.scene.generate.assets import build_assets, stream
from refrender.scene.config import Config


def test_bubble_start_columns():
    cfg = Config().replace(bubblesPerGen=200)
    b = particles.bubble_start(cfg, stream(cfg.seed, "bubble_start")).astype(np.float64)
    assert b.shape == (200, len(particles.BUBBLE_COLUMNS)) == (200, 9)
    col = {name: b[:, k] for k, name in enumerate(particles.BUBBLE_COLUMNS)}
    offset = np.stack([col["offset_x"], col["offset_y"], col["offset_z"]], axis=1)
    assert np.linalg.norm(offset, axis=1).max() <= particles.BUBBLE_SPREAD + 1e-6
    assert (col["velocity_x"] == 0).all() and (col["velocity_z"] == 0).all()
    assert ((0.2 <= col["velocity_y"]) & (col["velocity_y"] <= 0.5)).all()
    r = col["radius"]
    assert ((0.05 <= r) & (r <= 0.15)).all()
    # eq. (26), (27): rho = m / V, V = 4/3 pi r^3
    np.testing.assert_allclose(col["mass"], cfg.bubbleDensity * 4 / 3 * math.pi * r ** 3, rtol=1e-5)
    assert ((0 <= col["phase"]) & (col["phase"] < 1)).all() and np.ptp(col["phase"]) > 0.5  # staggered


def test_ray_start_columns():
    cfg = Config().replace(raysNum=300, rayLifeMin=10, rayLifeMax=20)
    r = particles.ray_start(cfg, stream(cfg.seed, "ray_start")).astype(np.float64)
    assert r.shape == (300, len(particles.RAY_COLUMNS)) == (300, 8)
    col = {name: r[:, k] for k, name in enumerate(particles.RAY_COLUMNS)}
    assert (col["y"] == cfg.wLvlHeight).all()  # on the water surface
    assert (np.hypot(col["x"], col["z"]) <= cfg.srFog + 1e-4).all()
    life = col["lifetime"]
    assert (life == np.round(life)).all() and life.min() == 10 and life.max() == 20
    assert ((0 <= col["visibility"]) & (col["visibility"] <= col["max_visibility"])).all()
    np.testing.assert_allclose(col["step"], col["max_visibility"] / (life * 2), rtol=1e-6)  # eq. (21)
    assert set(np.unique(col["direction"])) == {-1.0, 1.0}


def test_empty_sets():
    cfg = Config().replace(raysNum=0, bubblesPerGen=0)
    assert particles.ray_start(cfg, stream(1, "ray_start")).shape == (0, 8)
    assert particles.bubble_start(cfg, stream(1, "bubble_start")).shape == (0, 9)


def test_lifetime_range_must_be_ordered():
    with pytest.raises(UserError, match="rayLifeMin=50 .* rayLifeMax=40"):
        build_assets(Config().replace(rayLifeMin=50, rayLifeMax=40))
