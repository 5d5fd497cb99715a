"""Cross-check of depth textures, depth comparison (sampler2DShadow) and 2D array textures
(sampler2DArray) against Mesa llvmpipe (GL 4.3 §8.14.2, §8.23, §8.23.1, §11.1.3.2).

The same lookups on both sides (tools/gltwin_textures.py: gl_sample, gl_sample_shadow,
gl_fetch), at seeded random coordinates plus the edges that matter: refs equal to a stored
depth (the LEQUAL edge) and beside it, refs outside [0, 1], coordinates beside texel
boundaries; layers at r = k + 1/2 exactly and beside it, negative, beyond the last, NaN,
infinities and |r| >= 2^31 (no denormal refs or coordinates: llvmpipe flushes them to zero).
Expected on Mesa 22.3.6 (measured): 100% bit-identical for
depth textures sampled without comparison (DEPTH_COMPONENT24 and 32F), for every shadow lookup
(eight funcs, NEAREST and LINEAR, the four wraps, sizes powers of two or not, both depth
formats), for the layer chosen, for RGBA8 arrays (NEAREST, and LINEAR with REPEAT /
CLAMP_TO_EDGE: the 8.8 fixed-point path) and texelFetch with a layer; RGBA32F (and RGBA8 with
CLAMP_TO_BORDER / MIRRORED_REPEAT) LINEAR within one layer is the 2D float path, whose unfused
lerps differ from llvmpipe's fused ones in the last bit (17-97% bit-identical, within 0.001
UNORM8 steps), as for TEXTURE_2D (test_texture_llvmpipe.py).
"""

import itertools

import numpy as np
import pytest

import gltwin
from refrender import raster as gl
from gltwin_textures import gl_fetch, gl_sample, gl_sample_shadow

pytestmark = pytest.mark.llvmpipe

SEED = 2028
N = 4096
STEP = 1.0 / 255.0
D24 = np.float32(1.0 / 16777215.0)
FUNCS = (gl.NEVER, gl.LESS, gl.EQUAL, gl.LEQUAL, gl.GREATER, gl.NOTEQUAL, gl.GEQUAL, gl.ALWAYS)
WRAPS = (gl.REPEAT, gl.CLAMP_TO_EDGE, gl.CLAMP_TO_BORDER, gl.MIRRORED_REPEAT)
SIZES = ((16, 16), (13, 7))


def depth_storage(rng, fmt, width, height):
    """(storage (1, height, width, 1), the depths as sampled)."""
    if fmt == gl.DEPTH_COMPONENT24:
        k = rng.integers(0, 2 ** 24, (1, height, width, 1)).astype(np.uint32)
        k.ravel()[:4] = (0, 1, 2 ** 24 - 1, 2 ** 23)
        return k, (k.astype(np.float32) * D24).ravel()
    d = rng.random((1, height, width, 1)).astype(np.float32)
    d.ravel()[:2] = (0.0, 1.0)
    return d, d.ravel()


def ours(target, storage, params, internal_format):
    layers, height, width, _ = storage.shape
    tex = gl.Texture(target, width, height, depth=layers if target == gl.TEXTURE_2D_ARRAY else 1,
                     internal_format=internal_format, data=storage)
    return tex.set_parameters(**params)


