"""Depth textures, depth comparison (sampler2DShadow) and 2D array textures (sampler2DArray),
checked against the spec's formulas (GL 4.3 §8.14.2 layer selection and eq. 8.9, §8.23 and
§8.23.1 table 8.22, §11.1.3.2 texelFetch). Where llvmpipe rounds differently from the spec's
formula (a layer at r = k + 1/2 exactly), the test says so and checks llvmpipe's rule, which
tests/raster/test_shadow_array_llvmpipe.py measures on llvmpipe itself."""

import numpy as np
import pytest
from numba import njit

import gltwin
from refrender import raster as gl
from refrender.errors import UserError
from refrender.raster.engine import lanes as L

SEED = 2027
D24 = np.float32(1.0 / 16777215.0)
FUNCS = {gl.NEVER: lambda r, d: np.zeros_like(r, bool), gl.LESS: np.less, gl.EQUAL: np.equal,
         gl.LEQUAL: np.less_equal, gl.GREATER: np.greater, gl.NOTEQUAL: np.not_equal,
         gl.GEQUAL: np.greater_equal, gl.ALWAYS: lambda r, d: np.ones_like(r, bool)}


def depth_texture(fmt, width, height, rng, filt=gl.NEAREST, wrap=gl.CLAMP_TO_EDGE, func=gl.LEQUAL):
    """A 2D depth texture of random depths with compare mode COMPARE_REF_TO_TEXTURE; (texture,
    the depths as sampled (height, width) float32)."""
    tex = gl.Texture(gl.TEXTURE_2D, width, height, internal_format=fmt)
    if fmt == gl.DEPTH_COMPONENT24:
        k = rng.integers(0, 2 ** 24, (height, width)).astype(np.uint32)
        tex.upload(k)
        depths = k.astype(np.float32) * D24
    else:
        depths = rng.random((height, width)).astype(np.float32)
        tex.upload(depths)
    tex.set_parameters(min_filter=filt, mag_filter=filt, wrap_s=wrap, wrap_t=wrap,
                       compare_mode=gl.COMPARE_REF_TO_TEXTURE, compare_func=func)
    return tex, depths


def test_compare_parameters_have_gls_defaults_and_are_checked():
    tex = gl.Texture(gl.TEXTURE_2D, 2, 2, internal_format=gl.DEPTH_COMPONENT24)
    assert (tex.compare_mode, tex.compare_func) == (gl.NONE, gl.LEQUAL)      # table 23.15
    with pytest.raises(UserError):
        tex.set_parameters(compare_mode=gl.LEQUAL)
    with pytest.raises(UserError):
        tex.set_parameters(compare_func=gl.COMPARE_REF_TO_TEXTURE)
    with pytest.raises(UserError):
        tex.upload(np.full((2, 2), 2 ** 24, np.uint32))                    # beyond 24 bits
    with pytest.raises(UserError):
        gl.Texture(gl.TEXTURE_3D, 2, 2, depth=2, internal_format=gl.DEPTH_COMPONENT24)
    # the compare func is in the handle's type only with compare mode on, and only for depth formats
    plain = tex.handle().format
    tex.set_parameters(compare_mode=gl.COMPARE_REF_TO_TEXTURE)
    assert tex.handle().format is not plain
    colour = gl.Texture(gl.TEXTURE_2D, 2, 2).set_parameters(compare_mode=gl.COMPARE_REF_TO_TEXTURE)
    assert colour.handle().format is gl.Texture(gl.TEXTURE_2D, 2, 2).handle().format


