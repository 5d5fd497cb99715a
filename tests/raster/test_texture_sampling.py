"""Texture sampling conformance (GL 4.3 §8.13-8.17, §11.1.3.2, §11.1.3.5, tables 8.18, 8.19).

Expected values come from test_texture_reference.py (a float64 re-derivation of the spec's
equations) or are worked out by hand in the test. The float path (float formats, and UNORM8
with CLAMP_TO_BORDER / MIRRORED_REPEAT or NEAREST) must agree with the spec to float32
rounding; UNORM8 LINEAR with REPEAT / CLAMP_TO_EDGE uses llvmpipe's 8.8 fixed-point weights,
whose distance from the exact value is bounded by hand below (and which the llvmpipe
cross-check, test_texture_llvmpipe.py, compares bit for bit).
"""

import numpy as np
import pytest

from refrender import raster as gl
from test_texture_reference import as_rgba, cube_face_st, sample_2d, sample_3d, sample_cube, wrap

WRAPS = [gl.REPEAT, gl.CLAMP_TO_EDGE, gl.CLAMP_TO_BORDER, gl.MIRRORED_REPEAT]
BORDER = (0.2, 0.4, 1.5, -0.5)  # out of [0, 1] on purpose: UNORM8 clamps it (§8.14.2)
FLOAT_TOLERANCE = 2e-6  # float32 arithmetic vs float64, values in [0, 1]


def make(target, storage, **parameters):
    fmt = {(np.uint8, 4): gl.RGBA8, (np.uint8, 1): gl.R8, (np.float32, 4): gl.RGBA32F, (np.float32, 1): gl.R32F}
    layers, height, width, channels = storage.shape
    tex = gl.Texture(target, width, height, depth=layers if target == gl.TEXTURE_3D else 1,
                     internal_format=fmt[(storage.dtype.type, channels)], data=storage)
    return tex.set_parameters(**parameters)


def boundary_coords(size, rng, n_random=64):
    """Normalised coordinates on texel boundaries (u integral), texel centres (u - 1/2 integral),
    a quarter in between, over [-1.5, 2.5] texture widths, plus seeded random ones."""
    u = np.arange(-1.5 * size, 2.5 * size + 1) / 1.0
    special = np.concatenate([u, u + 0.5, u + 0.25]) / size
    return np.concatenate([special, rng.uniform(-1.5, 2.5, n_random)]).astype(np.float32)


@pytest.mark.parametrize("wrap_mode", WRAPS)
def test_wrap_on_integer_indices_matches_table_8_19(wrap_mode):
    """NEAREST at the centre of texel i (any integer i) reads wrap(i); checked against values by hand."""
    size = 5
    storage = (np.arange(size, dtype=np.float32) * 10 + 1).reshape(1, 1, size, 1)
    tex = make(gl.TEXTURE_2D, storage, min_filter=gl.NEAREST, mag_filter=gl.NEAREST, wrap_s=wrap_mode,
               wrap_t=gl.CLAMP_TO_EDGE, border_color=(-7, 0, 0, 0))
    i = np.arange(-12, 13)
    coords = np.stack([(i + 0.5) / size, np.full(i.shape, 0.5)], 1)
    got = gl.sample(tex, coords)[:, 0]
    by_hand = {  # table 8.19 worked out for size 5, i = -12..12
        gl.REPEAT: [3, 4, 0, 1, 2, 3, 4, 0, 1, 2, 3, 4, 0, 1, 2, 3, 4, 0, 1, 2, 3, 4, 0, 1, 2],
        gl.CLAMP_TO_EDGE: [0] * 12 + [0, 1, 2, 3, 4] + [4] * 8,
        gl.CLAMP_TO_BORDER: [-1] * 12 + [0, 1, 2, 3, 4] + [-1] * 8,
        gl.MIRRORED_REPEAT: [1, 0, 0, 1, 2, 3, 4, 4, 3, 2, 1, 0, 0, 1, 2, 3, 4, 4, 3, 2, 1, 0, 0, 1, 2],
    }[wrap_mode]
    expected = [-7.0 if k == -1 else 10.0 * k + 1 for k in by_hand]
    border_index = np.where(i < 0, -1, size)  # the reference's two "border" indices
    assert np.array_equal(wrap(i, size, wrap_mode), np.where(np.array(by_hand) == -1, border_index, by_hand))
    assert got.tolist() == expected


