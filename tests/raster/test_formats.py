"""The format registry (refrender/raster/formats.py): its rows are consistent, every table that
used to list formats is derived from it (textures, attachments, the tile kernel's split, the
OpenGL twin's moderngl spellings), and the two formats added through it, RG8 and SRGB8_ALPHA8,
follow their rules without llvmpipe (GL 4.3 §8.21, §8.24, §17.3.9)."""

from fractions import Fraction

import numpy as np
import pytest

from refrender import raster as gl
from refrender.errors import UserError
from refrender.port import twin
from refrender.raster import constants as C
from refrender.raster import formats
from refrender.raster.fragment_ops import linear_to_srgb8


def test_every_row_is_consistent():
    assert len({f.gl_enum for f in formats.REGISTRY}) == len(formats.REGISTRY)
    assert len({f.name for f in formats.REGISTRY}) == len(formats.REGISTRY)
    for f in formats.REGISTRY:
        assert getattr(C, f.name) == f.gl_enum == f.key, f.name
        assert f.kind in formats.KINDS and f.base in formats.BASES
        assert formats.BASES[f.base] == f.channels, f.name
        itemsize = np.dtype(f.dtype).itemsize
        if f.name == "DEPTH_COMPONENT24":
            assert (f.bits, itemsize) == (24, 4)          # 24 bits of a uint32
        else:
            assert f.bits == 8 * itemsize, f.name         # one channel a storage value
        assert (np.dtype(f.dtype).kind == "f") == (f.kind == "float" or f.name == "DEPTH_COMPONENT32F")
        if f.is_color:
            components, dtype = f.moderngl
            assert components == f.channels
            assert np.dtype({"f1": np.uint8, "f4": np.float32}[dtype]) == np.dtype(f.dtype)
        else:
            assert f.moderngl is None and f.filterable        # depth textures (§8.23)
    assert formats.by_enum(0x8058) is formats.RGBA8 and formats.RGBA8.moderngl == (4, "f1")
    assert formats.SRGB8_ALPHA8.gl_enum == 0x8C43 and formats.RG8.gl_enum == 0x822B


def test_tables_are_derived_from_the_registry():
    # textures take the filterable colour formats, attachments the renderable ones, with the
    # registry's storage
    for f in formats.TEXTURE_FORMATS:
        tex = gl.Texture(gl.TEXTURE_2D, 3, 2, internal_format=f.gl_enum)
        assert tex.format is f and tex.storage.shape == (1, 2, 3, f.channels) and tex.storage.dtype == f.dtype
    for f in formats.COLOR_FORMATS:
        fb = gl.Framebuffer(3, 2, colors=[f.gl_enum], depth=None)
        assert fb.formats == [f] and fb.color_formats == [f.gl_enum]
        assert fb.color[0].shape == (2, 3, f.channels) and fb.color[0].dtype == f.dtype
    # the twin's moderngl spelling is the registry's
    for f in formats.COLOR_FORMATS:
        components, dtype, extra = twin._moderngl_spelling(f)
        assert (components, dtype) == f.moderngl
        assert extra == ({} if f.moderngl_internal is None else {"internal_format": f.moderngl_internal})
    assert twin._moderngl_spelling(formats.SRGB8_ALPHA8)[2] == {"internal_format": 0x8C43}


def test_an_attached_array_carries_its_format():
    array = np.zeros((2, 3, 4), np.uint8)
    assert gl.Framebuffer(3, 2, colors=[array], depth=None).formats == [formats.RGBA8]   # the layout's first
    fb = gl.Framebuffer(3, 2, colors=[(array, gl.SRGB8_ALPHA8)], depth=None)
    assert fb.formats == [formats.SRGB8_ALPHA8] and fb.color[0] is array
    with pytest.raises(UserError):
        gl.Framebuffer(3, 2, colors=[(array, gl.RG8)], depth=None)                     # 4 channels, not 2
    with pytest.raises(UserError):
        gl.Framebuffer(3, 2, colors=[gl.DEPTH_COMPONENT24], depth=None)
    with pytest.raises(UserError):                                                    # depth textures are 2D
        gl.Texture(gl.TEXTURE_CUBE_MAP, 2, 2, internal_format=gl.DEPTH_COMPONENT24)    # (and 2D arrays) only


def _round32(q):
    """The float32 nearest the rational q (ties to even): one rounding."""
    near = np.float32(float(q))
    candidates = [np.nextafter(near, np.float32(-np.inf)), near, np.nextafter(near, np.float32(np.inf))]
    return min(candidates, key=lambda v: (abs(Fraction(float(v)) - q), int(v.view(np.uint32)) & 1))


def _exact_srgb8_poly(k):
    """llvmpipe's decode polynomial for 8-bit k with exact fused multiply-adds (rational
    arithmetic, one rounding to float32)."""
    f = np.float32

    def fma(a, b, c):
        return _round32(Fraction(float(a)) * Fraction(float(b)) + Fraction(float(c)))
    c0, c1 = f(0.0023), f(0.0030) / f(255.0)
    c2 = f(0.6935) / (f(255.0) * f(255.0))
    c3 = f(0.3012) / (f(255.0) * f(255.0) * f(255.0))
    x = f(k)
    if k <= 15:
        return x * (f(1.0) / (f(12.6) * f(255.0)))
    x2 = x * x
    return fma(fma(x2, c3, c1), x, fma(x2, c2, c0))


