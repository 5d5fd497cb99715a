"""The gpu envelope's texture footprints (refrender/port/footprint.py, docs/porting.md "The
envelope"): the range a LINEAR lookup takes over a box of coordinates, and the objects'
texel extremes. The expected values come from GL 4.3 eq. 8.9 written again here in numpy
(exact weights, REPEAT), sampled densely over the box."""

import numpy as np
import pytest

from refrender.port.footprint import _filtered, _texel_range


def linear(tex, s, t):
    """eq. 8.9 with REPEAT: (..., 4) float64 for arrays s, t of normalised coordinates."""
    h, w = tex.shape[:2]
    u, v = s * w - 0.5, t * h - 0.5
    i0, j0 = np.floor(u).astype(int), np.floor(v).astype(int)
    a, b = (u - i0)[..., None], (v - j0)[..., None]
    t00, t10 = tex[j0 % h, i0 % w], tex[j0 % h, (i0 + 1) % w]
    t01, t11 = tex[(j0 + 1) % h, i0 % w], tex[(j0 + 1) % h, (i0 + 1) % w]
    return (1 - a) * (1 - b) * t00 + a * (1 - b) * t10 + (1 - a) * b * t01 + a * b * t11


@pytest.mark.parametrize("span", [0.004, 0.05, 0.4, 3.0])     # magnified to minified (16 texels)
def test_linear_range_over_a_box_is_sound_and_tight(span):
    rng = np.random.default_rng(11)
    tex = rng.integers(0, 256, (16, 16, 4)).astype(np.uint8)
    lo, hi = np.zeros(4), np.zeros(4)
    for _ in range(60):
        s0, t0 = rng.uniform(-1.0, 2.0, 2)
        ds, dt = rng.uniform(0.0, span, 2)
        _texel_range(tex, s0, s0 + ds, t0, t0 + dt, lo, hi)
        s, t = np.meshgrid(np.linspace(s0, s0 + ds, 129), np.linspace(t0, t0 + dt, 129))
        values = linear(tex.astype(np.float64), s, t).reshape(-1, 4)
        assert (values.min(0) >= lo - 1e-9).all() and (values.max(0) <= hi + 1e-9).all()
        # the bound is reached: dense samples come within one sampling step's change of it
        step = 255.0 * 16 * max(ds, dt) / 128
        assert (values.min(0) - lo <= step + 1e-9).all() and (hi - values.max(0) <= step + 1e-9).all()


def test_texel_extremes_within_a_radius():
    rng = np.random.default_rng(12)
    data = rng.integers(0, 256, (1, 9, 7, 4)).astype(np.uint8)
    low, high = _filtered(data, 2, np.minimum), _filtered(data, 2, np.maximum)
    for j in range(9):
        for i in range(7):
            window = data[0, max(j - 2, 0):j + 3, max(i - 2, 0):i + 3].reshape(-1, 4)
            assert (low[0, j, i] == window.min(0)).all() and (high[0, j, i] == window.max(0)).all()
