"""Geometry invariants (docs/original.md sections 4, 5): sand grid, rock template and instances,
seaweed bundles, bubble generators."""

import math

import numpy as np
import pytest

from refrender.errors import UserError
from refrender.scene.generate import geometry
from refrender.scene.generate.assets import perm, stream
from refrender.scene.config import Config

SMALL = dict(sandGrid=32, rocksNum=12, sClustersNum=4, swNum=5, bGenNum=7)


def sand_of(cfg):
    return geometry.SandSurface(cfg, perm(cfg.seed, "sand_height"), perm(cfg.seed, "reef"))


def triangle_normals(vertices, indices):
    p = vertices[:, :3].astype(np.float64)[indices.reshape(-1, 3)]
    return np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])


def test_grid_indices_by_hand():
    # 2x2 vertices (0 at x-z-, 1 at x+, 2 at z+, 3 at x+z+): two triangles, CCW from +y
    assert geometry.grid_indices(1).tolist() == [0, 2, 1, 1, 2, 3]


def test_flat_sand_normals_face_up_exactly():
    cfg = Config().replace(spHeighConst=0.0, sandGrid=8, sDepth=20.0, sandExtent=50.0, sandTexRepeat=4.0)
    vertices, indices = sand_of(cfg).mesh(cfg.sandTexRepeat)
    assert vertices.dtype == np.float32 and vertices.shape == (81, 8)
    assert indices.dtype == np.uint32 and indices.shape == (6 * 64,)
    assert (vertices[:, 1] == -20.0).all()
    assert (vertices[:, 3:6] == np.array([0, 1, 0], np.float32)).all()
    assert (triangle_normals(vertices, indices)[:, 1] > 0).all()  # CCW seen from above
    assert vertices[:, 0].min() == -50 and vertices[:, 2].max() == 50
    assert vertices[:, 6].min() == 0 and vertices[:, 6].max() == 4 and vertices[:, 7].max() == 4
    np.testing.assert_allclose(vertices[:, 6], (vertices[:, 0] + 50) / 100 * 4, atol=1e-6)  # one mapping


def test_sand_mesh_invariants():
    cfg = Config().replace(sandGrid=40)
    sand = sand_of(cfg)
    vertices, indices = sand.mesh(cfg.sandTexRepeat)
    assert len(vertices) == 41 * 41 and indices.max() == len(vertices) - 1
    np.testing.assert_allclose(np.linalg.norm(vertices[:, 3:6], axis=1), 1.0, atol=1e-6)
    assert (vertices[:, 4] > 0.5).all()  # a gentle bottom: normals mostly up
    assert (triangle_normals(vertices, indices)[:, 1] > 0).all()
    # heights: -sDepth + spHeighConst * (a value within +-spAmpl)
    assert np.abs(vertices[:, 1] + cfg.sDepth).max() <= cfg.spHeighConst * cfg.spAmpl
    assert np.ptp(vertices[:, 1]) > 0.1  # and it does undulate


def test_sand_height_at_follows_the_triangles():
    cfg = Config().replace(sandGrid=16)
    sand = sand_of(cfg)
    h = sand.heights.astype(np.float64)
    c = sand.coords
    np.testing.assert_allclose(sand.height_at(c[3], c[5]), h[5, 3], atol=1e-12)  # a vertex (row = z)
    # the shared diagonal v01-v10 of quad (i=3, j=5): its midpoint averages the two ends
    mid = sand.height_at((c[3] + c[4]) / 2, (c[5] + c[6]) / 2)
    np.testing.assert_allclose(mid, (h[6, 3] + h[5, 4]) / 2, atol=1e-9)
    # at a third of the way along x on the quad's bottom edge
    np.testing.assert_allclose(sand.height_at(c[3] + (c[4] - c[3]) / 3, c[5]), h[5, 3] + (h[5, 4] - h[5, 3]) / 3,
                               atol=1e-9)