@pytest.mark.parametrize("fmt", [gl.DEPTH_COMPONENT24, gl.DEPTH_COMPONENT32F])
def test_a_depth_texture_without_comparison_samples_as_d_0_0_1(fmt):
    """§8.23 with table 15.1: a DEPTH_COMPONENT texel is (d, 0, 0, 1); DEPTH_COMPONENT24's d is
    k / (2^24 - 1) (eq. 2.1), computed k * (1/(2^24 - 1)) in float32 as llvmpipe."""
    rng = np.random.default_rng(SEED)
    tex, depths = depth_texture(fmt, 13, 7, rng)
    tex.set_parameters(compare_mode=gl.NONE)
    j, i = np.meshgrid(np.arange(7), np.arange(13), indexing="ij")
    centres = np.stack([(i.ravel() + 0.5) / 13, (j.ravel() + 0.5) / 7], 1).astype(np.float32)
    got = gl.sample(tex, centres)
    assert np.array_equal(got[:, 0], depths.ravel())
    assert np.array_equal(got[:, 1:], np.tile(np.float32([0, 0, 1]), (len(got), 1)))
    fetched = gl.fetch(tex, np.stack([i.ravel(), j.ravel()], 1))
    assert np.array_equal(fetched, got)
    if fmt == gl.DEPTH_COMPONENT24:     # within an ulp of the exact k / (2^24 - 1)
        exact = tex.storage[0, :, :, 0].astype(np.float64) / 16777215
        assert np.abs(depths - exact).max() <= 2.0 ** -23


@pytest.mark.parametrize("fmt", [gl.DEPTH_COMPONENT24, gl.DEPTH_COMPONENT32F])
@pytest.mark.parametrize("func", list(FUNCS))
def test_nearest_comparison_is_table_8_22(fmt, func):
    """NEAREST: r = 1 if D_ref FUNC D_t else 0 (table 8.22) for the texel NEAREST reads, with
    D_ref clamped to [0, 1] for the fixed-point format only (§8.23.1). Refs: every stored
    depth exactly (the LEQUAL / LESS edge), the floats beside it, and refs outside [0, 1]."""
    rng = np.random.default_rng([SEED, func])
    tex, depths = depth_texture(fmt, 13, 7, rng, func=func)
    j, i = np.meshgrid(np.arange(7), np.arange(13), indexing="ij")
    centres = np.stack([(i.ravel() + 0.5) / 13, (j.ravel() + 0.5) / 7], 1).astype(np.float32)
    d = depths.ravel()
    refs = [d, np.nextafter(d, np.float32(-1)), np.nextafter(d, np.float32(2)),
            np.full_like(d, -0.5), np.full_like(d, 1.5), np.full_like(d, 0.0), np.full_like(d, 1.0)]
    for ref in refs:
        ref = ref.astype(np.float32)
        got = gl.sample_shadow(tex, np.concatenate([centres, ref[:, None]], 1))
        clamped = np.clip(ref, 0, 1) if fmt == gl.DEPTH_COMPONENT24 else ref
        assert np.array_equal(got, FUNCS[func](clamped, d).astype(np.float32))


@pytest.mark.parametrize("size", [(16, 16), (13, 7)])
def test_nearest_comparison_reads_the_spec_texel_either_side_of_a_boundary(size):
    """The texel compared is NEAREST's (§8.14.2: wrap(floor(u))): just left and right of each
    texel boundary i / width the comparison follows texel i - 1 and texel i."""
    rng = np.random.default_rng([SEED, *size])
    width, height = size
    tex, depths = depth_texture(gl.DEPTH_COMPONENT24, width, height, rng)
    b = (np.arange(1, width) / np.float32(width)).astype(np.float32)
    t = np.full_like(b, (0.5 + 2) / height)
    for side, texel in ((np.nextafter(b, np.float32(0)), np.arange(width - 1)), (np.nextafter(b, np.float32(1)),
                                                                                np.arange(1, width))):
        ref = depths[2, texel]
        got = gl.sample_shadow(tex, np.stack([side, t, ref], 1))
        assert np.all(got == 1.0)                                   # LEQUAL at its own depth
        lower = np.nextafter(ref, np.float32(2))                    # just above: fails unless equal depths
        got = gl.sample_shadow(tex, np.stack([side, t, lower], 1))
        assert np.array_equal(got, (lower <= ref).astype(np.float32))


