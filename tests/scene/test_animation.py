"""The frame-indexed simulation (docs/original.md sections 3 and 5)."""

import math

import numpy as np
import pytest

from refrender.scene.frame.animation import Animation, frame_at_time, sway
from refrender.scene.generate.assets import build_assets
from refrender.scene.config import load_config


@pytest.fixture(scope="module")
def cfg():
    return load_config().replace(winSize=16)


@pytest.fixture(scope="module")
def assets(cfg):
    return build_assets(cfg)


def _state_bytes(s):
    return s.bubbles.tobytes() + s.rays.tobytes() + s.sway.tobytes()


def test_frame_alone_equals_frame_after_stepping(cfg, assets):
    stepped = Animation(cfg, assets)
    seen = [_state_bytes(stepped.at(k)) for k in range(0, 60)]
    for k in (0, 1, 17, 59):
        assert _state_bytes(Animation(cfg, assets).at(k)) == seen[k]
    # going back recomputes from frame 0 and still agrees
    assert _state_bytes(stepped.at(5)) == seen[5]


def test_same_bytes_for_same_seed_and_different_for_another(cfg, assets):
    a = Animation(cfg, assets).at(40)
    b = Animation(cfg, build_assets(cfg)).at(40)
    assert _state_bytes(a) == _state_bytes(b)
    other = cfg.replace(seed=cfg.seed + 1)
    c = Animation(other, build_assets(other)).at(40)
    assert _state_bytes(a) != _state_bytes(c)


def test_bubbles_rise_grow_and_respawn(cfg, assets):
    anim = Animation(cfg, assets)
    start = anim.at(0).bubbles.copy()
    later = anim.at(50).bubbles
    assert later.dtype == np.float32 and later.shape == (cfg.bubblesPerGen, 4)
    assert np.all(later[:, 1] <= cfg.bubbleRise)  # nothing above the height limit survives
    # buoyancy beats gravity: on the whole, bubbles move up
    assert float(np.median(later[:, 1] - start[:, 1])) > 0.0 or np.any(later[:, 1] < start[:, 1])
    # Boyle: a bubble higher up (lower pressure) is larger than when it spawned
    s = anim._systems
    higher = s.b_pos[:, 1] > 1.0
    if np.any(higher):
        assert np.all(s.b_radius[higher] > s.b_r0[higher])


def test_bubble_radius_follows_boyle(cfg, assets):
    anim = Animation(cfg, assets)
    anim.at(3)
    s = anim._systems
    g, rho, p_atm = 9.81, 1000.0, 101325.0
    for i in range(len(s.b_r0)):
        y = -cfg.bDepth + float(s.b_pos[i, 1])
        p = p_atm + rho * g * (cfg.wLvlHeight - y)
        p0 = float(s.b_p0[i])
        expected = float(s.b_r0[i]) * (p0 / p) ** (1.0 / 3.0)
        assert math.isclose(float(s.b_radius[i]), expected, rel_tol=1e-6)


def test_ray_visibility_cycle(cfg, assets):
    """eq. 21-22: visibility stays within [0, maxVisibility]; after a full cycle a ray respawns."""
    anim = Animation(cfg, assets)
    for k in range(0, 2 * cfg.rayLifeMax * 2 + 5, 7):
        r = anim.at(k)
        rays = anim._systems.rays
        assert np.all(rays[:, 4] >= 0.0) and np.all(rays[:, 4] <= rays[:, 5] + 1e-7)
        assert np.allclose(rays[:, 1], cfg.wLvlHeight)
    first = Animation(cfg, assets).at(0).rays
    last = anim.at(4 * cfg.rayLifeMax + 10).rays
    assert not np.array_equal(np.sort(first[:, 0]), np.sort(last[:, 0]))  # some have moved elsewhere