def test_rock_template():
    cfg = Config()
    vertices, indices = geometry.rock_template(cfg, perm(cfg.seed, "rock_mesh"))
    n = cfg.rockGrid
    assert vertices.shape == ((n + 1) ** 2, 8) and indices.shape == (6 * n * n,)
    np.testing.assert_allclose(np.linalg.norm(vertices[:, 3:6], axis=1), 1.0, atol=1e-6)
    rim = geometry.rock_rim(vertices, n)
    reach = np.hypot(rim[:, 0], rim[:, 1])
    bump = 1 + 1.05 * cfg.rpAmpl  # radial displacement max(0.2, 1 + n), |n| <= 1.04 rpAmpl
    assert (reach >= 0.2 * cfg.rockSize - 1e-5).all() and (reach <= bump * cfg.rockSize).all()
    y = vertices[:, 1]
    assert (y[np.isin(np.arange(len(y)), rim_index(n))] == 0.0).all() and y.min() == 0.0  # rim at the base
    assert 0.5 * cfg.rpHeighConst < y.max() <= bump * cfg.rpHeighConst
    footprint = geometry.rock_footprint(vertices)
    assert footprint == pytest.approx(np.hypot(vertices[:, 0], vertices[:, 2]).max())
    # outward-facing: each triangle's normal points away from the rock's axis or up
    p = vertices[:, :3].astype(np.float64)[indices.reshape(-1, 3)].mean(axis=1)
    outward = (triangle_normals(vertices, indices) * (p - [0, 0, 0])).sum(axis=1)
    assert (outward > 0).mean() > 0.97


def rim_index(n):
    j, i = np.divmod(np.arange((n + 1) ** 2), n + 1)
    return np.flatnonzero((i == 0) | (i == n) | (j == 0) | (j == n))


def placed(cfg):
    sand = sand_of(cfg)
    template, _ = geometry.rock_template(cfg, perm(cfg.seed, "rock_mesh"))
    return sand, template, geometry.rock_offsets(cfg, stream(cfg.seed, "rock_offsets"), sand, template)


def test_rocks_do_not_overlap_and_rest_on_the_sand():
    cfg = Config()
    sand, template, offsets = placed(cfg)
    assert offsets.shape == (cfg.rocksNum, 4) and offsets.dtype == np.float32
    footprint = geometry.rock_footprint(template)
    for a in range(len(offsets)):
        for b in range(a):
            gap = math.dist(offsets[a, [0, 2]], offsets[b, [0, 2]])
            assert gap >= (offsets[a, 3] + offsets[b, 3]) * footprint  # footprints are disjoint
    rim = geometry.rock_rim(template, cfg.rockGrid)
    for x, y, z, s in offsets.astype(np.float64):
        assert 0.6 <= s <= 1.4
        assert math.hypot(x, z) <= 0.9 * cfg.srFog  # inside the fog distance
        above = y + s * 0.0 - sand.height_at(x + s * rim[:, 0], z + s * rim[:, 1])  # rim y is 0
        assert above.max() <= 1e-5 and above.max() >= -1e-5  # touches at its lowest point, never floats
        top = y + s * template[:, 1].max()
        assert top > sand.height_at(x, z) + 1.0  # and is not buried


def test_rocks_on_flat_sand_sit_at_its_depth():
    cfg = Config().replace(spHeighConst=0.0, **SMALL)
    _, _, offsets = placed(cfg)
    assert len(offsets) == 12 and (offsets[:, 1] == -cfg.sDepth).all()


def test_too_many_rocks_is_a_user_error():
    with pytest.raises(UserError, match="rocksNum=400"):
        placed(Config().replace(rocksNum=400, sandGrid=8))


