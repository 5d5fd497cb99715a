"""Lanes (refrender/raster/engine/lanes.py): shading eight fragments at once must give, lane by lane,
the bits that shading one fragment at a time gives. The expected values here are the scalar
path's, which the rest of the suite checks against the spec and against llvmpipe; what these
tests establish is that the SIMD form is the same function, bit for bit, including NaN,
infinities, signed zeros, every texture path and the pipeline around the shader."""

import numpy as np
import pytest
from numba import njit

from refrender import raster as gl
from refrender.errors import UserError
from refrender.raster import formats
from refrender.raster.engine import lanes as L
from refrender.raster.engine.masks import all_, any_, floor, lane_true, not_, select, sqrt
from shaders_for_tests import fs_lanes_mix, fs_masked_branch, fs_value_branch, program

SPECIAL = np.array([np.nan, np.inf, -np.inf, 0.0, -0.0, 1e-42, -1e-42, 1e30, -1e30, 0.5, 1.0, -2.5,
                    3.0, 2.0 ** 31, 1 - 1e-8], np.float32)
F05 = np.float32(0.5)
F3 = np.float32(3.0)


def values(rng, n):
    v = rng.normal(0, 4, n).astype(np.float32)
    mask = rng.random(n) < 0.3
    v[mask] = rng.choice(SPECIAL, mask.sum())
    return v


@njit(cache=True, error_model="numpy")
def arithmetic(a, b):
    """Every lanes operator, with float32 constants on either side and an accumulator. (IEEE
    division by zero, as GLSL and as lanes always do: numba's default error model would raise.)"""
    acc = np.float32(0.0)
    for k in range(3):
        acc += a * b - (a + F05) / (b - F3)
        acc -= -a * F05
        acc *= F05
        acc /= b + np.float32(k)
    return acc, F3 - a, F05 / b


@njit(cache=True)
def arithmetic_lanes(rows, outs):
    for g in range(0, rows.shape[1], L.WIDTH):
        x = L.lanes_rows(rows, g)
        r = arithmetic(x[0], x[1])
        o = L.lanes_out(outs, g)
        for c in range(3):
            o[0, c] = r[c]


@njit(cache=True)
def arithmetic_scalar(rows, outs):
    for i in range(rows.shape[1]):
        r = arithmetic(rows[0, i], rows[1, i])
        for c in range(3):
            outs[0, c, i] = r[c]


def same_bits(a, b):
    """Equal as float32 values, NaN equal to NaN (payloads may differ: every NaN is NaN in GL)."""
    return np.array_equal(a, b, equal_nan=True) and np.array_equal(np.signbit(a) | np.isnan(a),
                                                                    np.signbit(b) | np.isnan(b))


def test_arithmetic_is_the_scalar_arithmetic_per_lane():
    rng = np.random.default_rng(61)
    rows = np.stack([values(rng, 4096), values(rng, 4096)])
    ours, scalar = np.zeros((1, 4, 4096), np.float32), np.zeros((1, 4, 4096), np.float32)
    arithmetic_lanes(rows, ours)
    arithmetic_scalar(rows, scalar)
    assert same_bits(ours[0, :3], scalar[0, :3])


@njit(cache=True, error_model="numpy")
def choices(a, b):
    """Every mask operation (engine/masks.py) and the lanes math, on float32 or on lanes."""
    lt, le, gt, ge, eq, ne = a < b, a <= b, a > b, a >= b, a == b, a != b
    m = (lt & not_(eq)) | (gt ^ ge) | (ne & (b != b))
    v = select(m, sqrt(abs(a)), floor(b))
    v = select(le, v, select(ge, a - b, b))
    w = select(eq | (a != a), F05, a * b)
    if any_(lt):                     # work only some lane needs, kept through the same mask
        w = select(lt, w + F3, w)
    if not all_(ge):
        w = select(ge, w, w - F05)
    return v, w, select(ne, F3, -F3)


@njit(cache=True)
def choices_lanes(rows, outs, kept):
    for g in range(0, rows.shape[1], L.WIDTH):
        x = L.lanes_rows(rows, g)
        r = choices(x[0], x[1])
        o = L.lanes_out(outs, g)
        for c in range(3):
            o[0, c] = r[c]
        m = x[0] < x[1]
        for k in range(L.WIDTH):
            kept[g + k] = lane_true(m, k)


@njit(cache=True)
def choices_scalar(rows, outs, kept):
    for i in range(rows.shape[1]):
        r = choices(rows[0, i], rows[1, i])
        for c in range(3):
            outs[0, c, i] = r[c]
        kept[i] = lane_true(rows[0, i] < rows[1, i], 0)