@pytest.mark.parametrize("fmt", [gl.DEPTH_COMPONENT24, gl.DEPTH_COMPONENT32F])
@pytest.mark.parametrize("wrap", [gl.REPEAT, gl.CLAMP_TO_EDGE, gl.MIRRORED_REPEAT])
@pytest.mark.parametrize("size", [(16, 16), (13, 7)])
def test_linear_comparison_filters_the_four_results(fmt, wrap, size):
    """LINEAR (§8.23.1 lets an implementation filter the results of comparing each texel with
    eq. 8.9): each of the four texels of eq. 8.8 compared, the 0/1 results weighted by
    (1 - alpha)(1 - beta), alpha (1 - beta), ... The result is within 2^-16 of the exact
    weighted sum (the float32 rounding of u = s * width, |u| < 40), 1 when all four pass, 0 when none does, and the four texels are the spec's
    (a ref above every depth fails everywhere, one below passes everywhere)."""
    rng = np.random.default_rng([SEED, wrap, *size])
    width, height = size
    tex, depths = depth_texture(fmt, width, height, rng, filt=gl.LINEAR, wrap=wrap)
    n = 4096
    st = rng.uniform(-1.5, 2.5, (n, 2)).astype(np.float32)
    ref = rng.choice(depths.ravel(), n).astype(np.float32)
    got = gl.sample_shadow(tex, np.concatenate([st, ref[:, None]], 1))
    # the spec's texels and weights (eq. 8.8), in float64
    u, v = st[:, 0].astype(np.float64) * width - 0.5, st[:, 1].astype(np.float64) * height - 0.5
    i0, j0 = np.floor(u).astype(int), np.floor(v).astype(int)
    alpha, beta = u - i0, v - j0

    def wrapped(i, size):
        if wrap == gl.REPEAT:
            return i % size
        if wrap == gl.CLAMP_TO_EDGE:
            return np.clip(i, 0, size - 1)
        m = i % (2 * size) - size
        return size - 1 - np.where(m < 0, -(1 + m), m)

    total = np.zeros(n)
    for di, wi in ((0, 1 - alpha), (1, alpha)):
        for dj, wj in ((0, 1 - beta), (1, beta)):
            d = depths[wrapped(j0 + dj, height), wrapped(i0 + di, width)]
            total += wi * wj * (ref <= d)
    assert np.abs(got - total).max() <= 2.0 ** -16
    assert np.all(got[total == 1.0] == 1.0) and np.all(got[total == 0.0] == 0.0)
    for beyond, expected in ((np.float32(1.5), 0.0), (np.float32(-0.5), 1.0)):
        coords = np.concatenate([st, np.full((n, 1), beyond, np.float32)], 1)
        if fmt == gl.DEPTH_COMPONENT24 and beyond > 1:
            continue                      # clamped to 1.0, which passes where a depth is 1.0
        assert np.all(gl.sample_shadow(tex, coords) == expected)


def test_a_depth_only_pass_renders_the_texture_a_later_lookup_compares():
    """A depth texture's layer is a depth attachment of a framebuffer without colour buffers
    (§9.2.8, §9.4: a framebuffer needs no colour attachment); the draw writes the texture's
    storage, and a later shadow lookup compares against what it wrote."""
    tex = gl.Texture(gl.TEXTURE_2D, 32, 16, internal_format=gl.DEPTH_COMPONENT24)
    fb = gl.Framebuffer(32, 16, colors=(), depth=tex.storage[0, :, :, 0])
    fb.clear(depth=1.0)
    prog = gl.Program(vertex=gltwin.pass_through_vs, fragment=gltwin.colour_fs, n_vs_out=4,
                      interpolation=(gl.FLAT,) * 4)
    tri = np.array([[-1, -1, -0.5, 1, 1, 0, 0, 1], [1, -1, 0.5, 1, 1, 0, 0, 1], [-1, 1, 0.0, 1, 1, 0, 0, 1]],
                   np.float32)
    gl.draw_arrays(fb, gl.State(depth_test=True), prog, gl.TRIANGLES, 0, 3, attribs=tri)
    written = tex.storage[0, :, :, 0].copy()
    assert (written < 16777215).sum() > 100 and (written == 16777215).sum() > 100
    tex.set_parameters(min_filter=gl.NEAREST, mag_filter=gl.NEAREST, compare_mode=gl.COMPARE_REF_TO_TEXTURE)
    j, i = np.meshgrid(np.arange(16), np.arange(32), indexing="ij")
    d = written.astype(np.float32) * D24
    for ref in (d, np.nextafter(d, np.float32(2))):
        coords = np.stack([(i.ravel() + 0.5) / 32, (j.ravel() + 0.5) / 16, ref.ravel()], 1).astype(np.float32)
        clamped = np.minimum(ref.ravel(), np.float32(1))          # D_ref clamped to [0, 1] (§8.23.1)
        assert np.array_equal(gl.sample_shadow(tex, coords), (clamped <= d.ravel()).astype(np.float32))


