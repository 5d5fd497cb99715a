"""Tileable Voronoi (docs/original.md eq. 4): k-d tree = brute force = an independent numpy
evaluation, seamless tiling, and the caustic mapping at chosen texels."""

import numpy as np
import pytest

from refrender.scene.generate import voronoi


def numpy_f1_f2(points, whd):
    """Independent: every texel centre to every generator by eq. (4), sorted."""
    c = np.arange(whd) + 0.5
    k, j, i = np.meshgrid(c, c, c, indexing="ij")
    texel = np.stack([i, j, k], axis=-1)[..., None, :]  # (whd, whd, whd, 1, 3), (x, y, z)
    diff = np.abs(texel - points[None, None, None])
    diff = np.minimum(diff, whd - diff)
    d = np.sort(np.sqrt((diff ** 2).sum(axis=-1)), axis=-1)
    return d[..., 0], (d[..., 1] if len(points) > 1 else np.full(d.shape[:3], np.inf))


@pytest.mark.parametrize("whd,count,seed", [(8, 5, 0), (12, 3, 1), (20, 70, 2), (16, 1, 3), (9, 2, 4), (32, 70, 5), (13, 900, 6)])
def test_kd_tree_equals_brute_force_and_numpy(whd, count, seed):
    points = voronoi.voronoi_points(np.random.default_rng(seed), count, whd)
    f1, f2 = voronoi.voronoi_f1_f2(points, whd)
    b1, b2 = voronoi.voronoi_f1_f2_brute(points, whd)
    assert np.array_equal(f1, b1) and np.array_equal(f2, b2)  # same arithmetic: same bits
    n1, n2 = numpy_f1_f2(points, whd)
    np.testing.assert_allclose(f1, n1, rtol=0, atol=1e-12)
    np.testing.assert_allclose(f2, n2, rtol=0, atol=1e-12)


def test_texture_from_brute_force_has_the_same_bytes():
    a = voronoi.caustics_texture(np.random.default_rng(9), 24, 40)
    b = voronoi.caustics_texture(np.random.default_rng(9), 24, 40, brute=True)
    assert a.shape == (24, 24, 24, 4) and a.dtype == np.uint8
    assert np.array_equal(a, b)
    assert (a[..., :3] == 255).all()


def test_tiles_seamlessly_across_every_face():
    whd = 16
    points = voronoi.voronoi_points(np.random.default_rng(11), 30, whd)
    f1, f2 = voronoi.voronoi_f1_f2(points, whd)
    # F1 and F2 are 1-Lipschitz; texel 0 and texel whd-1 are 1 apart on the torus.
    for f in (f1, f2):
        for axis in range(3):
            seam = np.abs(np.take(f, 0, axis=axis) - np.take(f, whd - 1, axis=axis))
            assert seam.max() <= 1.0 + 1e-12
            assert np.abs(np.diff(f, axis=axis)).max() <= 1.0 + 1e-12
    # Moving every generator by whole texels moves the texture with it, wrapping around.
    shift = np.array([5.0, 11.0, 3.0])  # (x, y, z) = (i, j, k)
    g1, g2 = voronoi.voronoi_f1_f2(np.mod(points + shift, whd), whd)
    rolled = np.roll(f1, shift=(3, 11, 5), axis=(0, 1, 2))
    np.testing.assert_allclose(g1, rolled, atol=1e-9)
    np.testing.assert_allclose(g2, np.roll(f2, shift=(3, 11, 5), axis=(0, 1, 2)), atol=1e-9)


def test_caustic_mapping_at_chosen_texels():
    whd, count = 16, 20
    data = voronoi.caustics_texture(np.random.default_rng(13), whd, count)
    points = voronoi.voronoi_points(np.random.default_rng(13), count, whd)
    n1, n2 = numpy_f1_f2(points, whd)
    spacing = whd / count ** (1 / 3)
    for k, j, i in [(0, 0, 0), (3, 7, 15), (15, 15, 15), (8, 2, 5), (11, 0, 9)]:
        t = min(max((n2[k, j, i] - n1[k, j, i]) / spacing / 0.22, 0.0), 1.0)
        line = 1 - t * t * (3 - 2 * t)
        want = 0.08 + 0.92 * line * line
        assert abs(int(data[k, j, i, 3]) - want * 255) <= 0.5 + 1e-6
    # bright lines exist (cell boundaries) and so do dark cells
    assert data[..., 3].max() >= 250 and data[..., 3].min() == round(0.08 * 255)


def test_one_generator_gives_flat_cells():
    data = voronoi.caustics_texture(np.random.default_rng(0), 8, 1)
    assert (data[..., 3] == round(0.08 * 255)).all()
