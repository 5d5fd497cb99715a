"""Cross-check of texture sampling against Mesa llvmpipe (GL 4.3 §8.13-8.17, §11.1.3.2).

The same textures are sampled by refrender (`gl.sample` / `gl.fetch`) and by llvmpipe (a
full-screen quad into an RGBA32F framebuffer whose fragment shader reads its coordinate from
an RGBA32F texture and writes texture(...) / texelFetch(...), tools/gltwin_textures.py) at
seeded random coordinates. Every sample must be within one UNORM8 step (1/255); each case
prints the share of samples that match bit for bit. Expected shares on Mesa 22.3 (measured):
100% for UNORM8 (RGBA8, RG8, R8) NEAREST, UNORM8 LINEAR with REPEAT/CLAMP_TO_EDGE (llvmpipe's
8.8 fixed-point path, which refrender reproduces) and the cube-face selection; less on
llvmpipe's float path (float formats, CLAMP_TO_BORDER, MIRRORED_REPEAT), whose lerps are fused
multiply-adds. SRGB8_ALPHA8 (decoded, then the float path with fused lerps as llvmpipe's): 100%
(its border colour not decoded, as llvmpipe) but for LINEAR with MIRRORED_REPEAT or REPEAT on
a size that is not a power of two, where the float path's coordinates round differently
(27-62%, worst 0.0004 UNORM8 steps). NEAREST with REPEAT at exact texel boundaries, sizes powers
of two or not, RGBA8 and RGBA32F, 2D and 3D: 100%.
"""

import numpy as np
import pytest

from refrender import raster as gl
from refrender.raster import formats
from gltwin_textures import gl_fetch, gl_sample

pytestmark = pytest.mark.llvmpipe

SEED = 2024
N = 4096
STEP = 1.0 / 255.0
BORDER = (0.2, 0.4, 1.5, -0.5)
def storage_for(rng, fmt, shape):
    f = formats.BY_ENUM[getattr(gl, fmt)]
    if f.dtype == np.uint8:
        return rng.integers(0, 256, shape + (f.channels,), dtype=np.uint8)
    return rng.random(shape + (f.channels,)).astype(np.float32)


def ours(target, storage, params, coords, fetch=False, internal_format=None):
    """internal_format None: the first format of the storage's layout (the twin's choice too)."""
    layers, height, width, channels = storage.shape
    if internal_format is None:
        internal_format = formats.layout_default(storage.dtype, channels, formats.TEXTURE_FORMATS).gl_enum
    tex = gl.Texture(target, width, height, depth=layers if target == gl.TEXTURE_3D else 1,
                     internal_format=internal_format, data=storage)
    tex.set_parameters(**params)
    return gl.fetch(tex, coords) if fetch else gl.sample(tex, coords)


def check(name, mine, theirs):
    diff = np.abs(mine.astype(np.float64) - theirs.astype(np.float64)).max(axis=1)
    exact = np.mean(np.all(mine == theirs, axis=1))
    print(f"{name}: {100 * exact:.2f}% bit-identical, worst {diff.max() / STEP:.4f} UNORM8 steps")
    assert diff.max() <= STEP + 1e-7, f"{name}: {diff.max() / STEP:.3f} UNORM8 steps from llvmpipe"
    return exact


CASES_2D = [(fmt, filt, wrap, size)
            for fmt in ("RGBA8", "RGBA32F", "R8", "R32F", "RG8", "SRGB8_ALPHA8")
            for filt in (gl.NEAREST, gl.LINEAR)
            for wrap in (gl.REPEAT, gl.CLAMP_TO_EDGE, gl.CLAMP_TO_BORDER, gl.MIRRORED_REPEAT)
            for size in ((16, 8), (13, 7))]


@pytest.mark.parametrize("fmt,filt,wrap,size", CASES_2D)
def test_2d_samples_match_llvmpipe(twin, fmt, filt, wrap, size):
    rng = np.random.default_rng([SEED, CASES_2D.index((fmt, filt, wrap, size))])
    storage = storage_for(rng, fmt, (1, size[1], size[0]))
    params = dict(min_filter=filt, mag_filter=filt, wrap_s=wrap, wrap_t=wrap, border_color=BORDER)
    coords = rng.uniform(-1.5, 2.5, (N, 2)).astype(np.float32)
    internal_format = getattr(gl, fmt)
    exact = check(f"2D {fmt} filter {filt:#x} wrap {wrap:#x} {size}",
                  ours(gl.TEXTURE_2D, storage, params, coords, internal_format=internal_format),
                  gl_sample(twin, gl.TEXTURE_2D, storage, params, coords, internal_format=internal_format))
    if fmt in ("RGBA8", "R8", "RG8") and (filt == gl.NEAREST or wrap in (gl.REPEAT, gl.CLAMP_TO_EDGE)):
        assert exact == 1.0  # the fixed-point path and NEAREST reproduce llvmpipe bit for bit
    if fmt == "SRGB8_ALPHA8" and (filt == gl.NEAREST or wrap in (gl.CLAMP_TO_EDGE, gl.CLAMP_TO_BORDER)):
        assert exact == 1.0  # the decode table, and the fused lerps where the coordinates agree