@pytest.mark.parametrize("wrap_mode", WRAPS)
@pytest.mark.parametrize("linear", [False, True])
@pytest.mark.parametrize("fmt", ["RGBA32F", "R32F", "RGBA8"])
def test_2d_float_path_matches_spec(wrap_mode, linear, fmt):
    """NEAREST / LINEAR at texel boundaries, centres and random points, per wrap mode (eq. 8.9)."""
    rng = np.random.default_rng(11)
    width, height = 7, 4
    if fmt == "RGBA8":
        if linear and wrap_mode in (gl.REPEAT, gl.CLAMP_TO_EDGE):
            pytest.skip("UNORM8 LINEAR REPEAT/CLAMP_TO_EDGE takes the fixed-point path (tested below)")
        storage = rng.integers(0, 256, (1, height, width, 4), dtype=np.uint8)
    else:
        storage = rng.uniform(-2, 2, (1, height, width, 4 if fmt == "RGBA32F" else 1)).astype(np.float32)
    filt = gl.LINEAR if linear else gl.NEAREST
    tex = make(gl.TEXTURE_2D, storage, min_filter=filt, mag_filter=filt, wrap_s=wrap_mode, wrap_t=wrap_mode,
               border_color=BORDER)
    s = boundary_coords(width, rng)
    coords = np.stack([s, rng.choice(boundary_coords(height, rng), len(s))], 1)
    values, border = as_rgba(storage, BORDER)
    expected = sample_2d(values, border, coords[:, 0], coords[:, 1], linear, wrap_mode, wrap_mode)
    np.testing.assert_allclose(gl.sample(tex, coords), expected, rtol=0, atol=FLOAT_TOLERANCE * 2)


@pytest.mark.parametrize("wrap_mode", WRAPS)
@pytest.mark.parametrize("linear", [False, True])
def test_3d_float_path_matches_spec(wrap_mode, linear):
    """Trilinear eq. 8.10 (and NEAREST) on an RGBA32F 3D texture, boundaries and random points."""
    rng = np.random.default_rng(12)
    storage = rng.uniform(0, 1, (3, 4, 5, 4)).astype(np.float32)
    filt = gl.LINEAR if linear else gl.NEAREST
    tex = make(gl.TEXTURE_3D, storage, min_filter=filt, mag_filter=filt, wrap_s=wrap_mode, wrap_t=wrap_mode,
               wrap_r=wrap_mode, border_color=BORDER)
    n = 300
    coords = np.stack([rng.choice(boundary_coords(5, rng), n), rng.choice(boundary_coords(4, rng), n),
                       rng.choice(boundary_coords(3, rng), n)], 1).astype(np.float32)
    values, border = as_rgba(storage, BORDER)
    expected = sample_3d(values, border, coords[:, 0], coords[:, 1], coords[:, 2], linear, wrap_mode, wrap_mode,
                         wrap_mode)
    np.testing.assert_allclose(gl.sample(tex, coords), expected, rtol=0, atol=FLOAT_TOLERANCE)


def test_unorm8_converts_as_c_times_one_over_255():
    """Eq. 2.1 in float32: every c in 0..255 reads c * (1/255.0f) (llvmpipe's rounding), within 1 ulp of c/255."""
    storage = np.arange(256, dtype=np.uint8).reshape(1, 16, 16, 1).repeat(4, 3)
    tex = make(gl.TEXTURE_2D, storage, min_filter=gl.NEAREST, mag_filter=gl.NEAREST)
    i, j = np.meshgrid(np.arange(16), np.arange(16))
    coords = np.stack([(i.ravel() + 0.5) / 16, (j.ravel() + 0.5) / 16], 1)
    got = gl.sample(tex, coords)[:, 0]
    c = np.arange(256)
    assert np.array_equal(got, c.astype(np.float32) * np.float32(1.0 / 255.0))
    assert np.all(np.abs(got.astype(np.float64) - c / 255.0) <= np.spacing(np.float32(1.0)))


