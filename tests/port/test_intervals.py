"""The interval blend of the gpu envelope (refrender/port/intervals.py), checked against the blend
equation itself: GL 4.3 section 17.3.8 with SRC_ALPHA, ONE_MINUS_SRC_ALPHA, FUNC_ADD (tables 17.1,
17.2) is c' = c_s a_s + c_d (1 - a_s) per colour channel and a' = a_s a_s + a_d (1 - a_s) for alpha.
The test evaluates that on a dense grid of every box it draws, written here from the equation, not
from the code: the code's range must hold every grid value (sound) and the grid's extremes must come
within the grid's spacing of the code's (exact, not merely wide)."""

import numpy as np
import pytest

from refrender.port.intervals import blend_box, fold

STEPS = 41


def _grid(lo, hi):
    return np.linspace(lo, hi, STEPS)


def _equation(c_s, a_s, c_d, a_d):
    return c_s * a_s + c_d * (1.0 - a_s), a_s * a_s + a_d * (1.0 - a_s)


def _boxes(count, seed):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        pairs = np.sort(rng.uniform(0.0, 1.0, (4, 2)), axis=1)
        # some degenerate ranges and some at the ends of [0, 1]
        flat = rng.uniform(size=4) < 0.15
        pairs[flat, 1] = pairs[flat, 0]
        if rng.uniform() < 0.2:
            pairs[1] = (0.0, rng.uniform())
        if rng.uniform() < 0.2:
            pairs[3] = (rng.uniform(), 1.0)
        yield pairs


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_blend_box_is_the_exact_range_of_the_blend_equation(seed):
    for (cs, a_s, cd, ad) in _boxes(60, seed):
        c_s, a, c_d, a_d = np.meshgrid(_grid(*cs), _grid(*a_s), _grid(*cd), _grid(*ad), indexing="ij")
        colour, alpha = _equation(c_s, a, c_d, a_d)
        out_lo, out_hi = np.empty(4), np.empty(4)
        d_lo = np.array([cd[0]] * 3 + [ad[0]])
        d_hi = np.array([cd[1]] * 3 + [ad[1]])
        blend_box(d_lo, d_hi, np.array([cs[0]] * 3), np.array([cs[1]] * 3), a_s[0], a_s[1], out_lo, out_hi)
        eps = 1e-12
        assert out_lo[0] <= colour.min() + eps and colour.max() <= out_hi[0] + eps
        assert out_lo[3] <= alpha.min() + eps and alpha.max() <= out_hi[3] + eps
        # exact: the grid's extremes come within its spacing's reach of the bounds
        spacing = 2.0 / (STEPS - 1)
        assert colour.min() - out_lo[0] <= spacing and out_hi[0] - colour.max() <= spacing
        assert alpha.min() - out_lo[3] <= spacing and out_hi[3] - alpha.max() <= spacing


def test_the_alpha_minimum_lies_inside_the_source_range():
    """Over a destination alpha of 1 the blended alpha is a_s^2 + 1 - a_s, least (3/4) at a_s = 1/2:
    a range [0, 1] of a_s reaches it, neither end does (the stand-ins' corners give 1)."""
    out_lo, out_hi = np.empty(4), np.empty(4)
    one = np.ones(4)
    blend_box(one, one, np.ones(3), np.ones(3), 0.0, 1.0, out_lo, out_hi)
    assert out_lo[3] == pytest.approx(0.75) and out_hi[3] == pytest.approx(1.0)


def _stack_brute(start, layers):
    """Every composite of the layers (each (c_s range, a_s range)) over start, on a grid of each
    layer's values chosen independently, every layer rounded to UNORM8 down and up."""
    values = {(start[0], start[1])}
    for (cs, a_s) in layers:
        nxt = set()
        for c_d, a_d in values:
            for c_s in _grid(*cs)[::5]:
                for a in _grid(*a_s)[::5]:
                    colour, alpha = _equation(c_s, a, c_d / 255.0, a_d / 255.0)
                    for rc in (np.floor, np.ceil):
                        for ra in (np.floor, np.ceil):
                            nxt.add((float(rc(colour * 255.0)), float(ra(alpha * 255.0))))
        values = nxt
    return np.array(sorted(values))