def test_seaweed_bundles_are_planted_on_the_bottom():
    cfg = Config().replace(**SMALL)
    sand = sand_of(cfg)
    vertices, indices = geometry.seaweed_layout(cfg, stream(cfg.seed, "seaweed_layout"), sand)
    bundles = cfg.sClustersNum * cfg.swNum
    assert vertices.shape == (12 * bundles, 6) and vertices.dtype == np.float32
    assert indices.shape == (18 * bundles,) and indices.dtype == np.uint32 and indices.max() == len(vertices) - 1
    assert set(np.unique(vertices[:, 5])) == {0.0, 1.0}
    for b in range(bundles):
        v = vertices[12 * b:12 * (b + 1)].astype(np.float64)
        bottom, top = v[v[:, 5] == 0], v[v[:, 5] == 1]
        sand_h = sand.height_at(bottom[:, 0], bottom[:, 2])
        assert (bottom[:, 1] - sand_h).max() == pytest.approx(0.0, abs=1e-5)  # rests on its lowest corner
        assert (bottom[:, 1] <= sand_h + 1e-5).all()
        height = top[0, 1] - bottom[0, 1]
        assert 0.7 * cfg.swQuadHeight - 1e-4 <= height <= 1.3 * cfg.swQuadHeight + 1e-4
        assert np.allclose(top[:, 1], top[0, 1]) and np.allclose(bottom[:, 1], bottom[0, 1])
        # three quads of width swQuadWidth through one vertical axis, 60 degrees apart
        axis = bottom.reshape(3, 2, 6)[:, :, [0, 2]].mean(axis=1)
        assert np.allclose(axis, axis[0], atol=1e-4)
        edges = bottom.reshape(3, 2, 6)[:, 1, [0, 2]] - bottom.reshape(3, 2, 6)[:, 0, [0, 2]]
        np.testing.assert_allclose(np.linalg.norm(edges, axis=1), cfg.swQuadWidth, rtol=1e-5)
        angles = np.degrees(np.arctan2(edges[:, 1], edges[:, 0]))
        np.testing.assert_allclose(np.diff(angles) % 180, 60.0, atol=1e-3)
        assert math.hypot(*axis[0]) <= 0.9 * cfg.srFog
    uv = vertices[:, 3:5]
    assert set(np.unique(uv)) == {0.0, 1.0} and (uv[:, 1] == vertices[:, 5]).all()


def test_seaweed_on_flat_sand_stands_at_its_depth():
    cfg = Config().replace(spHeighConst=0.0, **SMALL)
    vertices, _ = geometry.seaweed_layout(cfg, stream(cfg.seed, "seaweed_layout"), sand_of(cfg))
    assert (vertices[vertices[:, 5] == 0, 1] == -cfg.sDepth).all()


def test_bubble_generators():
    cfg = Config().replace(**SMALL)
    gens = geometry.bubble_generators(cfg, stream(cfg.seed, "bubble_generators"))
    assert gens.shape == (7, 3) and gens.dtype == np.float32
    assert (gens[:, 1] == -cfg.bDepth).all()
    r = np.hypot(gens[:, 0], gens[:, 2])
    assert (r >= 0.1 * cfg.srFog - 1e-4).all() and (r <= 0.9 * cfg.srFog + 1e-4).all()
    assert geometry.bubble_generators(cfg.replace(bGenNum=0), stream(1, "bubble_generators")).shape == (0, 3)


def test_seaweed_keeps_clear_of_the_rocks():
    cfg = Config().replace(sClustersNum=10, swNum=10)
    sand, template, rocks = placed(cfg)
    footprint = geometry.rock_footprint(template)
    vertices, _ = geometry.seaweed_layout(cfg, stream(cfg.seed, "seaweed_layout"), sand, rocks, footprint)
    axes = vertices.reshape(-1, 12, 6)[:, :2, [0, 2]].mean(axis=1).astype(np.float64)  # first quad's foot
    for x, _, z, s in rocks.astype(np.float64):
        reach = np.hypot(axes[:, 0] - x, axes[:, 1] - z) - cfg.swQuadWidth / 2
        assert reach.min() >= s * footprint - 1e-4
    # without rocks the same stream puts some bundles inside them
    free, _ = geometry.seaweed_layout(cfg, stream(cfg.seed, "seaweed_layout"), sand)
    assert not np.array_equal(free, vertices)


def test_extreme_noise_settings_are_user_errors():
    with pytest.raises(UserError, match="sand mesh .* spFreq"):
        sand_of(Config().replace(spHeighConst=3e38, spAmpl=3e38, sandGrid=4))
    with pytest.raises(UserError, match="rock mesh .* rpHeighConst"):
        geometry.rock_template(Config().replace(rpHeighConst=3e38, rpAmpl=1e10), perm(1, "rock_mesh"))