# ---- 2D arrays ----

def array_texture(fmt, shape, rng, filt, wrap):
    layers, height, width = shape
    data = (rng.integers(0, 256, shape + (4,), dtype=np.uint8) if fmt == gl.RGBA8
            else rng.random(shape + (4,)).astype(np.float32))
    tex = gl.Texture(gl.TEXTURE_2D_ARRAY, width, height, depth=layers, internal_format=fmt, data=data)
    tex.set_parameters(min_filter=filt, mag_filter=filt, wrap_s=wrap, wrap_t=wrap, border_color=(0.2, 0.4, 0.6, 0.8))
    return tex, data


def spec_layer(r, layers):
    """§8.14.2: clamp(floor(r + 1/2), 0, layers - 1)."""
    return np.clip(np.floor(r.astype(np.float64) + 0.5), 0, layers - 1).astype(int)


@pytest.mark.parametrize("shape", [(4, 16, 16), (3, 7, 13)])
def test_the_layer_is_the_spec_layer_and_ties_go_to_even(shape):
    """The layer: the spec's clamp(floor(r + 1/2), 0, layers - 1) everywhere but at r = k + 1/2
    exactly, where llvmpipe rounds to the even neighbour (lp_build_iround, round-to-nearest-even;
    0.5 -> 0, 1.5 -> 2); negative r -> layer 0, r beyond the last -> the last; NaN and
    |r| >= 2^31 -> layer 0 (the CPU's float -> int conversion gives INT_MIN there)."""
    layers = shape[0]
    tex = gl.Texture(gl.TEXTURE_2D_ARRAY, shape[2], shape[1], depth=layers)
    for k in range(layers):
        tex.storage[k, ..., 0] = 10 * k + 5
    tex.set_parameters(min_filter=gl.NEAREST, mag_filter=gl.NEAREST)
    halves = np.arange(-2, layers + 2, dtype=np.float32) + np.float32(0.5)
    r = np.concatenate([np.linspace(-3, layers + 3, 997, dtype=np.float32), halves,
                        np.nextafter(halves, np.float32(-10)), np.nextafter(halves, np.float32(10))]).astype(np.float32)
    coords = np.stack([np.full_like(r, 0.5), np.full_like(r, 0.5), r], 1)
    got = np.rint(gl.sample(tex, coords)[:, 0] * 255).astype(int)
    expected = spec_layer(r, layers)
    tie = (r - np.floor(r)) == 0.5
    assert np.array_equal(got[~tie], 10 * expected[~tie] + 5)
    assert np.array_equal(got[tie], 10 * np.clip(np.rint(r[tie]), 0, layers - 1).astype(int) + 5)
    special = np.array([np.nan, np.inf, -np.inf, 2.0 ** 31, 3e9, -3e9, 2.0 ** 31 - 128, 1e30], np.float32)
    got = gl.sample(tex, np.stack([np.full_like(special, 0.5), np.full_like(special, 0.5), special], 1))[:, 0]
    expected = np.array([0, 0, 0, 0, 0, 0, layers - 1, 0]) * 10 + 5
    assert np.array_equal(np.rint(got * 255).astype(int), expected)