def test_fixed_point_linear_by_hand():
    """UNORM8 LINEAR REPEAT, 2 x 1 texels (0 and 255): values worked out with 8-bit weights.

    c = rne(s * 2 * 256) - 128, weight = c & 255, i0 = c >> 8; lerp = a + floor((w (b - a) + 128) / 256).
    """
    storage = np.zeros((1, 1, 2, 4), np.uint8)
    storage[0, 0, 1] = 255
    tex = make(gl.TEXTURE_2D, storage, min_filter=gl.LINEAR, mag_filter=gl.LINEAR)
    cases = {  # s: 8-bit result
        0.25: 0,      # centre of texel 0: c = 0, weight 0
        0.75: 255,    # centre of texel 1
        0.5: 128,     # halfway: weight 128, 0 + floor((128 * 255 + 128) / 256) = 128 (exact: 127.5)
        0.375: 64,    # c = 64: floor((64 * 255 + 128) / 256) = 64 (exact 63.75)
        0.2505: 0,    # c = rne(128.256) - 128 = 0: weight rounds to 0 (exact 0.255)
        0.0: 128,     # c = -128: i0 = -1 -> texel 1 (255), i1 = texel 0, weight 128: 255 - 127 = 128
    }
    got = gl.sample(tex, np.array([[s, 0.5] for s in cases], np.float32))[:, 0]
    assert np.array_equal(got, np.array(list(cases.values()), np.float32) * np.float32(1 / 255))


@pytest.mark.parametrize("wrap_mode", [gl.REPEAT, gl.CLAMP_TO_EDGE])
@pytest.mark.parametrize("target", ["2D", "3D", "cube"])
def test_fixed_point_linear_within_hand_bound(wrap_mode, target):
    """8-bit weights (error <= 1/512 texel per axis, so <= 255/512 units) and one rounding per lerp
    (<= 1/2 unit per level): at most 2 UNORM8 units from eq. 8.9 in 2D, 3 from eq. 8.10 in 3D; exact
    at texel centres."""
    rng = np.random.default_rng(13)
    n = 2000
    if target == "3D":
        storage = rng.integers(0, 256, (4, 5, 6, 4), dtype=np.uint8)
        coords = rng.uniform(-1.5, 2.5, (n, 3)).astype(np.float32)
        centres = ((rng.integers(-8, 16, (64, 3)) + 0.5) / np.array([6, 5, 4])).astype(np.float32)
        coords = np.concatenate([centres, coords])
        tex = make(gl.TEXTURE_3D, storage, min_filter=gl.LINEAR, mag_filter=gl.LINEAR, wrap_s=wrap_mode,
                   wrap_t=wrap_mode, wrap_r=wrap_mode)
        values, border = as_rgba(storage)
        expected = sample_3d(values, border, *coords.T, True, wrap_mode, wrap_mode, wrap_mode)
        bound = 3.0
    elif target == "2D":
        storage = rng.integers(0, 256, (1, 5, 6, 4), dtype=np.uint8)
        centres = ((rng.integers(-8, 16, (64, 2)) + 0.5) / np.array([6, 5])).astype(np.float32)
        coords = np.concatenate([centres, rng.uniform(-1.5, 2.5, (n, 2)).astype(np.float32)])
        tex = make(gl.TEXTURE_2D, storage, min_filter=gl.LINEAR, mag_filter=gl.LINEAR, wrap_s=wrap_mode,
                   wrap_t=wrap_mode)
        values, border = as_rgba(storage)
        expected = sample_2d(values, border, coords[:, 0], coords[:, 1], True, wrap_mode, wrap_mode)
        bound = 2.0
    else:
        storage = rng.integers(0, 256, (6, 8, 8, 4), dtype=np.uint8)
        coords = rng.normal(size=(n, 3)).astype(np.float32)
        tex = make(gl.TEXTURE_CUBE_MAP, storage, min_filter=gl.LINEAR, mag_filter=gl.LINEAR, wrap_s=wrap_mode,
                   wrap_t=wrap_mode)
        values, border = as_rgba(storage)
        expected = sample_cube(values, border, coords, True, wrap_mode, wrap_mode)
        bound = 2.0
    got = gl.sample(tex, coords)
    units = np.round(got.astype(np.float64) * 255)
    assert np.array_equal(units / 255, np.round(got.astype(np.float64) * 255) / 255)  # multiples of 1/255
    assert np.abs(units - expected * 255).max() <= bound + 1e-9
    if target != "cube":
        assert np.abs(units[:64] - expected[:64] * 255).max() < 1e-9  # texel centres exact