def test_srgb_decode_table():
    """formats.SRGB8_TO_LINEAR is llvmpipe's polynomial with single-rounding FMAs (checked with
    exact rational arithmetic), and within 0.0012 of §8.24's eq. 8.14."""
    table = formats.SRGB8_TO_LINEAR
    assert table.dtype == np.float32 and table[0] == 0 and table[255] == 1
    assert all(table[k] == _exact_srgb8_poly(k) for k in range(256))
    c = np.arange(256) / 255.0
    exact = np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
    assert np.abs(table - exact).max() < 0.0012
    assert np.all(np.diff(table) > 0)


def test_srgb_encode_inverts_the_decode_and_clamps():
    assert all(linear_to_srgb8(formats.SRGB8_TO_LINEAR[k]) == k for k in range(256))   # llvmpipe's round trip
    assert linear_to_srgb8(np.float32(-1)) == 0 and linear_to_srgb8(np.float32(2)) == 255
    assert linear_to_srgb8(np.float32(np.nan)) == 0
    assert linear_to_srgb8(np.float32(0.002)) == np.rint(np.float32(0.002) * np.float32(12.92 * 255))


def test_rg8_samples_r_g_0_1():
    storage = np.array([[[[10, 20], [30, 40]]]], np.uint8)            # 1 layer, 1 x 2 texels
    tex = gl.Texture(gl.TEXTURE_2D, 2, 1, internal_format=gl.RG8, data=storage)
    for filt in (gl.NEAREST, gl.LINEAR):
        tex.set_parameters(min_filter=filt, mag_filter=filt, wrap_s=gl.CLAMP_TO_EDGE, wrap_t=gl.CLAMP_TO_EDGE)
        got = gl.sample(tex, np.array([[0.25, 0.5], [0.75, 0.5]], np.float32))
        inv = np.float32(1 / 255)
        assert np.array_equal(got, np.array([[10 * inv, 20 * inv, 0, 1], [30 * inv, 40 * inv, 0, 1]], np.float32))
    assert np.array_equal(gl.fetch(tex, np.array([[1, 0], [5, 0]])),
                          np.array([[30 * inv, 40 * inv, 0, 1], [0, 0, 0, 1]], np.float32))


def test_srgb_decodes_before_filtering():
    """§8.24: LINEAR between two sRGB texels is the lerp of the decoded values, not the decode of
    the lerp; alpha stays linear."""
    storage = np.array([[[[0, 0, 0, 0], [255, 255, 255, 255]]]], np.uint8)
    tex = gl.Texture(gl.TEXTURE_2D, 2, 1, internal_format=gl.SRGB8_ALPHA8, data=storage)
    tex.set_parameters(min_filter=gl.LINEAR, mag_filter=gl.LINEAR, wrap_s=gl.CLAMP_TO_EDGE, wrap_t=gl.CLAMP_TO_EDGE)
    mid = gl.sample(tex, np.array([[0.5, 0.5]], np.float32))[0]
    assert np.all(mid == np.float32(0.5))                    # lerp(0, 1, 1/2), where decode(128) is 0.216
    assert formats.SRGB8_TO_LINEAR[128] < 0.22


def test_srgb_clear_encodes_only_with_framebuffer_srgb():
    """Clears encode with Mesa's CPU encode (formats.clear_srgb8), which rounds 0.5 to 188 (eq.
    17.1 gives 187.52) where the shader's encode gives 187."""
    fb = gl.Framebuffer(2, 2, colors=[gl.SRGB8_ALPHA8, gl.RGBA8], depth=None)
    fb.clear(color=(0.5, 0.5, 0.5, 0.5), framebuffer_srgb=True)
    assert fb.color[0][0, 0].tolist() == [188, 188, 188, 128] and fb.color[1][0, 0].tolist() == [128, 128, 128, 128]
    assert linear_to_srgb8(np.float32(0.5)) == 187
    assert formats.clear_srgb8(0.0) == 0 and formats.clear_srgb8(1.0) == 255 and formats.clear_srgb8(np.nan) == 0
    fb.clear(color=(0.5, 0.5, 0.5, 0.5))
    assert fb.color[0][0, 0].tolist() == [128, 128, 128, 128]



def test_a_handle_takes_numbas_fast_dispatch_and_keeps_its_format_in_its_type():
    """Each format's texture handle has a fingerprint, so numba's C dispatcher types it without
    Python (engine/format_key.py says why), a different one per format, and its numba type
    names the format."""
    from numba import typeof
    from numba._dispatcher import compute_fingerprint

    from refrender.raster.engine.format_key import FormatKey, key_of

    sampled = [f for f in formats.REGISTRY if f.filterable]
    prints, keys = set(), set()
    for f in sampled:
        handle = gl.Texture(C.TEXTURE_2D, 2, 2, internal_format=f.gl_enum).handle()
        assert FormatKey(f.key) is handle.format          # one object a format: one dtype, one fingerprint
        prints.add(compute_fingerprint((handle, handle)))   # raises where numba would type it in Python
        keys.add(key_of(typeof(handle).types[handle._fields.index("format")]))
    assert len(prints) == len(sampled) and keys == {f.key for f in sampled}
    with pytest.raises(TypeError):
        key_of(typeof(np.uint8(0)))
