"""2D textures (docs/original.md sections 4, 5): each matches its formula at chosen texels;
bubble eq. (25) exactly on every texel."""

import math

import numpy as np
from refrender.scene.generate import noise, textures


def unorm(c):
    """GL's float -> UNORM8, by hand: round(clamp(c) * 255)."""
    return math.floor(min(max(c, 0.0), 1.0) * 255.0 + 0.5)


def perms(*seeds):
    return [noise.make_permutation(np.random.default_rng(s)) for s in seeds]


def smooth(e0, e1, x):
    t = min(max((x - e0) / (e1 - e0), 0.0), 1.0)
    return t * t * (3 - 2 * t)


def assert_texel(data, j, i, rgb, alpha):
    """Texel (j, i) is the UNORM8 of the formula's colour, within 1 (float32 vs float64 rounding)."""
    for c, want in enumerate(list(rgb) + [alpha]):
        assert abs(int(data[j, i, c]) - unorm(want)) <= 1, (j, i, c)


TEXELS = [(0, 0), (5, 17), (31, 31), (16, 3), (27, 9)]  # (row j, column i)


def test_bubble_disc_is_eq_25_on_every_texel():
    for size in (64, 9):
        data = textures.bubble_texture(size)
        assert data.shape == (size, size, 4)
        r = size / 2
        for j in range(size):
            for i in range(size):
                x, y = i + 0.5 - r, j + 0.5 - r
                want = 0 if x * x + y * y > r * r else unorm(math.sqrt(x * x + y * y) / size)
                assert data[j, i, 3] == want, (size, i, j)
        assert (data[..., :3] == 255).all()
    disc = textures.bubble_texture(64)[..., 3]
    assert (disc[31:33, 31:33] == unorm(math.sqrt(0.5) / 64)).all()  # most transparent in the middle
    assert textures.bubble_texture(64)[32, 1, 3] == unorm(math.hypot(30.5, 0.5) / 64)


def test_ray_strip_fades_toward_the_long_edges():
    data = textures.ray_texture(16, 8)
    assert data.shape == (8, 16, 4)
    for i in range(16):
        s = (i + 0.5) / 16
        assert (data[:, i, 3] == unorm((4 * s * (1 - s)) ** 2)).all()
    assert list(data[3, 0, :3]) == [unorm(c) for c in textures.RAY_COLOR]
    assert data[0, 7, 3] == data[0, 8, 3] > data[0, 0, 3]


def test_sand_matches_its_formula():
    tone_p, grain_p = perms(1, 2)
    data = textures.sand_texture(32, tone_p, grain_p)
    tone = noise.texture_noise(32, tone_p, 4, 4)
    grain = noise.texture_noise(32, grain_p, 2, 32)
    for j, i in TEXELS:
        shade = (0.88 + 0.3 * tone[j, i]) * (0.92 + 0.25 * grain[j, i])
        assert_texel(data, j, i, [c * shade for c in textures.SAND_COLOR], 1.0)


def test_green_patches_match_their_formula():
    patch_p, shade_p = perms(3, 4)
    data = textures.green_texture(32, patch_p, shade_p)
    patch = noise.texture_noise(32, patch_p, 4, 3)
    shade = noise.texture_noise(32, shade_p, 3, 8)
    for j, i in TEXELS:
        rgb = [c * (0.8 + 0.4 * shade[j, i]) for c in textures.GREEN_COLOR]
        assert_texel(data, j, i, rgb, smooth(0.02, 0.30, patch[j, i]))
    assert data[..., 3].min() == 0 and data[..., 3].max() > 200  # patches, not a uniform veil


def test_rock_is_three_layers_mixed_twice():
    pb, pg, pn = perms(5, 6, 7)
    data = textures.rock_texture(32, pb, pg, pn)
    nb = noise.texture_noise(32, pb, 3, 16)
    ng = noise.texture_noise(32, pg, 4, 4)
    nn = noise.texture_noise(32, pn, 4, 6)
    for j, i in TEXELS:
        ga, na = smooth(-0.05, 0.25, ng[j, i]), 0.85 * smooth(0.10, 0.35, nn[j, i])
        rgb = []
        for c in range(3):
            brown = textures.ROCK_BROWN[c] * (0.8 + 0.4 * nb[j, i])
            mixed = brown * (1 - ga) + textures.ROCK_GREY[c] * ga  # mix(brown, grey, grey.a)
            rgb.append(mixed * (1 - na) + textures.ROCK_GREEN[c] * na)  # mix(., green, green.a)
        assert_texel(data, j, i, rgb, 1.0)


def seaweed(strands=12, width=8.0, height=120.0, w=128, h=128, seed=0):
    return textures.seaweed_texture(np.random.default_rng(seed), w, h, strands, width, height)


def test_seaweed_strands_are_opaque_palette_shades_on_transparent():
    data = seaweed()
    assert data.shape == (128, 128, 4) and data.dtype == np.uint8
    alpha = data[..., 3]
    assert set(np.unique(alpha)) == {0, 255}
    palette = {tuple(unorm(c) for c in shade) for shade in textures.SEAWEED_PALETTE}
    opaque = {tuple(v) for v in data[alpha == 255][:, :3]}
    assert opaque <= palette
    fringe = tuple(unorm(c) for c in textures.SEAWEED_PALETTE.mean(axis=0))
    assert {tuple(v) for v in data[alpha == 0][:, :3]} == {fringe}


def test_seaweed_strands_grow_from_the_bottom_edge_up_to_sheight():
    data = seaweed(height=60.0)
    rows = np.nonzero((data[..., 3] == 255).any(axis=1))[0]
    assert rows[0] == 0 and rows[-1] < 60  # row 0 is the bottom edge (t = 0)
    assert np.array_equal(rows, np.arange(rows[-1] + 1))  # strands are unbroken
    bottom = data[0, :, 3] == 255
    runs = np.count_nonzero(bottom[1:] & ~bottom[:-1]) + int(bottom[0])
    assert 1 <= runs <= 12
    # each foot is about sWidth wide
    assert 8 - 1 <= np.count_nonzero(seaweed(strands=1)[0, :, 3]) <= 8 + 1


def test_seaweed_with_no_strands_is_transparent():
    assert (seaweed(strands=0)[..., 3] == 0).all()