@pytest.mark.parametrize("seed", [4, 5])
def test_fold_holds_every_stacked_composite_rounded_either_way(seed):
    rng = np.random.default_rng(seed)
    for _ in range(6):
        start = (float(rng.integers(0, 256)), float(rng.integers(128, 256)))
        layers = [(tuple(np.sort(rng.uniform(0, 1, 2))), tuple(np.sort(rng.uniform(0, 1, 2)))) for _ in range(3)]
        brute = _stack_brute(start, layers)
        m = len(layers)
        cs = np.array([[l[0][0]] * 3 for l in layers]), np.array([[l[0][1]] * 3 for l in layers])
        lo, hi = fold(np.array([[start[0]] * 3 + [start[1]]]), np.zeros(m, np.int64), cs[0], cs[1],
                      np.array([l[1][0] for l in layers]), np.array([l[1][1] for l in layers]))
        assert lo[0, 0] <= brute[:, 0].min() and brute[:, 0].max() <= hi[0, 0]
        assert lo[0, 3] <= brute[:, 1].min() and brute[:, 1].max() <= hi[0, 3]
        # and not wider than a few LSB beyond the brute force (the half-LSB source slack, a grid)
        assert brute[:, 0].min() - lo[0, 0] <= 6 and hi[0, 0] - brute[:, 0].max() <= 6
        assert brute[:, 1].min() - lo[0, 3] <= 6 and hi[0, 3] - brute[:, 1].max() <= 6


def test_fold_keeps_pixels_without_fragments_and_orders_layers():
    start = np.array([[10.0, 20.0, 30.0, 255.0], [200.0, 200.0, 200.0, 0.0]])
    # pixel 1: an opaque black layer, then a transparent one: order matters
    lo, hi = fold(start, np.array([1, 1]), np.zeros((2, 3)), np.zeros((2, 3)), np.array([1.0, 0.0]),
                  np.array([1.0, 0.0]))
    assert (lo[0] == start[0]).all() and (hi[0] == start[0]).all()
    assert lo[1, 0] == 0.0 and hi[1, 0] <= 2.0 and lo[1, 3] >= 253.0   # the half-LSB slack, twice


def test_blend_bounds_hold_refrenders_own_stages_and_widen_only_on_the_objects():
    """refrender's own value is one a conformant GL may give: it lies in the interval at every
    pixel; where no animated object reaches, the interval is the final pass's value alone."""
    from refrender.port import layout, variants
    from refrender.port.intervals import blend_bounds
    from refrender.port.profiles import load_profile
    from refrender.port.run import reference_image, scene_for
    from refrender.scene.config import load_config
    from refrender.scene.frame.driver import Shot

    size = 32
    scene = scene_for(load_config().replace(winSize=size))
    shot = Shot(10, 0.0, -15.0, size)
    profile = load_profile("gpu")
    snap = variants.snap_distance(profile, 4)
    offsets = variants.snap_offsets(profile.snap_shift(4), snap, profile.grid, size)
    g = scene.gbuffer(size)
    for name in ("animated/seaweed", "frame"):
        stage = layout.STAGES[name]
        lo, hi = blend_bounds(scene, g, stage, shot, profile.texel_radius, snap, offsets)
        ref = reference_image(scene, g, stage, shot).astype(np.float64)
        assert ((lo <= ref) & (ref <= hi)).all(), name
        final = reference_image(scene, g, layout.STAGES["final/all"], shot).astype(np.float64)
        untouched = (ref == final).all(axis=-1) & (hi - lo == 0).all(axis=-1)
        assert untouched.sum() > size * size // 4
        assert (hi - lo).max() > 8      # the strands' ranges are not empty