def test_masks_make_the_scalar_choices_per_lane():
    """Comparisons (NaN included), &, |, ^, not_, select, any_, all_, lane_true, sqrt, floor and
    abs: each lane gets what the scalar code computes for that fragment."""
    rng = np.random.default_rng(62)
    rows = np.stack([values(rng, 4096), values(rng, 4096)])
    rows[1, :512] = rows[0, :512]                       # equal operands too
    ours, scalar = np.zeros((1, 4, 4096), np.float32), np.zeros((1, 4, 4096), np.float32)
    kept_ours, kept_scalar = np.zeros(4096, np.bool_), np.zeros(4096, np.bool_)
    choices_lanes(rows, ours, kept_ours)
    choices_scalar(rows, scalar, kept_scalar)
    assert same_bits(ours[0, :3], scalar[0, :3])
    assert np.array_equal(kept_ours, kept_scalar) and 0.2 < kept_ours.mean() < 0.8


@njit(cache=True)
def lookups_2d(h, coords, outs):
    for g in range(0, coords.shape[1], L.WIDTH):
        x = L.lanes_rows(coords, g)
        r = gl.texture_2d(h, x[0], x[1])
        o = L.lanes_out(outs, g)
        for c in range(4):
            o[0, c] = r[c]


@njit(cache=True)
def lookups_3d(h, coords, outs):
    for g in range(0, coords.shape[1], L.WIDTH):
        x = L.lanes_rows(coords, g)
        if h.target == gl.TEXTURE_2D_ARRAY:   # the same three coordinates (s, t, layer)
            r = gl.texture_2d_array(h, x[0], x[1], x[2])
        else:
            r = gl.texture_3d(h, x[0], x[1], x[2])
        o = L.lanes_out(outs, g)
        for c in range(4):
            o[0, c] = r[c]


@njit(cache=True)
def lookups_cube(h, coords, outs):
    for g in range(0, coords.shape[1], L.WIDTH):
        x = L.lanes_rows(coords, g)
        r = gl.texture_cube(h, x[0], x[1], x[2])
        o = L.lanes_out(outs, g)
        for c in range(4):
            o[0, c] = r[c]


LOOKUPS = {gl.TEXTURE_2D: lookups_2d, gl.TEXTURE_3D: lookups_3d, gl.TEXTURE_CUBE_MAP: lookups_cube,
           gl.TEXTURE_2D_ARRAY: lookups_3d}


TEXTURES = [(gl.TEXTURE_2D, (1, 5, 8)), (gl.TEXTURE_2D, (1, 8, 4)), (gl.TEXTURE_3D, (3, 5, 6)),
            (gl.TEXTURE_3D, (4, 8, 2)), (gl.TEXTURE_CUBE_MAP, (6, 8, 8)), (gl.TEXTURE_CUBE_MAP, (6, 5, 5)),
            (gl.TEXTURE_2D_ARRAY, (3, 5, 6)), (gl.TEXTURE_2D_ARRAY, (4, 8, 4))]


@pytest.mark.parametrize("fmt", ["RGBA8", "R8", "RG8", "SRGB8_ALPHA8", "RGBA32F"])
@pytest.mark.parametrize("target, shape", TEXTURES)
def test_lookups_are_the_scalar_lookups_per_lane(target, shape, fmt):
    """Fixed-point lanes lookups (RGBA8 / RG8 / R8 LINEAR with REPEAT or CLAMP_TO_EDGE,
    power-of-two sizes or not) and the lane-by-lane fallback (NEAREST, float formats,
    SRGB8_ALPHA8, CLAMP_TO_BORDER, MIRRORED_REPEAT, the incomplete texture), at random, special
    and zero coordinates."""
    rng = np.random.default_rng(62)
    f = formats.BY_ENUM[getattr(gl, fmt)]
    internal, channels, dtype = f.gl_enum, f.channels, f.dtype
    dim = 2 if target == gl.TEXTURE_2D else 3
    n = 256
    for filt in (gl.LINEAR, gl.NEAREST, gl.LINEAR_MIPMAP_LINEAR):
        for wrap in (gl.REPEAT, gl.CLAMP_TO_EDGE, gl.CLAMP_TO_BORDER, gl.MIRRORED_REPEAT):
            data = (rng.integers(0, 256, shape + (channels,), dtype=np.uint8) if dtype == np.uint8
                    else rng.random(shape + (channels,)).astype(np.float32))
            tex = gl.Texture(target, shape[2], shape[1],
                             depth=shape[0] if target in (gl.TEXTURE_3D, gl.TEXTURE_2D_ARRAY) else 1,
                             internal_format=internal, data=data)
            tex.set_parameters(min_filter=filt, mag_filter=gl.NEAREST if filt == gl.NEAREST else gl.LINEAR,
                               wrap_s=wrap, wrap_t=wrap, wrap_r=wrap, border_color=(0.25, 0.5, 1.0, 0.75))
            coords = np.zeros((3, n), np.float32)
            coords[:dim] = rng.uniform(-3, 3, (dim, n))
            mask = rng.random((dim, n)) < 0.1
            coords[:dim][mask] = rng.choice(SPECIAL, mask.sum())
            coords[:, :8] = 0.0
            h = tex.handle()
            expected = gl.sample(h, coords[:dim].T.copy())
            outs = np.zeros((1, 4, n), np.float32)
            LOOKUPS[target](h, coords, outs)
            assert same_bits(outs[0].T, expected), (filt, wrap)


