"""Perlin noise (docs/original.md section 3): against an independent reference implementation,
zero on the lattice, continuity, range, tiling, and the octave recurrences eq. (1), (2)."""

import math

import numpy as np
import pytest

from refrender.scene.generate import noise

# Perlin's 2002 gradient set as explicit vectors (independent of noise.grad3's bit tricks).
GRAD3 = [(1, 1, 0), (-1, 1, 0), (1, -1, 0), (-1, -1, 0), (1, 0, 1), (-1, 0, 1), (1, 0, -1), (-1, 0, -1),
         (0, 1, 1), (0, -1, 1), (0, 1, -1), (0, -1, -1), (1, 1, 0), (0, -1, 1), (-1, 1, 0), (0, -1, -1)]
GRAD2 = [(1, 1), (-1, 1), (1, -1), (-1, -1), (1, 0), (-1, 0), (0, 1), (0, -1)]


def quintic(t):
    return t ** 3 * (t * (6 * t - 15) + 10)


def reference_noise(point, perm, grads):
    """Gradient noise written out as the sum over cell corners of weight * (g . offset)."""
    dim = len(point)
    cell = [math.floor(c) for c in point]
    frac = [c - f for c, f in zip(point, cell)]
    total = 0.0
    for corner in range(2 ** dim):
        bits = [(corner >> k) & 1 for k in range(dim)]
        h = 0
        for k in range(dim):  # hash = perm[perm[perm[x] + y] + z]
            h = perm[h + (cell[k] + bits[k]) % 256]
        g = grads[h % len(grads)]
        weight = 1.0
        for k in range(dim):
            weight *= quintic(frac[k]) if bits[k] else 1.0 - quintic(frac[k])
        total += weight * sum(g[k] * (frac[k] - bits[k]) for k in range(dim))
    return total


@pytest.fixture(scope="module")
def perm():
    return noise.make_permutation(np.random.default_rng(7))


def test_permutation_is_a_repeated_permutation(perm):
    assert perm.dtype == np.int32 and perm.shape == (512,)
    assert sorted(perm[:256]) == list(range(256)) and np.array_equal(perm[:256], perm[256:])


def test_matches_reference_implementation(perm):
    rng = np.random.default_rng(1)
    for x, y, z in rng.uniform(-40, 40, size=(200, 3)):
        assert noise.perlin2(x, y, perm, 256) == pytest.approx(reference_noise((x, y), perm, GRAD2), abs=1e-12)
        assert noise.perlin3(x, y, z, perm, 256) == pytest.approx(reference_noise((x, y, z), perm, GRAD3), abs=1e-12)


def test_zero_on_lattice_points(perm):
    for x, y, z in np.random.default_rng(2).integers(-300, 300, size=(50, 3)):
        assert noise.perlin2(float(x), float(y), perm, 256) == 0.0
        assert noise.perlin3(float(x), float(y), float(z), perm, 256) == 0.0


def test_continuity_small_steps_small_changes(perm):
    # |d noise / dx| <= max|fade'| * max corner-term difference + |sum of w g| <= 1.875 * 2 * 2.45 + 1.42 < 12,
    # so a step h changes the noise by at most 12 h per axis; steps straddle cell faces on purpose.
    h = 1e-5
    rng = np.random.default_rng(3)
    starts = np.concatenate([rng.uniform(-20, 20, (200, 3)), rng.integers(-20, 20, (100, 3)) - h / 2])
    for x, y, z in starts:
        assert abs(noise.perlin2(x + h, y, perm, 256) - noise.perlin2(x, y, perm, 256)) <= 12 * h
        assert abs(noise.perlin2(x, y + h, perm, 256) - noise.perlin2(x, y, perm, 256)) <= 12 * h
        for dx, dy, dz in ((h, 0, 0), (0, h, 0), (0, 0, h)):
            step = noise.perlin3(x + dx, y + dy, z + dz, perm, 256) - noise.perlin3(x, y, z, perm, 256)
            assert abs(step) <= 12 * h


def test_range(perm):
    xs = np.linspace(-30.0, 30.0, 301) + 0.013
    grid = noise.fbm2_grid(xs, xs, perm, 1, 0.5, 1.0, 1.0, False, False)
    assert grid.min() >= -1.0 and grid.max() <= 1.0  # 2D: corner terms |g.d| <= 1 at the extreme
    assert grid.min() < -0.6 and grid.max() > 0.6  # and it does use its range
    vals = [noise.perlin3(x, y, z, perm, 256) for x, y, z in np.random.default_rng(4).uniform(-20, 20, (20000, 3))]
    assert -1.1 <= min(vals) < -0.5 and 0.5 < max(vals) <= 1.1  # improved noise peaks near 1.04