@pytest.mark.parametrize("face", range(6))
def test_cube_face_selection_and_st(face):
    """Table 8.18: directions near each face's centre, edges and corners (no exact ties) hit that
    face at the spec's (s, t); NEAREST reads the texel there."""
    rng = np.random.default_rng(20 + face)
    n = 8
    storage = np.zeros((6, n, n, 4), np.float32)
    storage[..., 0] = np.arange(6)[:, None, None]           # face id
    storage[..., 1] = np.arange(n)[None, None, :]           # i
    storage[..., 2] = np.arange(n)[None, :, None]           # j
    tex = make(gl.TEXTURE_CUBE_MAP, storage, min_filter=gl.NEAREST, mag_filter=gl.NEAREST,
               wrap_s=gl.CLAMP_TO_EDGE, wrap_t=gl.CLAMP_TO_EDGE)
    axis, sign = face // 2, 1 - 2 * (face % 2)
    others = rng.uniform(-0.999, 0.999, (400, 2))
    others[:8] = [[0, 0], [0.99, 0], [-0.99, 0], [0, 0.99], [0, -0.99], [0.99, 0.99], [-0.99, 0.99], [0.99, -0.98]]
    directions = np.insert(others, axis, sign, axis=1) * rng.uniform(0.1, 10, (400, 1))
    directions = directions.astype(np.float32)
    ref_face, s, t = cube_face_st(directions)
    assert np.all(ref_face == face)
    got = gl.sample(tex, directions)
    assert np.all(got[:, 0] == face)
    i_ref, j_ref = np.clip(np.floor(s * n), 0, n - 1), np.clip(np.floor(t * n), 0, n - 1)
    near_edge = (np.abs(s * n - np.round(s * n)) < 1e-5) | (np.abs(t * n - np.round(t * n)) < 1e-5)
    assert np.array_equal(got[~near_edge, 1], i_ref[~near_edge])
    assert np.array_equal(got[~near_edge, 2], j_ref[~near_edge])


def test_cube_face_by_hand():
    """Six axis directions and one off-axis direction per face, the texel worked out by hand (2 x 2 faces)."""
    storage = (np.arange(24, dtype=np.float32) + 1).reshape(6, 2, 2, 1)  # face f texel (i, j) = 4f + 2j + i + 1
    tex = make(gl.TEXTURE_CUBE_MAP, storage, min_filter=gl.NEAREST, mag_filter=gl.NEAREST)
    cases = [
        ((1, 0.5, 0.5), 0 * 4 + 0 + 0 + 1),      # +X: s_c = -z < 0, t_c = -y < 0 -> (0, 0)
        ((-1, 0.5, 0.5), 1 * 4 + 0 + 1 + 1),     # -X: s_c = +z > 0 -> i 1; t_c = -y -> j 0
        ((0.5, 1, 0.5), 2 * 4 + 2 + 1 + 1),      # +Y: s_c = +x, t_c = +z -> (1, 1)
        ((0.5, -1, 0.5), 3 * 4 + 0 + 1 + 1),     # -Y: s_c = +x -> 1, t_c = -z -> 0
        ((0.5, 0.5, 1), 4 * 4 + 0 + 1 + 1),      # +Z: s_c = +x -> 1, t_c = -y -> 0
        ((0.5, 0.5, -1), 5 * 4 + 0 + 0 + 1),     # -Z: s_c = -x -> 0, t_c = -y -> 0
        ((2, -0.1, -1.9), 0 * 4 + 2 + 1 + 1),    # +X: s_c = 1.9 -> 1, t_c = 0.1 -> 1
    ]
    got = gl.sample(tex, np.array([d for d, _ in cases], np.float32))[:, 0]
    assert got.tolist() == [float(v) for _, v in cases]


def test_cube_ties_follow_z_then_y_then_x():
    """The implementation-defined tie rule (llvmpipe's): |z| >= max(|x|, |y|) picks Z, else |x| > |y| picks X, else Y."""
    storage = np.zeros((6, 2, 2, 1), np.float32) + np.arange(6, dtype=np.float32)[:, None, None, None]
    tex = make(gl.TEXTURE_CUBE_MAP, storage, min_filter=gl.NEAREST, mag_filter=gl.NEAREST)
    ties = {(1, 1, 0): 2, (-1, -1, 0): 3, (1, -1, 0): 3, (-1, 1, 0): 2, (1, 0, 1): 4, (-1, 0, -1): 5,
            (0, 1, 1): 4, (0, -1, -1): 5, (1, 1, 1): 4, (-1, -1, -1): 5, (1, 1, -1): 5}
    got = gl.sample(tex, np.array(list(ties), np.float32))[:, 0]
    assert got.tolist() == [float(f) for f in ties.values()]