@pytest.mark.parametrize("fmt", [gl.RGBA8, gl.RGBA32F])
@pytest.mark.parametrize("filt", [gl.NEAREST, gl.LINEAR])
@pytest.mark.parametrize("wrap", [gl.REPEAT, gl.CLAMP_TO_EDGE, gl.CLAMP_TO_BORDER, gl.MIRRORED_REPEAT])
@pytest.mark.parametrize("shape", [(4, 16, 16), (3, 7, 13)])
def test_an_array_lookup_is_the_2d_lookup_of_its_layer(fmt, filt, wrap, shape):
    """Within the layer, NEAREST and LINEAR filter that layer alone (§8.14.2: no filtering
    across layers): bit for bit the lookup of a 2D texture holding that layer, with the same
    parameters (RGBA8 LINEAR by the 8.8 fixed-point path, the rest by the float path)."""
    rng = np.random.default_rng([SEED, filt, wrap, *shape])
    tex, data = array_texture(fmt, shape, rng, filt, wrap)
    layers, height, width = shape
    n = 1024
    st = rng.uniform(-1.5, 2.5, (n, 2)).astype(np.float32)
    r = rng.uniform(-1.5, layers + 0.5, n).astype(np.float32)
    got = gl.sample(tex, np.concatenate([st, r[:, None]], 1))
    layer = np.clip(np.rint(r), 0, layers - 1).astype(int)
    for k in range(layers):
        flat = gl.Texture(gl.TEXTURE_2D, width, height, internal_format=fmt, data=data[k])
        flat.set_parameters(min_filter=filt, mag_filter=filt, wrap_s=wrap, wrap_t=wrap, border_color=(0.2, 0.4, 0.6, 0.8))
        assert np.array_equal(got[layer == k], gl.sample(flat, st[layer == k]))


def test_texel_fetch_takes_the_layer_as_given():
    rng = np.random.default_rng(SEED)
    tex, data = array_texture(gl.RGBA8, (3, 7, 13), rng, gl.NEAREST, gl.REPEAT)
    ijk = np.stack([rng.integers(0, 13, 300), rng.integers(0, 7, 300), rng.integers(0, 3, 300)], 1)
    assert np.array_equal(gl.fetch(tex, ijk), data[ijk[:, 2], ijk[:, 1], ijk[:, 0]].astype(np.float32)
                          * np.float32(1 / 255))
    outside = gl.fetch(tex, np.array([[0, 0, 3], [0, 0, -1]]))
    assert np.all(outside == 0)                        # out of range: the zero texel, as 2D and 3D


# ---- lanes: the same bits lane by lane ----

@njit(cache=True)
def shadow_lanes(h, coords, outs):
    for g in range(0, coords.shape[1], L.WIDTH):
        x = L.lanes_rows(coords, g)
        o = L.lanes_out(outs, g)
        o[0, 0] = gl.texture_2d_shadow(h, x[0], x[1], x[2])


def test_lanes_shadow_lookups_are_the_scalar_lookups_per_lane():
    """texture_2d_shadow on f32x8 (lane by lane through the scalar lookup); the 2D array's lanes
    form is checked with the other targets in test_lanes.py."""
    rng = np.random.default_rng([SEED, 8])
    special = np.array([np.nan, np.inf, -np.inf, 0.0, -0.0, 0.5, 1.5, 1.0, 2.0 ** 31], np.float32)
    n = 256
    coords = rng.uniform(-1.5, 4.5, (3, n)).astype(np.float32)
    mask = rng.random((3, n)) < 0.1
    coords[mask] = rng.choice(special, mask.sum())
    for filt in (gl.NEAREST, gl.LINEAR):
        for fmt in (gl.DEPTH_COMPONENT24, gl.DEPTH_COMPONENT32F):
            tex, _ = depth_texture(fmt, 13, 7, rng, filt=filt, wrap=gl.REPEAT)
            outs = np.zeros((1, 1, n), np.float32)
            shadow_lanes(tex.handle(), coords, outs)
            assert np.array_equal(outs[0, 0], gl.sample_shadow(tex, coords.T.copy()), equal_nan=True)