def test_octave_recurrences_as_written(perm):
    # eq. (1) f_i = f_{i-1} * (1 / persistence), eq. (2) a_i = a_{i-1} * persistence
    octaves, persistence, f0, a0 = 4, 2.9, 1.8, 0.8
    freqs, amps = [f0], [a0]
    for _ in range(octaves - 1):
        freqs.append(freqs[-1] * (1.0 / persistence))
        amps.append(amps[-1] * persistence)
    assert freqs[1] < freqs[0] and amps[1] > amps[0]  # persistence > 1: low frequencies dominate
    for x, y, z in np.random.default_rng(5).uniform(-10, 10, size=(50, 3)):
        want2 = sum(a * noise.perlin2(x * f, y * f, perm, 256) for f, a in zip(freqs, amps))
        want3 = sum(a * noise.perlin3(x * f, y * f, z * f, perm, 256) for f, a in zip(freqs, amps))
        assert noise.fbm2(x, y, perm, octaves, persistence, f0, a0, False) == pytest.approx(want2, rel=1e-12, abs=1e-12)
        assert noise.fbm3(x, y, z, perm, octaves, persistence, f0, a0, False) == pytest.approx(want3, rel=1e-12, abs=1e-12)


def test_normalised_sum_divides_by_the_amplitude_ratio(perm):
    xs = np.linspace(-3.0, 3.0, 7)
    raw = noise.fbm2_grid(xs, xs, perm, 4, 2.9, 1.8, 0.8, False, False)
    norm = noise.fbm2_grid(xs, xs, perm, 4, 2.9, 1.8, 0.8, False, True)
    np.testing.assert_allclose(norm, raw / (1 + 2.9 + 2.9 ** 2 + 2.9 ** 3), rtol=1e-12)
    pts = noise.fbm3_points(xs, xs[::-1], xs, perm, 4, 2.9, 1.8, 0.8, True)
    want = [noise.fbm3(x, y, x, perm, 4, 2.9, 1.8, 0.8, False) / 36.699 for x, y in zip(xs, xs[::-1])]
    np.testing.assert_allclose(pts, want, rtol=1e-12)


def test_tiled_noise_repeats_over_the_unit_square(perm):
    for x, y, z in np.random.default_rng(6).uniform(0, 1, size=(50, 3)):
        base = noise.fbm2(x, y, perm, 4, 0.5, 3.0, 1.0, True)
        assert noise.fbm2(x + 1.0, y, perm, 4, 0.5, 3.0, 1.0, True) == pytest.approx(base, abs=1e-9)
        assert noise.fbm2(x, y - 1.0, perm, 4, 0.5, 3.0, 1.0, True) == pytest.approx(base, abs=1e-9)
        base3 = noise.fbm3(x, y, z, perm, 3, 0.5, 2.0, 1.0, True)
        assert noise.fbm3(x, y, z + 1.0, perm, 3, 0.5, 2.0, 1.0, True) == pytest.approx(base3, abs=1e-9)
    # a texture's column "32" (one past the last, x = 1 + 0.5/32) is its column 0 again
    tex = noise.texture_noise(32, perm, 3, 4)
    assert tex.shape == (32, 32)
    scale = 1.0 / (1 + 0.5 + 0.25)
    for j in (0, 13, 31):
        y = (j + 0.5) / 32
        assert noise.fbm2(1 + 0.5 / 32, y, perm, 3, 0.5, 4.0, 1.0, True) * scale == pytest.approx(tex[j, 0], abs=1e-9)
        assert noise.fbm2(0.5 / 32, y - 1, perm, 3, 0.5, 4.0, 1.0, True) * scale == pytest.approx(tex[j, 0], abs=1e-9)
    with pytest.raises(ValueError):
        noise.texture_noise(32, perm, 2, 0)


def test_extreme_coordinates_stay_inside_the_permutation(perm):
    # beyond 2^53 a coordinate has no cell; it must not overflow into a wild index
    for x in (1e17, -3e300, float("inf"), float("nan")):
        assert noise.lattice(x, 256) == 0
        noise.perlin2(x, 0.5, perm, 256)
        noise.perlin3(0.5, x, 0.25, perm, 256)
    assert noise.lattice(-1.0, 256) == 255 and noise.lattice(513.0, 256) == 1 and noise.lattice(7.0, 5) == 2