def test_cube_faces_are_filtered_alone():
    """Non-seamless (GL 4.3 core default): LINEAR near a face edge clamps within the face (CLAMP_TO_EDGE)
    and never mixes in the neighbouring face."""
    storage = np.zeros((6, 4, 4, 4), np.float32) + np.arange(6, dtype=np.float32)[:, None, None, None]
    tex = make(gl.TEXTURE_CUBE_MAP, storage, min_filter=gl.LINEAR, mag_filter=gl.LINEAR,
               wrap_s=gl.CLAMP_TO_EDGE, wrap_t=gl.CLAMP_TO_EDGE)
    directions = np.array([[1, 0.999, 0.2], [0.2, 1, -0.9999], [-0.5, 0.9999, -1], [1, -1 + 1e-3, 1 - 1e-3]],
                          np.float32)
    face, _, _ = cube_face_st(directions)
    assert np.array_equal(gl.sample(tex, directions)[:, 0], face.astype(np.float32))


def test_border_colour_clamped_to_the_format():
    """§8.14.2: the border colour is clamped to [0, 1] for UNORM8, kept as is for float formats, and
    one-channel formats take its red component as (r, 0, 0, 1)."""
    outside = np.array([[-0.6, 0.5], [0.5, 1.7]], np.float32)
    cases = [
        (np.zeros((1, 2, 2, 4), np.uint8), [1.0, 0.0, 0.25, 1.0]),
        (np.zeros((1, 2, 2, 4), np.float32), [1.5, -0.5, 0.25, 2.0]),
        (np.zeros((1, 2, 2, 1), np.uint8), [1.0, 0.0, 0.0, 1.0]),
        (np.zeros((1, 2, 2, 1), np.float32), [1.5, 0.0, 0.0, 1.0]),
    ]
    for storage, expected in cases:
        for filt in (gl.NEAREST, gl.LINEAR):
            tex = make(gl.TEXTURE_2D, storage, min_filter=filt, mag_filter=filt, wrap_s=gl.CLAMP_TO_BORDER,
                       wrap_t=gl.CLAMP_TO_BORDER, border_color=(1.5, -0.5, 0.25, 2.0))
            np.testing.assert_array_equal(gl.sample(tex, outside), np.float32([expected, expected]))


def test_one_channel_formats_sample_as_r001():
    """R8 / R32F read as (r, 0, 0, 1), also when filtered (fixed-point and float paths)."""
    rng = np.random.default_rng(30)
    coords = rng.uniform(-1, 2, (200, 2)).astype(np.float32)
    for storage in (rng.integers(0, 256, (1, 3, 5, 1), dtype=np.uint8), rng.random((1, 3, 5, 1)).astype(np.float32)):
        for filt in (gl.NEAREST, gl.LINEAR):
            got = gl.sample(make(gl.TEXTURE_2D, storage, min_filter=filt, mag_filter=filt), coords)
            assert np.all(got[:, 1:3] == 0) and np.all(got[:, 3] == 1)
            values, border = as_rgba(storage)
            expected = sample_2d(values, border, coords[:, 0], coords[:, 1], filt == gl.LINEAR, gl.REPEAT, gl.REPEAT)
            bound = 2.0 / 255 if storage.dtype == np.uint8 and filt == gl.LINEAR else FLOAT_TOLERANCE
            assert np.abs(got[:, 0] - expected[:, 0]).max() <= bound


def test_texel_fetch():
    """texelFetch reads texel (i, j[, k]) unfiltered and unwrapped (§11.1.3.2); out of range (undefined)
    gives the format's zero texel: (0, 0, 0, 0) for RGBA, (0, 0, 0, 1) for one channel."""
    rng = np.random.default_rng(31)
    rgba = rng.integers(0, 256, (1, 3, 4, 4), dtype=np.uint8)
    tex = make(gl.TEXTURE_2D, rgba, min_filter=gl.LINEAR, mag_filter=gl.LINEAR, wrap_s=gl.REPEAT)
    ij = np.array([[0, 0], [3, 2], [1, 2], [4, 0], [-1, 0], [0, 3]])
    got = gl.fetch(tex, ij)
    np.testing.assert_array_equal(got[:3], rgba[0, ij[:3, 1], ij[:3, 0]].astype(np.float32) * np.float32(1 / 255))
    np.testing.assert_array_equal(got[3:], 0)
    volume = rng.random((3, 2, 4, 1)).astype(np.float32)
    tex3 = make(gl.TEXTURE_3D, volume, min_filter=gl.NEAREST, mag_filter=gl.NEAREST)
    ijk = np.array([[3, 1, 2], [0, 0, 0], [4, 0, 0], [0, 0, 3]])
    got3 = gl.fetch(tex3, ijk)
    assert got3[0].tolist() == [volume[2, 1, 3, 0], 0, 0, 1] and got3[1].tolist() == [volume[0, 0, 0, 0], 0, 0, 1]
    assert got3[2:].tolist() == [[0, 0, 0, 1]] * 2