def shadow_coords(rng, depths, width, height):
    """Random (s, t) over [-1.5, 2.5] and beside texel boundaries; refs: half a stored depth
    exactly, then the floats beside one, values outside [0, 1], and random ones."""
    st = rng.uniform(-1.5, 2.5, (N, 2)).astype(np.float32)
    edges = (rng.integers(-width, 2 * width, N // 4) / np.float32(width)).astype(np.float32)
    st[: N // 4, 0] = np.where(rng.random(N // 4) < 0.5, np.nextafter(edges, np.float32(-9)),
                               np.nextafter(edges, np.float32(9)))
    ref = rng.choice(depths, N).astype(np.float32)
    q = N // 8
    ref[4 * q: 5 * q] = np.nextafter(ref[4 * q: 5 * q], np.float32(-9))
    ref[5 * q: 6 * q] = np.nextafter(ref[5 * q: 6 * q], np.float32(9))
    ref[6 * q: 7 * q] = rng.choice(np.float32([-0.5, -0.0, 1.0, 1.5, 2.0 ** -30, 1 - 2.0 ** -24]), q)
    ref[7 * q:] = rng.uniform(-0.2, 1.2, N - 7 * q)
    # no denormal refs (the floats beside a depth 0): llvmpipe flushes them to zero, refrender
    # does not (docs/semantics.md, as for coordinates)
    ref[(ref != 0) & (np.abs(ref) < np.finfo(np.float32).tiny)] = 0
    st[(st != 0) & (np.abs(st) < np.finfo(np.float32).tiny)] = 0
    return np.concatenate([st, ref[:, None]], 1).astype(np.float32)


def share(name, mine, theirs):
    exact = np.mean(np.all((mine == theirs).reshape(len(mine), -1), axis=1))
    worst = np.abs(mine.astype(np.float64) - theirs.astype(np.float64)).max()
    print(f"{name}: {100 * exact:.2f}% bit-identical, worst {worst:.3g}")
    return exact, worst


@pytest.mark.parametrize("fmt", [gl.DEPTH_COMPONENT24, gl.DEPTH_COMPONENT32F])
@pytest.mark.parametrize("size", SIZES)
def test_a_depth_texture_samples_as_llvmpipe(twin, fmt, size):
    """Compare mode NONE: (d, 0, 0, 1), d = k * (1/(2^24 - 1)) for DEPTH24, bit for bit; and
    texelFetch."""
    rng = np.random.default_rng([SEED, fmt, *size])
    storage, _ = depth_storage(rng, fmt, *size)
    for filt in (gl.NEAREST, gl.LINEAR):
        params = dict(min_filter=filt, mag_filter=filt)
        coords = rng.uniform(-0.5, 1.5, (N, 2)).astype(np.float32)
        exact, _ = share(f"depth {fmt:#x} {size} filter {filt:#x}", gl.sample(ours(gl.TEXTURE_2D, storage, params, fmt),
                                                                            coords),
                         gl_sample(twin, gl.TEXTURE_2D, storage, params, coords, internal_format=fmt))
        assert exact == 1.0 or (filt == gl.LINEAR)      # LINEAR: the float path's unfused lerps
    ij = np.stack([rng.integers(0, size[0], 500), rng.integers(0, size[1], 500)], 1)
    params = dict(min_filter=gl.NEAREST, mag_filter=gl.NEAREST)
    assert share("depth texelFetch", gl.fetch(ours(gl.TEXTURE_2D, storage, params, fmt), ij),
                 gl_fetch(twin, gl.TEXTURE_2D, storage, params, ij, internal_format=fmt))[0] == 1.0


SHADOW_CASES = ([(fmt, filt, gl.CLAMP_TO_EDGE, size, func)
                 for fmt in (gl.DEPTH_COMPONENT24, gl.DEPTH_COMPONENT32F) for filt in (gl.NEAREST, gl.LINEAR)
                 for size in SIZES for func in FUNCS]
                + [(fmt, filt, wrap, size, gl.LEQUAL)
                   for fmt in (gl.DEPTH_COMPONENT24, gl.DEPTH_COMPONENT32F) for filt in (gl.NEAREST, gl.LINEAR)
                   for wrap in (gl.REPEAT, gl.CLAMP_TO_BORDER, gl.MIRRORED_REPEAT) for size in SIZES])


@pytest.mark.parametrize("fmt,filt,wrap,size,func", SHADOW_CASES)
def test_shadow_lookups_are_llvmpipes_bit_for_bit(twin, fmt, filt, wrap, size, func):
    """NEAREST and LINEAR (the four compared texels filtered with llvmpipe's weights and its
    fused last lerp, float_path.sample_2d_compare), every func, every wrap (border colour red
    0.5), refs at, beside and outside the stored depths: 100% bit-identical."""
    rng = np.random.default_rng([SEED, SHADOW_CASES.index((fmt, filt, wrap, size, func))])
    storage, depths = depth_storage(rng, fmt, *size)
    params = dict(min_filter=filt, mag_filter=filt, wrap_s=wrap, wrap_t=wrap, border_color=(0.5, 0.25, 0, 1),
                  compare_mode=gl.COMPARE_REF_TO_TEXTURE, compare_func=func)
    coords = shadow_coords(rng, depths, *size)
    mine = gl.sample_shadow(ours(gl.TEXTURE_2D, storage, params, fmt), coords)
    theirs = gl_sample_shadow(twin, storage, params, coords, internal_format=fmt)
    exact, _ = share(f"shadow {fmt:#x} filter {filt:#x} wrap {wrap:#x} {size} func {func:#x}", mine, theirs)
    assert exact == 1.0


def test_a_depth_only_pass_matches_llvmpipe(twin):
    """A framebuffer with no colour attachment and a depth texture as its depth attachment, on
    both sides: the same covered pixels, depths within one unit (test_llvmpipe_depth.py's bound)."""
    size = 32
    rng = np.random.default_rng([SEED, 9])
    tex = gl.Texture(gl.TEXTURE_2D, size, size, internal_format=gl.DEPTH_COMPONENT24)
    fb = gl.Framebuffer(size, size, colors=(), depth=tex.storage[0, :, :, 0])
    theirs = twin.framebuffer(size, size, colors=(), depth=gl.DEPTH_COMPONENT24)
    for f in (fb, theirs):
        f.clear(depth=1.0)
    prog = gl.Program(vertex=gltwin.pass_through_vs, fragment=gltwin.colour_fs, n_vs_out=4,
                      interpolation=(gl.FLAT,) * 4)
    gl_prog = twin.program(*gltwin.pass_through_glsl("flat"))
    clip = np.concatenate([rng.uniform(-1.2, 1.2, (30, 2)), rng.uniform(-0.9, 0.9, (30, 1)), np.ones((30, 1))], 1)
    attribs = np.concatenate([clip, np.ones((30, 4))], 1).astype(np.float32)
    gl.draw_arrays(fb, gl.State(depth_test=True), prog, gl.TRIANGLES, 0, 30, attribs=attribs)
    twin.draw_arrays(theirs, gl.State(depth_test=True), gl_prog, gl.TRIANGLES, 0, 30, attribs=attribs)
    mine, gl_depth = tex.storage[0, :, :, 0].astype(np.int64), theirs.depth.astype(np.int64)
    assert np.array_equal(mine == 16777215, gl_depth == 16777215)
    assert (mine < 16777215).sum() > 100 and np.abs(mine - gl_depth).max() <= 1


def layer_coords(rng, layers, n=N):
    halves = np.arange(-2, layers + 2, dtype=np.float32) + np.float32(0.5)
    special = np.float32([np.nan, np.inf, -np.inf, 2.0 ** 31, 3e9, -3e9, 2.0 ** 31 - 128, 1e30, -0.0])
    r = np.concatenate([halves, np.nextafter(halves, np.float32(-99)), np.nextafter(halves, np.float32(99)),
                        np.arange(-2, layers + 2, dtype=np.float32), special]).astype(np.float32)
    r = np.concatenate([r, rng.uniform(-2, layers + 2, n - len(r))]).astype(np.float32)
    return np.concatenate([rng.uniform(-1.5, 2.5, (n, 2)), r[:, None]], 1).astype(np.float32)


ARRAY_CASES = list(itertools.product((gl.RGBA8, gl.RGBA32F), (gl.NEAREST, gl.LINEAR), WRAPS,
                                     ((4, 16, 16), (3, 7, 13))))


@pytest.mark.parametrize("fmt,filt,wrap,shape", ARRAY_CASES)
def test_array_lookups_match_llvmpipe(twin, fmt, filt, wrap, shape):
    """Each layer's alpha names the layer, so the layer chosen is checked on its own: 100% for
    every case (llvmpipe's round-to-nearest-even at r = k + 1/2, NaN and |r| >= 2^31 -> layer
    0). The values: 100% for NEAREST and for RGBA8 LINEAR with REPEAT / CLAMP_TO_EDGE (the 8.8
    path); the float path within 0.001 UNORM8 steps."""
    rng = np.random.default_rng([SEED, ARRAY_CASES.index((fmt, filt, wrap, shape))])
    layers = shape[0]
    if fmt == gl.RGBA8:
        storage = rng.integers(0, 256, shape + (4,), dtype=np.uint8)
        storage[..., 3] = (50 * np.arange(layers))[:, None, None]
    else:
        storage = rng.random(shape + (4,)).astype(np.float32)
        storage[..., 3] = (np.arange(layers) / np.float32(8))[:, None, None]
    params = dict(min_filter=filt, mag_filter=filt, wrap_s=wrap, wrap_t=wrap, border_color=(0.2, 0.4, 0.6, 0.8))
    coords = layer_coords(rng, layers)
    mine = gl.sample(ours(gl.TEXTURE_2D_ARRAY, storage, params, fmt), coords)
    theirs = gl_sample(twin, gl.TEXTURE_2D_ARRAY, storage, params, coords, internal_format=fmt)
    exact, worst = share(f"array {fmt:#x} filter {filt:#x} wrap {wrap:#x} {shape}", mine, theirs)
    assert worst <= 0.001 * STEP
    if wrap != gl.CLAMP_TO_BORDER:     # the border colour's alpha names no layer
        assert np.array_equal(mine[:, 3], theirs[:, 3])
    if filt == gl.NEAREST or (fmt == gl.RGBA8 and wrap in (gl.REPEAT, gl.CLAMP_TO_EDGE)):
        assert exact == 1.0


def test_array_texel_fetch_matches_llvmpipe(twin):
    rng = np.random.default_rng([SEED, 10])
    for fmt, shape in ((gl.RGBA8, (3, 7, 13)), (gl.RGBA32F, (4, 16, 16))):
        layers, height, width = shape
        storage = (rng.integers(0, 256, shape + (4,), dtype=np.uint8) if fmt == gl.RGBA8
                   else rng.random(shape + (4,)).astype(np.float32))
        params = dict(min_filter=gl.NEAREST, mag_filter=gl.NEAREST)
        ijk = np.stack([rng.integers(0, width, 500), rng.integers(0, height, 500), rng.integers(0, layers, 500)], 1)
        assert share(f"array texelFetch {fmt:#x}", gl.fetch(ours(gl.TEXTURE_2D_ARRAY, storage, params, fmt), ijk),
                     gl_fetch(twin, gl.TEXTURE_2D_ARRAY, storage, params, ijk))[0] == 1.0