@pytest.mark.parametrize("fmt", ["RGBA8", "RGBA32F", "RG8", "SRGB8_ALPHA8"])
@pytest.mark.parametrize("wrap", [gl.REPEAT, gl.CLAMP_TO_EDGE, gl.CLAMP_TO_BORDER])
def test_3d_trilinear_matches_llvmpipe(twin, fmt, wrap):
    rng = np.random.default_rng([SEED, 100, wrap])
    storage = storage_for(rng, fmt, (8, 16, 12))
    params = dict(min_filter=gl.LINEAR, mag_filter=gl.LINEAR, wrap_s=wrap, wrap_t=wrap, wrap_r=wrap,
                  border_color=BORDER)
    coords = rng.uniform(-1.5, 2.5, (N, 3)).astype(np.float32)
    internal_format = getattr(gl, fmt)
    exact = check(f"3D {fmt} LINEAR wrap {wrap:#x}",
                  ours(gl.TEXTURE_3D, storage, params, coords, internal_format=internal_format),
                  gl_sample(twin, gl.TEXTURE_3D, storage, params, coords, internal_format=internal_format))
    if (fmt == "RG8" and wrap != gl.CLAMP_TO_BORDER) or (fmt == "SRGB8_ALPHA8" and wrap != gl.REPEAT):
        assert exact == 1.0  # the 8.8 path; the sRGB decode with fused lerps (width 12: REPEAT's float wrap differs)