def draw_mix(lanes, size=70, trace=None):
    """A draw through every stage around a lanes shader: depth test, blending, two outputs
    (RGBA8, RGBA32F), back faces discarded, textures by both paths, the pixel trace."""
    rng = np.random.default_rng(63)
    n = 120
    clip = np.concatenate([rng.uniform(-1.2, 1.2, (3 * n, 2)), rng.uniform(-0.9, 0.9, (3 * n, 1)),
                           rng.uniform(0.5, 1.5, (3 * n, 1))], 1)
    clip[:, :3] *= clip[:, 3:4]
    attribs = np.concatenate([clip, rng.uniform(0, 1, (3 * n, 4))], 1).astype(np.float32)
    cube = gl.Texture(gl.TEXTURE_CUBE_MAP, 16, 16, data=rng.integers(0, 256, (6, 16, 16, 4), dtype=np.uint8))
    vol = gl.Texture(gl.TEXTURE_3D, 8, 6, depth=5, data=rng.integers(0, 256, (5, 6, 8, 4), dtype=np.uint8))
    flat = gl.Texture(gl.TEXTURE_2D, 7, 5, internal_format=gl.RGBA32F, data=rng.random((1, 5, 7, 4)).astype(np.float32))
    for tex, wrap in ((cube, gl.CLAMP_TO_EDGE), (vol, gl.REPEAT), (flat, gl.CLAMP_TO_BORDER)):
        tex.set_parameters(min_filter=gl.LINEAR, mag_filter=gl.LINEAR, wrap_s=wrap, wrap_t=wrap, wrap_r=wrap)
    fb = gl.Framebuffer(size, size, colors=[gl.RGBA8, gl.RGBA32F], depth=gl.DEPTH_COMPONENT24)
    fb.clear(color=(0.1, 0.2, 0.3, 1.0), depth=1.0)
    state = gl.State(depth_test=True, blend=[True, False], blend_src=gl.SRC_ALPHA, blend_dst=gl.ONE_MINUS_SRC_ALPHA)
    rows = gl.draw_arrays(fb, state, program(4, fs_lanes_mix, n_outputs=2, lanes=lanes), gl.TRIANGLES, 0, 3 * n,
                          attribs=attribs, uniforms=np.array([1.25], np.float32),
                          textures=(cube.handle(), vol.handle(), flat.handle()), trace=trace)
    return fb, rows


def test_a_lanes_draw_gives_the_bytes_of_a_scalar_draw():
    ours, _ = draw_mix(True)
    scalar, _ = draw_mix(False)
    covered = np.asarray(scalar.depth) < 16777215
    assert 0.3 < covered.mean() < 1.0           # a real test: fragments both written and not
    assert np.array_equal(np.asarray(ours.color[0]), np.asarray(scalar.color[0]))
    assert np.array_equal(np.asarray(ours.color[1]).view(np.uint32), np.asarray(scalar.color[1]).view(np.uint32))
    assert np.array_equal(np.asarray(ours.depth), np.asarray(scalar.depth))


def test_a_lanes_draw_traces_like_a_scalar_draw():
    for x, y in ((35, 35), (10, 60), (3, 3)):
        _, ours = draw_mix(True, trace=(x, y))
        _, scalar = draw_mix(False, trace=(x, y))
        assert ours == scalar


def draw_branches(lanes, trace=None):
    rng = np.random.default_rng(64)
    n = 40
    xy = rng.uniform(-1.1, 1.1, size=(n, 3, 2))
    attribs = np.concatenate([xy, rng.uniform(-0.9, 0.9, size=(n, 3, 1)), np.ones((n, 3, 1)),
                              rng.uniform(-0.5, 1.5, size=(n, 3, 2))], 2).reshape(-1, 6).astype(np.float32)
    fb = gl.Framebuffer(61, 47, colors=[gl.RGBA8], depth=gl.DEPTH_COMPONENT24)
    fb.clear(color=(0.1, 0.2, 0.3, 0.4))
    rows = gl.draw_arrays(fb, gl.State(depth_test=True), program(2, fs_masked_branch, lanes=lanes), gl.TRIANGLES,
                          0, 3 * n, attribs=attribs, trace=trace)
    return fb, rows