@pytest.mark.parametrize("min_filter", [gl.NEAREST_MIPMAP_LINEAR, gl.NEAREST_MIPMAP_NEAREST,
                                        gl.LINEAR_MIPMAP_NEAREST, gl.LINEAR_MIPMAP_LINEAR])
def test_incomplete_texture_samples_0001(min_filter):
    """§8.17: a single-level texture with a mipmapping min filter (the default is NEAREST_MIPMAP_LINEAR,
    §8.21) is incomplete, and every lookup returns (0, 0, 0, 1) (§11.1.3.5), texelFetch included."""
    rng = np.random.default_rng(32)
    for target, storage, coords in [
        (gl.TEXTURE_2D, rng.integers(1, 256, (1, 4, 4, 4), dtype=np.uint8), rng.random((20, 2))),
        (gl.TEXTURE_3D, rng.random((2, 4, 4, 4)).astype(np.float32) + 1, rng.random((20, 3))),
        (gl.TEXTURE_CUBE_MAP, rng.integers(1, 256, (6, 4, 4, 1), dtype=np.uint8), rng.normal(size=(20, 3))),
    ]:
        layers, height, width = storage.shape[:3]
        tex = gl.Texture(target, width, height, depth=layers if target == gl.TEXTURE_3D else 1,
                         internal_format={np.uint8: gl.RGBA8 if storage.shape[3] == 4 else gl.R8,
                                          np.float32: gl.RGBA32F}[storage.dtype.type], data=storage)
        if min_filter != gl.NEAREST_MIPMAP_LINEAR:
            tex.set_parameters(min_filter=min_filter)
        assert not tex.complete
        np.testing.assert_array_equal(gl.sample(tex, coords), np.float32([[0, 0, 0, 1]] * 20))
        if target != gl.TEXTURE_CUBE_MAP:
            indices = np.zeros((3, coords.shape[1]), np.int64) + [[0], [1], [2]]
            np.testing.assert_array_equal(gl.fetch(tex, indices), np.float32([[0, 0, 0, 1]] * 3))


NON_FINITE = [np.nan, np.inf, -np.inf, 1e30, -1e30, 2.0**31, -(2.0**31)]


@pytest.mark.parametrize("filt", [gl.LINEAR, gl.NEAREST])
@pytest.mark.parametrize("fmt", ["RGBA8", "R8", "RGBA32F"])
def test_non_finite_and_huge_coordinates_read_inside_the_texture(fmt, filt):
    """GL leaves NaN and infinite coordinates undefined; refrender defines them (docs/semantics.md):
    every texel read is inside the storage and the result is repeatable. For REPEAT on a size
    that is not a power of two, whose fixed-point path wraps in float, fract(s) of a huge, infinite
    or NaN s is 0 (exact for finite |s| >= 2^24, which are integers), so the sample equals the one
    at s = 0."""
    rng = np.random.default_rng(31)
    channels, dtype = {"RGBA8": (4, np.uint8), "R8": (1, np.uint8), "RGBA32F": (4, np.float32)}[fmt]
    data = (rng.integers(0, 256, (1, 5, 6, channels)).astype(dtype) if dtype == np.uint8
            else rng.random((1, 5, 6, channels)).astype(dtype))
    tex = make(gl.TEXTURE_2D, data, min_filter=filt, mag_filter=filt, wrap_s=gl.REPEAT, wrap_t=gl.REPEAT)
    t = np.float32(0.3)
    coords = np.array([[s, t] for s in NON_FINITE] + [[t, s] for s in NON_FINITE], np.float32)
    got = gl.sample(tex, coords)
    assert np.all(np.isfinite(got)) and np.array_equal(got, gl.sample(tex, coords))
    if dtype == np.uint8 and filt == gl.LINEAR:      # the fixed-point path: fract -> 0
        at_zero = gl.sample(tex, np.array([[0.0, t], [t, 0.0]], np.float32))
        n = len(NON_FINITE)
        assert np.array_equal(got[:n], np.broadcast_to(at_zero[0], (n, 4)))
        assert np.array_equal(got[n:], np.broadcast_to(at_zero[1], (n, 4)))