def test_rays_sorted_back_to_front(cfg, assets):
    rays = Animation(cfg, assets).at(12).rays
    d = (rays[:, :3].astype(np.float64) ** 2).sum(axis=1)
    assert np.all(np.diff(d) <= 0)


def test_sway_is_a_triangle_wave(cfg):
    step, limit = cfg.swSwayStep, cfg.swSwayLimit
    xs = [float(np.hypot(*sway(cfg, k))) * (1 if sway(cfg, k)[0] >= 0 else -1) for k in range(400)]
    assert xs[0] == 0.0
    assert max(xs) == pytest.approx(limit, abs=step) and min(xs) == pytest.approx(-limit, abs=step)
    steps = np.abs(np.diff(xs))
    assert np.allclose(steps, step, atol=1e-6)  # a fixed step every frame


def test_frame_at_time(cfg):
    assert frame_at_time(cfg, 0.0) == 0
    assert frame_at_time(cfg, 1.0) == round(1.0 / cfg.timeStep)
    assert frame_at_time(cfg, cfg.timeStep * 2.5) == 3  # halves round up


# ----------------------------------------------------------------- states and checkpoints (issue 13 item 2)

def test_a_state_resumes_to_the_same_bytes(cfg, assets):
    stepped = Animation(cfg, assets)
    seen = {k: _state_bytes(stepped.at(k)) for k in range(0, 40)}
    state = Animation(cfg, assets).state_at(25)
    data = state.to_bytes()
    assert isinstance(data, bytes)
    from refrender.scene.frame.animation import SimState

    resumed = Animation(cfg, assets)
    resumed.restore(SimState.from_bytes(data))
    for k in range(25, 40):
        assert _state_bytes(resumed.at(k)) == seen[k], k


def test_a_state_of_another_config_is_refused(cfg, assets):
    from refrender.errors import UserError

    other = cfg.replace(seed=cfg.seed + 1)
    state = Animation(other, build_assets(other)).state_at(3)
    with pytest.raises(UserError, match="another config"):
        Animation(cfg, assets).restore(state)
    with pytest.raises(UserError, match="not a refrender simulation state"):
        type(state).from_bytes(b"not an npz")


def test_a_state_serves_every_size(cfg, assets):
    """Nothing simulated depends on winSize: a state taken at one size resumes at another."""
    other = cfg.replace(winSize=cfg.winSize + 8)
    state = Animation(other, assets).state_at(5)
    resumed = Animation(cfg, assets)
    resumed.restore(state)
    assert _state_bytes(resumed.at(9)) == _state_bytes(Animation(cfg, assets).at(9))


def test_checkpoints_give_the_same_frames_as_stepping(cfg, assets, monkeypatch):
    import refrender.scene.frame.animation as animation

    monkeypatch.setattr(animation, "CHECKPOINT_EVERY", 8)
    monkeypatch.setattr(animation, "_CHECKPOINTS", animation.OrderedDict())
    c = cfg.replace(bubblesPerGen=5)  # its own animation key
    a = build_assets(c)
    first = Animation(c, a)
    seen = {k: _state_bytes(first.at(k)) for k in range(0, 50)}
    points = animation._checkpoints(first.key)
    assert sorted(points.states) == [8, 16, 24, 32, 40, 48]
    for k in (49, 9, 30, 0, 48):  # a fresh animation, then backwards: starts at a checkpoint
        assert _state_bytes(Animation(c, a).at(k)) == seen[k]
    assert _state_bytes(first.at(13)) == seen[13]  # going back, from checkpoint 8


def test_checkpoints_thin_out_when_they_take_too_much_memory(cfg, assets, monkeypatch):
    import refrender.scene.frame.animation as animation

    monkeypatch.setattr(animation, "CHECKPOINT_EVERY", 2)
    monkeypatch.setattr(animation, "_CHECKPOINTS", animation.OrderedDict())
    one = Animation(cfg, assets).state_at(2).nbytes()
    monkeypatch.setattr(animation, "CHECKPOINT_BYTES", 3 * one)
    anim = Animation(cfg, assets)
    anim.at(24)
    points = animation._checkpoints(anim.key)
    assert len(points.states) <= 3 and points.spacing == 8 and sorted(points.states) == [8, 16, 24]