def test_a_shader_that_branches_through_masks_draws_the_same_bytes_in_lanes():
    """select, any_ / all_ early exits and a per-fragment discard (the returned mask), in a draw:
    the lanes draw, its depth buffer and its pixel trace are the scalar draw's."""
    ours, _ = draw_branches(True)
    scalar, _ = draw_branches(False)
    written = np.asarray(scalar.depth) < 16777215
    assert 0.2 < written.mean() < 0.95
    assert np.array_equal(np.asarray(ours.color[0]), np.asarray(scalar.color[0]))
    assert np.array_equal(np.asarray(ours.depth), np.asarray(scalar.depth))
    for x, y in ((30, 20), (5, 40), (50, 3)):
        assert draw_branches(True, trace=(x, y))[1] == draw_branches(False, trace=(x, y))[1]


def test_a_shader_with_a_value_branch_is_refused_with_a_clear_error():
    fb = gl.Framebuffer(16, 16)
    attribs = np.array([[-1, -1, 0, 1, 0.2, 0, 0, 1], [3, -1, 0, 1, 0.9, 0, 0, 1], [-1, 3, 0, 1, 0.4, 0, 0, 1]],
                       np.float32)
    with pytest.raises(UserError, match="lanes=True"):
        gl.draw_arrays(fb, gl.State(), program(4, fs_value_branch, lanes=True), gl.TRIANGLES, 0, 3,
                       attribs=attribs)
    gl.draw_arrays(fb, gl.State(), program(4, fs_value_branch), gl.TRIANGLES, 0, 3, attribs=attribs)
    assert np.asarray(fb.color[0])[8, 8, 0] in (0, 255)


@pytest.mark.parametrize("fmt", ["RGBA8", "RGBA32F"])
@pytest.mark.parametrize("target, shape", [(gl.TEXTURE_2D, (1, 3, 5)), (gl.TEXTURE_2D, (1, 5, 37)),
                                           (gl.TEXTURE_3D, (3, 5, 7)), (gl.TEXTURE_2D, (1, 8, 16))])
def test_nearest_repeat_boundaries_are_the_scalar_lookups_per_lane(target, shape, fmt):
    """NEAREST with REPEAT at exact texel boundaries k/size and the floats either side, on sizes that
    are not powers of two (and one that is): the lanes lookup reads, lane by lane, the scalar
    lookup's texel, which is llvmpipe's itrunc(fract_safe(s) * size) (test_texture_reference's
    nearest_repeat_npot; floor(s * size) & (size - 1) on a power of two)."""
    from test_texture_reference import nearest_repeat_npot
    rng = np.random.default_rng(65)
    layers, height, width = shape
    dim = 2 if target == gl.TEXTURE_2D else 3
    k, j, i = np.meshgrid(np.arange(layers), np.arange(height), np.arange(width), indexing="ij")
    index = np.stack([i, j, k, np.full_like(i, 1)], -1)
    data = index.astype(np.uint8) if fmt == "RGBA8" else index.astype(np.float32)
    tex = gl.Texture(target, width, height, depth=layers if target == gl.TEXTURE_3D else 1,
                     internal_format=getattr(gl, fmt), data=data)
    tex.set_parameters(min_filter=gl.NEAREST, mag_filter=gl.NEAREST, wrap_s=gl.REPEAT, wrap_t=gl.REPEAT,
                       wrap_r=gl.REPEAT)
    n = 1024
    coords = np.zeros((3, n), np.float32)
    for d, size in enumerate((width, height, layers)[:dim]):
        b = (rng.integers(-3 * size, 3 * size + 1, n).astype(np.float32) / np.float32(size)).astype(np.float32)
        beside = [b, np.nextafter(b, np.float32(-9)), np.nextafter(b, np.float32(9))]
        coords[d] = np.choose(rng.integers(0, 3, n), beside)
    h = tex.handle()
    expected = gl.sample(h, coords[:dim].T.copy())
    outs = np.zeros((1, 4, n), np.float32)
    LOOKUPS[target](h, coords, outs)
    assert same_bits(outs[0].T, expected)
    scale = np.float32(1 / 255) if fmt == "RGBA8" else np.float32(1)
    for d, size in enumerate((width, height, layers)[:dim]):
        want = (nearest_repeat_npot(coords[d], size) if size & (size - 1)
                else np.floor(coords[d] * np.float32(size)).astype(np.int64) & (size - 1))
        assert np.array_equal(np.rint(expected[:, d] / scale).astype(np.int64), want), d
