"""Texture objects (GL 4.3 §8.5, §8.10, §8.21): storage layout, initial state, uploads, user errors,
and handles used the way draws use them (shared by the pool's threads, reading storage in place)."""

import numba
import numpy as np
import pytest
from numba import njit

from refrender import raster as gl
from refrender.errors import UserError
from refrender.raster.engine.threads import parallel_chunks


def test_storage_layout_and_initial_state():
    """(layers, height, width, channels); GL's initial parameters (§8.21) make a 1-level texture incomplete."""
    shapes = {
        (gl.TEXTURE_2D, 1, gl.RGBA8): ((1, 3, 5, 4), np.uint8),
        (gl.TEXTURE_3D, 2, gl.RGBA32F): ((2, 3, 5, 4), np.float32),
        (gl.TEXTURE_2D, 1, gl.R8): ((1, 3, 5, 1), np.uint8),
        (gl.TEXTURE_3D, 4, gl.R32F): ((4, 3, 5, 1), np.float32),
    }
    for (target, depth, fmt), (shape, dtype) in shapes.items():
        tex = gl.Texture(target, 5, 3, depth=depth, internal_format=fmt)
        assert tex.storage.shape == shape and tex.storage.dtype == dtype and not tex.storage.any()
    cube = gl.Texture(gl.TEXTURE_CUBE_MAP, 4, 4)
    assert cube.storage.shape == (6, 4, 4, 4)
    assert (cube.min_filter, cube.mag_filter) == (gl.NEAREST_MIPMAP_LINEAR, gl.LINEAR)
    assert (cube.wrap_s, cube.wrap_t, cube.wrap_r) == (gl.REPEAT,) * 3
    assert cube.border_color == (0.0, 0.0, 0.0, 0.0) and not cube.complete


def test_upload_rows_bottom_up_and_one_channel_without_last_axis():
    """Row j = 0 is t = 0 (the first row uploaded, §8.4.4); R formats accept (h, w) data."""
    data = np.arange(2 * 3, dtype=np.float32).reshape(2, 3)
    tex = gl.Texture(gl.TEXTURE_2D, 3, 2, internal_format=gl.R32F, data=data)
    tex.set_parameters(min_filter=gl.NEAREST, mag_filter=gl.NEAREST)
    assert gl.sample(tex, [[0.1, 0.25], [0.1, 0.75]])[:, 0].tolist() == [0.0, 3.0]
    cube = gl.Texture(gl.TEXTURE_CUBE_MAP, 2, 2)
    cube.upload(np.full((2, 2, 4), 9, np.uint8), layer=3)
    assert cube.storage[3].min() == 9 and cube.storage[2].max() == 0


def test_handle_follows_every_parameter_and_the_storage():
    """A handle made again after glTexParameter or a new storage array samples with the new state
    (Texture.handle keeps the last one only while nothing has changed)."""
    tex = gl.Texture(gl.TEXTURE_2D, 2, 1, data=np.array([[[0, 0, 0, 255], [255, 255, 255, 255]]], np.uint8))
    tex.set_parameters(min_filter=gl.NEAREST, mag_filter=gl.NEAREST)
    assert tex.handle() is tex.handle()
    assert gl.sample(tex, [[1.2, 0.5]])[0, 0] == 0.0                       # REPEAT: s = 0.2, texel 0
    tex.set_parameters(wrap_s=gl.CLAMP_TO_EDGE)
    assert gl.sample(tex, [[1.2, 0.5]])[0, 0] == 1.0                       # clamped to texel 1
    tex.set_parameters(wrap_s=gl.CLAMP_TO_BORDER, border_color=(0.0, 0.0, 0.0, 0.0))
    first = tex.handle()
    tex.set_parameters(border_color=(0.2, 0.4, 0.6, 0.8))
    assert tex.handle() is not first
    assert np.allclose(gl.sample(tex, [[1.7, 0.5]])[0], (0.2, 0.4, 0.6, 0.8))  # border
    tex.set_parameters(min_filter=gl.LINEAR, mag_filter=gl.LINEAR, wrap_s=gl.REPEAT)
    assert 0.0 < gl.sample(tex, [[0.5, 0.5]])[0, 0] < 1.0                # LINEAR: between the texels
    tex.storage = np.full_like(tex.storage, 51)                          # another array altogether
    assert tex.handle().address == tex.storage.ctypes.data
    assert gl.sample(tex, [[0.5, 0.5]])[0, 0] == np.float32(51) * np.float32(1.0 / 255.0)


def test_rendering_into_storage_is_seen_by_sampling():
    """A handle reads `storage` itself: writing a face through the (h, w, 4) view that a framebuffer
    attachment gets (§9.2.8) changes what later lookups return, even with a handle made before."""
    cube = gl.Texture(gl.TEXTURE_CUBE_MAP, 4, 4, internal_format=gl.RGBA32F)
    cube.set_parameters(min_filter=gl.NEAREST, mag_filter=gl.NEAREST)
    handle = cube.handle()
    attachment = cube.storage[4]          # +Z face, what Framebuffer(colors=[tex.storage[4]]) holds
    attachment[...] = (0.25, 0.5, 0.75, 1.0)
    assert gl.sample(handle, [[0.1, 0.2, 1.0]]).tolist() == [[0.25, 0.5, 0.75, 1.0]]


