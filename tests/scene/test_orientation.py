"""Cube-map G-buffer orientation: texture(cube, dir) must return what was rendered in direction dir.

Independent of the renderer's own camera code: each texel's direction is derived
from table 8.18 of GL 4.3 (s_c, t_c, m_a per face), and the position stored there
must point the same way (issue 4 deliverable 1)."""

import numpy as np

# table 8.18: direction of face texel (s, t) in [0,1]^2, sc = 2s - 1, tc = 2t - 1
FACE_DIRS = [
    lambda sc, tc: (np.ones_like(sc), -tc, -sc),   # +X: s_c = -r_z, t_c = -r_y
    lambda sc, tc: (-np.ones_like(sc), -tc, sc),   # -X: s_c = +r_z, t_c = -r_y
    lambda sc, tc: (sc, np.ones_like(sc), tc),     # +Y: s_c = +r_x, t_c = +r_z
    lambda sc, tc: (sc, -np.ones_like(sc), -tc),   # -Y: s_c = +r_x, t_c = -r_z
    lambda sc, tc: (sc, -tc, np.ones_like(sc)),    # +Z: s_c = +r_x, t_c = -r_y
    lambda sc, tc: (-sc, -tc, -np.ones_like(sc)),  # -Z: s_c = -r_x, t_c = -r_y
]


def test_gbuffer_positions_point_along_their_texel_direction(small_scene):
    pos = small_scene.gbuffer().position.storage  # (6, n, n, 4), row j = t
    n = pos.shape[1]
    c = (np.arange(n) + 0.5) / n * 2 - 1
    tc, sc = np.meshgrid(c, c, indexing="ij")
    for face in range(6):
        d = np.stack(FACE_DIRS[face](sc, tc), axis=-1)
        d /= np.linalg.norm(d, axis=-1, keepdims=True)
        p = pos[face, ..., :3].astype(np.float64)
        p /= np.linalg.norm(p, axis=-1, keepdims=True)
        cos = (p * d).sum(axis=-1)
        # a texel spans about 90/n degrees; the stored point lies inside its texel
        assert cos.min() > np.cos(np.radians(90.0 / n * 1.5)), face


def test_every_gbuffer_texel_is_written(small_scene):
    g = small_scene.gbuffer()
    # the sea cube surrounds the viewer: nothing keeps the clear depth
    assert np.all(g.depth < 2 ** 24 - 1)
    w = g.position.storage[..., 3]
    assert set(np.unique(w)) <= {0.0, 1.0}
    # looking straight down sees sand, straight up sees sea
    n = g.size
    assert g.position.storage[3, n // 2, n // 2, 3] == 1.0  # -Y
    assert g.position.storage[2, n // 2, n // 2, 3] == 0.0  # +Y


def test_sea_probe(small_scene):
    """piglit-style probe: looking up (no surface term, no objects) shows exactly the sea colour."""
    from refrender.scene.shaders import final as SF

    img = small_scene.render(frame=0, yaw=0.0, pitch=89.0, terms=SF.LIGHT | SF.FOG, objects=())
    sea = np.array(small_scene.cfg.seaColor, np.float32)
    expected = np.rint(sea * np.float32(255)).astype(np.uint8)  # RNE of the float32 product
    n = img.shape[0]
    assert np.array_equal(img[n // 2, n // 2, :3], expected)
    assert img[n // 2, n // 2, 3] == 255