@pytest.mark.parametrize("fmt", ["RGBA8", "RGBA32F", "RG8", "SRGB8_ALPHA8"])
@pytest.mark.parametrize("filt", [gl.NEAREST, gl.LINEAR])
def test_cube_matches_llvmpipe(twin, fmt, filt):
    """Random directions, plus directions near face edges and corners."""
    rng = np.random.default_rng([SEED, 200, filt])
    storage = storage_for(rng, fmt, (6, 16, 16))
    params = dict(min_filter=filt, mag_filter=filt, wrap_s=gl.CLAMP_TO_EDGE, wrap_t=gl.CLAMP_TO_EDGE)
    edges = np.sign(rng.normal(size=(N // 4, 3))) * (1 - rng.uniform(0, 1e-3, (N // 4, 3)))
    directions = np.concatenate([rng.normal(size=(N, 3)), edges]).astype(np.float32)
    internal_format = getattr(gl, fmt)
    exact = check(f"cube {fmt} filter {filt:#x}", ours(gl.TEXTURE_CUBE_MAP, storage, params, directions,
                                                       internal_format=internal_format),
                  gl_sample(twin, gl.TEXTURE_CUBE_MAP, storage, params, directions, internal_format=internal_format))
    if fmt in ("RG8", "SRGB8_ALPHA8"):
        assert exact == 1.0


def test_cube_ties_match_llvmpipe(twin):
    """Exact diagonals: the tie rule (Z, then Y, then X) is llvmpipe's."""
    storage = np.zeros((6, 4, 4, 4), np.uint8)
    storage[..., 0] = (np.arange(6) * 40)[:, None, None]
    params = dict(min_filter=gl.NEAREST, mag_filter=gl.NEAREST)
    signs = np.array(np.meshgrid([-1, 0, 1], [-1, 0, 1], [-1, 0, 1])).reshape(3, -1).T
    ties = signs[np.count_nonzero(signs, axis=1) >= 2].astype(np.float32) * 0.75
    assert check("cube ties", ours(gl.TEXTURE_CUBE_MAP, storage, params, ties),
                 gl_sample(twin, gl.TEXTURE_CUBE_MAP, storage, params, ties)) == 1.0


def test_texel_fetch_matches_llvmpipe(twin):
    rng = np.random.default_rng([SEED, 300])
    for fmt in ("RGBA8", "R32F"):
        storage = storage_for(rng, fmt, (1, 6, 9))
        params = dict(min_filter=gl.NEAREST, mag_filter=gl.NEAREST)
        ij = np.stack([rng.integers(0, 9, 500), rng.integers(0, 6, 500)], 1)
        assert check(f"texelFetch 2D {fmt}", ours(gl.TEXTURE_2D, storage, params, ij, fetch=True),
                     gl_fetch(twin, gl.TEXTURE_2D, storage, params, ij)) == 1.0
    volume = storage_for(rng, "RGBA8", (5, 6, 7))
    ijk = np.stack([rng.integers(0, 7, 500), rng.integers(0, 6, 500), rng.integers(0, 5, 500)], 1)
    params = dict(min_filter=gl.LINEAR, mag_filter=gl.LINEAR)
    assert check("texelFetch 3D RGBA8", ours(gl.TEXTURE_3D, volume, params, ijk, fetch=True),
                 gl_fetch(twin, gl.TEXTURE_3D, volume, params, ijk)) == 1.0


def test_incomplete_texture_matches_llvmpipe(twin):
    """Default parameters (min filter NEAREST_MIPMAP_LINEAR, one level): (0, 0, 0, 1) on both sides."""
    rng = np.random.default_rng([SEED, 400])
    storage = storage_for(rng, "RGBA8", (1, 8, 8))
    coords = rng.uniform(0, 1, (256, 2)).astype(np.float32)
    mine = ours(gl.TEXTURE_2D, storage, {}, coords)
    assert check("incomplete 2D", mine, gl_sample(twin, gl.TEXTURE_2D, storage, {}, coords)) == 1.0
    assert np.all(mine == np.float32([0, 0, 0, 1]))


def repeat_boundary_coords(size, rng, n_random=256):
    """Exact texel boundaries k/size (float32) over [-3, 3] texture widths, the floats either side
    of each, 1.4, -0.6 and 2.2, and seeded random coordinates. No denormals (the floats either
    side of 0): llvmpipe flushes them to zero, refrender does not (docs/semantics.md)."""
    b = (np.arange(-3 * size, 3 * size + 1, dtype=np.float32) / np.float32(size)).astype(np.float32)
    near = np.concatenate([b, np.nextafter(b, np.float32(-np.inf)), np.nextafter(b, np.float32(np.inf))])
    near = near[(near == 0) | (np.abs(near) >= np.finfo(np.float32).tiny)]
    fixed = np.array([1.4, -0.6, 2.2, -0.25 - 2.0**-25, -1e-30, 1e-30], np.float32)
    return np.concatenate([near, fixed, rng.uniform(-3, 3, n_random).astype(np.float32)]).astype(np.float32)


@pytest.mark.parametrize("fmt", ["RGBA8", "RGBA32F"])
@pytest.mark.parametrize("target,shape", [(gl.TEXTURE_2D, (1, 3, 5)), (gl.TEXTURE_2D, (1, 5, 7)),
                                          (gl.TEXTURE_2D, (1, 2, 37)), (gl.TEXTURE_2D, (1, 8, 16)),
                                          (gl.TEXTURE_3D, (3, 5, 7)), (gl.TEXTURE_3D, (4, 2, 8))])
def test_nearest_repeat_at_texel_boundaries_matches_llvmpipe(twin, fmt, target, shape):
    """NEAREST with REPEAT reads llvmpipe's texel bit for bit at and beside every texel boundary:
    on a size that is not a power of two itrunc(fract_safe(s) * size) (s = 1.4 on 5 texels reads
    texel 1, not floor(7.0) mod 5 = 2), on a power of two floor(s * size) & (size - 1). Each texel
    holds its own indices, so a wrong texel is a wrong value."""
    rng = np.random.default_rng([SEED, 500, *shape])
    layers, height, width = shape
    dim = 2 if target == gl.TEXTURE_2D else 3
    k, j, i = np.meshgrid(np.arange(layers), np.arange(height), np.arange(width), indexing="ij")
    index = np.stack([i, j, k, np.full_like(i, 255)], -1)
    storage = index.astype(np.uint8) if fmt == "RGBA8" else (index / np.float32(64)).astype(np.float32)
    params = dict(min_filter=gl.NEAREST, mag_filter=gl.NEAREST, wrap_s=gl.REPEAT, wrap_t=gl.REPEAT,
                  wrap_r=gl.REPEAT)
    axes = [repeat_boundary_coords(n, rng) for n in (width, height, layers)[:dim]]
    n = max(len(a) for a in axes)
    coords = np.stack([np.resize(a, n) if d == 0 else rng.permutation(np.resize(a, n))
                       for d, a in enumerate(axes)], 1).astype(np.float32)
    internal_format = getattr(gl, fmt)
    mine = ours(target, storage, params, coords, internal_format=internal_format)
    theirs = gl_sample(twin, target, storage, params, coords, internal_format=internal_format)
    assert check(f"NEAREST REPEAT {fmt} {shape}", mine, theirs) == 1.0
