"""Beyond the original, its future work (docs/original.md section 7): water currents, a reef
and a second rock shape, each off by default (docs/scene.md, "Currents", "Sea floor and rock
kinds"). Expected values come from the formulas of docs/scene.md, evaluated here with the
noise functions (tests/scene/test_noise.py checks those against Perlin's definition)."""

import math

import numpy as np
import pytest

from refrender.scene.config import Config
from refrender.scene.config.limits import step_us
from refrender.scene.frame import currents
from refrender.scene.frame.animation import Animation, sway
from refrender.scene.generate import geometry
from refrender.scene.generate.assets import build_assets, perm, sand_surface
from refrender.scene.generate.noise import fbm2_grid, make_permutation, perlin2

f32 = np.float32
SMALL = dict(winSize=16, bGenNum=1, bubblesPerGen=6, raysNum=3, rocksNum=2, sClustersNum=1, swNum=2, sandGrid=16)


def flow(cfg, y, t):
    """docs/scene.md's v(y, t), from perlin2 at its two points, float64."""
    p = make_permutation(np.random.default_rng(np.random.SeedSequence(cfg.seed, spawn_key=(1003,))))
    a, s = y * cfg.currentScale, t * cfg.currentChange
    return cfg.currentSpeed * np.array([perlin2(a, s, p, 256), perlin2(a + 0.5, s + 100.5, p, 256)])


def test_the_defaults_are_the_originals():
    cfg = Config()
    assert cfg.currentSpeed == 0.0 and cfg.reefHeight == 0.0 and cfg.rockSpire == 0.0
    assert not currents.on(cfg)


def test_the_current_is_the_formula_and_bounded():
    cfg = Config(currentSpeed=2.0, currentScale=0.07, currentChange=0.3)
    ys = np.linspace(-60.0, 10.0, 41)
    for t in (0.0, 0.04, 3.7, 120.0):
        v = currents.velocity(cfg, ys, t)
        assert v.shape == (41, 2) and v.dtype == np.float64
        assert np.array_equal(v, np.array([flow(cfg, y, t) for y in ys]))
        assert np.all(np.abs(v) <= cfg.currentSpeed)
    assert np.abs(currents.velocity(cfg, ys, 3.7)).max() > 0.1 * cfg.currentSpeed   # it does move
    assert not np.array_equal(currents.velocity(cfg, ys, 3.7), currents.velocity(cfg.replace(seed=cfg.seed + 1), ys, 3.7))


def test_a_current_carries_each_bubble_by_dt_times_v_after_eq_13():
    off = Config(**SMALL, bubbleRise=1000.0)
    on = off.replace(currentSpeed=3.0)
    a_off, a_on = Animation(off, build_assets(off)), Animation(on, build_assets(on))
    s0 = a_off.state_at(0).arrays
    dt = f32(off.timeStep)
    for k in range(3):
        before_on = a_on.state_at(k).arrays
        after_off_from_on = before_on["b_pos"] + dt * before_on["b_vel"]          # eq. (13), float32
        v = np.array([flow(on, -on.bDepth + float(y), k * on.timeStep) for y in before_on["b_pos"][:, 1]])
        expected = after_off_from_on.copy()
        expected[:, 0] += dt * v[:, 0].astype(f32)
        expected[:, 2] += dt * v[:, 1].astype(f32)
        assert np.array_equal(a_on.state_at(k + 1).arrays["b_pos"], expected)
    assert np.array_equal(a_off.state_at(0).arrays["b_pos"], s0["b_pos"])
    # the current moved them: after 3 frames the horizontal positions differ, the heights do not
    p_off, p_on = a_off.state_at(3).arrays["b_pos"], a_on.state_at(3).arrays["b_pos"]
    assert not np.array_equal(p_off[:, [0, 2]], p_on[:, [0, 2]]) and np.array_equal(p_off[:, 1], p_on[:, 1])


def test_the_seaweed_bends_with_the_current_at_its_depth():
    off = Config(**SMALL)
    on = off.replace(currentSpeed=1.5, swCurrentBend=0.8)
    for k in (0, 7, 60, 333):
        tri = sway(off, k).astype(np.float64)   # the triangle wave alone (test_animation.py)
        step, limit = off.swSwayStep, off.swSwayLimit
        half = max(1, math.ceil(limit / step))
        p = k % (4 * half)
        d = step * (p if p <= half else (2 * half - p if p <= 3 * half else p - 4 * half))
        dx, dz = d * math.cos(math.radians(30.0)), d * math.sin(math.radians(30.0))
        assert np.array_equal(tri, np.array([dx, dz], f32).astype(np.float64))
        v = flow(on, -on.swDepth, k * on.timeStep)
        assert np.array_equal(sway(on, k), np.array([dx + 0.8 * v[0], dz + 0.8 * v[1]], f32))


def test_currents_change_the_animation_key_and_cost_steps():
    off = Config(**SMALL)
    on = off.replace(currentSpeed=1.0)
    assert Animation(off, build_assets(off)).key != Animation(on, build_assets(on)).key
    assert step_us(on) >= step_us(off)


def test_the_reef_adds_ridges_of_its_own_noise_only_when_asked():
    base = Config(**SMALL)
    reef = base.replace(reefHeight=5.0, reefScale=20.0)
    sand = sand_surface(base)
    with_reef = sand_surface(reef)
    u = sand.coords / 20.0
    n = fbm2_grid(u, u, perm(reef.seed, "reef"), 2, 0.5, 1.0, 1.0, False, True)
    ridge = (1.0 - np.minimum(1.0, np.abs(n) / 0.25)) ** 2
    plain = -base.sDepth + base.spHeighConst * fbm2_grid(sand.coords / base.sandNoiseScale, sand.coords / base.sandNoiseScale,
                                                         perm(base.seed, "sand_height"), base.spOctaves, base.spPersist,
                                                         base.spFreq, base.spAmpl, False, True)
    assert np.array_equal(with_reef.heights, (plain + 5.0 * ridge).astype(f32))
    rise = with_reef.heights.astype(np.float64) - sand.heights
    assert rise.min() >= -1e-5 and rise.max() <= 5.0 + 1e-5 and (rise > 1.0).any() and (rise < 1e-6).any()


def test_a_spire_draws_the_top_up_and_leaves_the_rim():
    dome = Config(**SMALL)
    spire = dome.replace(rockSpire=1.5)
    p = perm(dome.seed, "rock_mesh")
    a, ia = geometry.rock_template(dome, p)
    b, ib = geometry.rock_template(spire, p)
    assert np.array_equal(ia, ib) and np.array_equal(a[:, [0, 2]], b[:, [0, 2]])   # the same footprint
    (centre,) = np.flatnonzero((a[:, 0] == 0) & (a[:, 2] == 0))   # the top: dome = 1, so 1 + 1.5 times as high
    assert math.isclose(b[centre, 1], a[centre, 1] * 2.5, rel_tol=1e-6)
    rim = np.isclose(a[:, 1], 0.0)
    assert np.array_equal(b[rim, 1], a[rim, 1])
    assert (b[:, 1] >= a[:, 1]).all() and b[:, 1].max() > a[:, 1].max() * 1.5


@pytest.mark.parametrize("keyword,value", [("currentSpeed", 100.0), ("reefHeight", 1000.0), ("rockSpire", 100.0)])
def test_each_keyword_at_its_limit_builds(keyword, value):
    cfg = Config(**SMALL, **{keyword: value})
    assets = build_assets(cfg)
    Animation(cfg, assets).at(5)