def test_cube_zero_direction_reads_the_centre_of_positive_z():
    """Direction (0, 0, 0) is undefined in GL (table 8.18 divides by |m_a| = 0); refrender takes the
    tie rule's face (+Z) at its centre, s = t = 1/2, instead of dividing by zero."""
    rng = np.random.default_rng(32)
    storage = rng.integers(0, 256, (6, 4, 4, 4), dtype=np.uint8)
    tex = make(gl.TEXTURE_CUBE_MAP, storage, min_filter=gl.LINEAR, mag_filter=gl.LINEAR,
               wrap_s=gl.CLAMP_TO_EDGE, wrap_t=gl.CLAMP_TO_EDGE)
    got = gl.sample(tex, np.array([[0.0, 0.0, 0.0], [-0.0, 0.0, -0.0]], np.float32))
    # +Z face centre on a 4x4 face: u = v = 2, so LINEAR averages texels (1..2, 1..2) with weights 1/2
    centre = storage[4, 1:3, 1:3].astype(np.int64)
    row = (centre[:, 0] * 128 + centre[:, 1] * 128 + 128) >> 8          # llvmpipe's 8-bit lerp, w = 128
    value = (row[0] * 128 + row[1] * 128 + 128) >> 8
    expected = value.astype(np.float32) * np.float32(1.0 / 255.0)
    assert np.array_equal(got, np.stack([expected, expected]))


@pytest.mark.parametrize("size", [5, 7, 37, 16])
def test_nearest_repeat_is_the_spec_but_for_rounding_at_texel_boundaries(size):
    """GL 4.3 §8.14.2 NEAREST: texel wrap(floor(u)), u = w_t * s (eq. 8.7), REPEAT's
    fmod(i, size) (table 8.19), here in exact arithmetic (float64: s * size is exact for a float32
    s). refrender follows llvmpipe (itrunc(fract_safe(s) * size) in float32 on sizes that are not
    powers of two, floor(s * size) & (size - 1) on powers of two; docs/semantics.md), which is the
    spec's texel wherever u is further than size * 2^-22 from an integer (fract(s) and the product
    each round by at most size * 2^-24), and within that distance the spec's texel or a neighbour:
    the spec leaves the rounding of u to the implementation."""
    rng = np.random.default_rng(13)
    storage = np.arange(size, dtype=np.float32).reshape(1, 1, size, 1)
    tex = make(gl.TEXTURE_2D, storage, min_filter=gl.NEAREST, mag_filter=gl.NEAREST, wrap_s=gl.REPEAT,
               wrap_t=gl.REPEAT)
    k = np.arange(-3 * size, 3 * size + 1)
    b = (k.astype(np.float32) / np.float32(size)).astype(np.float32)
    s = np.concatenate([b, np.nextafter(b, np.float32(-9)), np.nextafter(b, np.float32(9)),
                        ((k + 0.5) / size).astype(np.float32), ((k + 0.25) / size).astype(np.float32),
                        np.float32([1.4, -0.6, 2.2]), rng.uniform(-3, 3, 1000).astype(np.float32)])
    s = s[(s == 0) | (np.abs(s) >= np.finfo(np.float32).tiny)]          # no denormals
    got = gl.sample(tex, np.stack([s, np.full_like(s, 0.5)], 1))[:, 0].astype(np.int64)
    u = s.astype(np.float64) * size
    spec = np.mod(np.floor(u), size).astype(np.int64)
    near = np.abs(u - np.rint(u)) <= size * 2.0**-22
    assert np.array_equal(got[~near], spec[~near])
    assert np.all((got[near] == spec[near]) | (got[near] == (spec[near] + 1) % size)
                  | (got[near] == (spec[near] - 1) % size))
    assert 0.05 < near.mean() < 0.5                     # both kinds of coordinate are there
    if size == 5:     # s = 1.4f = 1.39999998: u = 6.9999999, texel 1 (floor(float32(s * 5)) = 7 would read 2)
        assert got[np.flatnonzero(s == np.float32(1.4))[0]] == 1