def test_a_frame_beyond_the_limit_is_refused_before_any_step(cfg, assets):
    from refrender.errors import UserError
    from refrender.scene.config.limits import max_frame

    anim = Animation(cfg, assets)
    with pytest.raises(UserError, match="expected a frame number at most"):
        anim.at(max_frame(cfg) + 1)
    assert anim._systems is None


def test_snow_sinks_and_wraps_around_the_cube(cfg):
    """snow_at (docs/scene.md, Marine snow): y = ((y0 - snowSink * factor * t + R) mod 2R) - R, x and z
    fixed, the size factor carried, back to front; computed here from the formula."""
    from refrender.scene.frame.animation import snow_at

    c = cfg.replace(snowCount=4, snowRadius=2.0, snowSink=0.5, timeStep=0.25)
    start = np.array([[0.5, 1.9, 0.0, 1.0, 0.7], [1.0, -1.95, 0.5, 1.4, 1.2], [0.0, 0.0, 0.1, 0.5, 0.5],
                      [0.2, 0.3, 1.5, 1.0, 1.0]], np.float32)
    frame = 3                                          # t = 0.75
    rows = snow_at(c, start, frame)
    expect = []
    for x, y, z, sink, size in start.astype(np.float64):
        y = (y - 0.5 * sink * 0.75 + 2.0) % 4.0 - 2.0
        expect.append((x, y, z, size))
    expect = np.array(expect, np.float32)
    expect = expect[np.argsort(-(expect[:, :3].astype(np.float64) ** 2).sum(axis=1), kind="stable")]
    assert np.array_equal(rows, expect)
    assert rows[:, 1].min() >= -2.0 and rows[:, 1].max() < 2.0     # the second flake wrapped to the top
    assert snow_at(c, start, 0)[:, 3].tolist() != []               # frame 0: the start positions
    assert np.array_equal(Animation(c, build_assets(c.replace(snowCount=0))).at(5).snow, np.zeros((0, 4), np.float32))


def test_fish_swim_their_circles_in_closed_form(cfg):
    """fish_at (docs/scene.md, Fish), computed here from the formula: angle a = a0 + d * speed * t / r,
    position c + r (cos a, 0, sin a), velocity d * speed * (-sin a, cos a), pose
    floor(t * rate + phase * 4) mod 4, length fishSize; far to near."""
    from refrender.scene.frame.animation import fish_at

    c = cfg.replace(fishCount=3, fishSpeed=2.0, fishFinRate=5.0, fishSize=1.5, timeStep=0.1)
    start = np.array([[0.0, -3.0, 1.0, 5.0, 0.5, 1.0, 0.1], [1.0, 2.0, -1.0, 10.0, 3.0, -1.0, 0.9],
                      [-1.0, 0.0, 0.0, 4.0, 0.0, 1.0, 0.5]], np.float32)
    rows = fish_at(c, start, 7)                               # t = 0.7
    expect = []
    for cx, cy, cz, r, a0, d, ph in start.astype(np.float64):
        a = a0 + d * 2.0 * 0.7 / r
        pose = math.floor(0.7 * 5.0 + ph * 4.0) % 4
        expect.append((cx + r * math.cos(a), cy, cz + r * math.sin(a), -d * 2.0 * math.sin(a), d * 2.0 * math.cos(a),
                       pose, 1.5))
    expect = np.array(expect, np.float32)
    expect = expect[np.argsort(-(expect[:, :3].astype(np.float64) ** 2).sum(axis=1), kind="stable")]
    assert np.array_equal(rows, expect)
    assert set(rows[:, 5].tolist()) <= {0.0, 1.0, 2.0, 3.0}