@njit(nogil=True)
def _rows(lo, hi, textures, out):
    """The shape of a draw: rows [lo, hi) on one of the pool's threads, one lookup per pixel."""
    for y in range(lo, hi):
        for x in range(out.shape[1]):
            s = (np.float32(x) + np.float32(0.5)) / np.float32(out.shape[1])
            t = (np.float32(y) + np.float32(0.5)) / np.float32(out.shape[0])
            a = gl.texture_2d(textures[0], s, t)
            b = gl.texture_3d(textures[1], s, t, np.float32(0.3))
            c = gl.texture_cube(textures[2], s - np.float32(0.5), t - np.float32(0.5), np.float32(-1.0))
            out[y, x, 0] = a[0]
            out[y, x, 1] = b[3]
            out[y, x, 2] = c[1]
            out[y, x, 3] = gl.texel_fetch_2d(textures[0], x % 4, y % 3)[2]


def test_handles_shared_by_threads_match_serial_lookups():
    rng = np.random.default_rng(40)
    t2 = gl.Texture(gl.TEXTURE_2D, 4, 3, data=rng.integers(0, 256, (1, 3, 4, 4), dtype=np.uint8))
    t3 = gl.Texture(gl.TEXTURE_3D, 4, 4, 4, internal_format=gl.RGBA32F, data=rng.random((4, 4, 4, 4)))
    tc = gl.Texture(gl.TEXTURE_CUBE_MAP, 8, 8, data=rng.integers(0, 256, (6, 8, 8, 4), dtype=np.uint8))
    for tex in (t2, t3, tc):
        tex.set_parameters(min_filter=gl.LINEAR, wrap_s=gl.CLAMP_TO_EDGE)
    out = np.zeros((9, 7, 4), np.float32)
    old = numba.get_num_threads()
    numba.set_num_threads(min(2, numba.config.NUMBA_NUM_THREADS))
    try:    # all threads share the same handles, as a draw's do (sampling.TextureHandle)
        parallel_chunks(_rows, out.shape[0], (t2.handle(), t3.handle(), tc.handle()), out)
    finally:
        numba.set_num_threads(old)
    y, x = np.mgrid[0:9, 0:7]
    s = ((x + 0.5) / 7).astype(np.float32).ravel()
    t = ((y + 0.5) / 9).astype(np.float32).ravel()
    assert np.array_equal(out[..., 0].ravel(), gl.sample(t2, np.stack([s, t], 1))[:, 0])
    assert np.array_equal(out[..., 1].ravel(), gl.sample(t3, np.stack([s, t, np.full_like(s, 0.3)], 1))[:, 3])
    dirs = np.stack([s - np.float32(0.5), t - np.float32(0.5), np.full_like(s, -1)], 1)
    assert np.array_equal(out[..., 2].ravel(), gl.sample(tc, dirs)[:, 1])
    assert np.array_equal(out[..., 3].ravel(), gl.fetch(t2, np.stack([x.ravel() % 4, y.ravel() % 3], 1))[:, 2])


@pytest.mark.parametrize("call, words", [
    (lambda: gl.Texture(0x1234, 4, 4), "target"),
    (lambda: gl.Texture(gl.TEXTURE_2D, 4, 4, internal_format=gl.RGBA8 + 1), "internal_format"),
    (lambda: gl.Texture(gl.TEXTURE_3D, 4, 4, 2, internal_format=gl.DEPTH_COMPONENT24), "depth formats"),
    (lambda: gl.Texture(gl.TEXTURE_2D, 0, 4), "width"),
    (lambda: gl.Texture(gl.TEXTURE_2D, 4, 2.5), "height"),
    (lambda: gl.Texture(gl.TEXTURE_CUBE_MAP, 4, 2), "square"),
    (lambda: gl.Texture(gl.TEXTURE_2D, 4, 4, depth=2), "depth"),
    (lambda: gl.Texture(gl.TEXTURE_2D, 4, 4, data=np.zeros((4, 4, 3), np.uint8)), "shape"),
    (lambda: gl.Texture(gl.TEXTURE_2D, 4, 4, data=np.zeros((4, 4, 4), np.float32)), "uint8"),
    (lambda: gl.Texture(gl.TEXTURE_2D, 4, 4, internal_format=gl.RGBA32F, data=np.zeros((4, 4, 4), np.uint8)),
     "float"),
    (lambda: gl.Texture(gl.TEXTURE_2D, 4, 4).set_parameters(min_filter=gl.REPEAT), "min_filter"),
    (lambda: gl.Texture(gl.TEXTURE_2D, 4, 4).set_parameters(mag_filter=gl.NEAREST_MIPMAP_NEAREST), "mag_filter"),
    (lambda: gl.Texture(gl.TEXTURE_2D, 4, 4).set_parameters(wrap_t=gl.LINEAR), "wrap_t"),
    (lambda: gl.Texture(gl.TEXTURE_2D, 4, 4).set_parameters(border_color=(1, 2, 3)), "border_color"),
    (lambda: gl.Texture(gl.TEXTURE_2D, 4, 4).set_parameters(min_filter=gl.NEAREST).handle(), "not emulated"),
    (lambda: gl.sample(gl.Texture(gl.TEXTURE_3D, 2, 2, 2).set_parameters(min_filter=gl.LINEAR), np.zeros((3, 2))),
     "(N, 3)"),
    (lambda: gl.fetch(gl.Texture(gl.TEXTURE_CUBE_MAP, 2, 2).set_parameters(min_filter=gl.LINEAR), np.zeros((3, 3))),
     "TEXTURE_2D"),
])
def test_user_mistakes_raise_user_error(call, words):
    with pytest.raises(UserError, match=None) as info:
        call()
    assert words in str(info.value)
