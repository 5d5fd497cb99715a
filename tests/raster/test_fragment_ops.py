"""Per-fragment operations (GL 4.3 §17.3.6 depth test, §17.3.8 blending, §2.3.4
eq. 2.3 float -> fixed point, §17.4.1 draw buffers, §15.2 discard).

Expected values by hand from the spec's formulas: DEPTH24 k = RNE(z * (2^24 - 1))
on the float32 product, UNORM8 c = RNE(clamp(f) * 255) on the float32 product
(NaN -> 0), and for blending on UNORM8 the 8-bit arithmetic documented in
docs/semantics.md, written out again here with plain Python integers.
"""

import numpy as np
import pytest

from refrender import raster as gl
from shaders_for_tests import fs_discard, fs_inputs, fs_uniforms, program, vs_instanced

FULL = np.array([[-1, -1, 0, 1], [3, -1, 0, 1], [-1, 3, 0, 1]], np.float32)   # covers the viewport


def full_screen(z_d, colour=(1.0, 1.0, 1.0, 1.0)):
    rows = FULL.copy()
    rows[:, 2] = z_d
    return np.concatenate([rows, np.tile(np.asarray(colour, np.float32), (3, 1))], 1)


def test_depth24_conversion():
    for z_d in (-1.0, -0.4, np.float32(-1 / 3), 0.0, 0.2, 0.9, 1.0):
        fb = gl.Framebuffer(4, 4, colors=[gl.RGBA8], depth=gl.DEPTH_COMPONENT24)
        fb.clear(depth=1.0)
        gl.draw_arrays(fb, gl.State(depth_test=True, depth_func=gl.ALWAYS), program(4, fs_inputs),
                       gl.TRIANGLES, 0, 3, attribs=full_screen(z_d))
        z_w = np.float32(np.float64(np.float32(z_d)) * 0.5 + 0.5)      # §13.6.1, one rounding
        k = int(np.rint(z_w * np.float32(16777215.0)))                  # eq. 2.3, RNE
        assert (fb.depth == k).all(), z_d
        assert np.allclose(fb.read_depth(), k / 16777215.0)


def test_depth32f_stores_the_float():
    fb = gl.Framebuffer(4, 4, colors=[gl.RGBA8], depth=gl.DEPTH_COMPONENT32F)
    fb.clear(depth=1.0)
    gl.draw_arrays(fb, gl.State(depth_test=True), program(4, fs_inputs), gl.TRIANGLES, 0, 3,
                   attribs=full_screen(np.float32(0.3)))
    assert (fb.depth == np.float32(np.float64(np.float32(0.3)) * 0.5 + 0.5)).all()




@pytest.mark.parametrize("func, passes", [
    (gl.NEVER, lambda f, s: np.zeros_like(s, bool)), (gl.ALWAYS, lambda f, s: np.ones_like(s, bool)),
    (gl.LESS, lambda f, s: f < s), (gl.LEQUAL, lambda f, s: f <= s),
    (gl.EQUAL, lambda f, s: f == s), (gl.NOTEQUAL, lambda f, s: f != s),
    (gl.GREATER, lambda f, s: f > s), (gl.GEQUAL, lambda f, s: f >= s)])
def test_each_depth_function_and_the_depth_mask(func, passes):
    frag = 8388608                       # z_w = 0.5: RNE(8388607.5) = 8388608 (even)
    stored = np.array([[0, 8388607, 8388608, 8388609], [16777215, 1, 8388608, 12345678]], np.uint32)
    for mask in (True, False):
        fb = gl.Framebuffer(4, 2, colors=[gl.RGBA8], depth=stored.copy())
        fb.clear(color=(0, 0, 0, 0), depth=None)
        gl.draw_arrays(fb, gl.State(depth_test=True, depth_func=func, depth_mask=mask),
                       program(4, fs_inputs), gl.TRIANGLES, 0, 3, attribs=full_screen(0.0))
        ok = passes(frag, stored)
        assert np.array_equal(fb.color[0][..., 0] == 255, ok)
        assert np.array_equal(fb.depth, np.where(ok & mask, frag, stored))


def test_depth_test_disabled_neither_tests_nor_writes():
    stored = np.zeros((2, 2), np.uint32)
    fb = gl.Framebuffer(2, 2, colors=[gl.RGBA8], depth=stored)
    gl.draw_arrays(fb, gl.State(), program(4, fs_inputs), gl.TRIANGLES, 0, 3, attribs=full_screen(0.5))
    assert (fb.color[0][..., 0] == 255).all() and (fb.depth == 0).all()


def test_unorm8_conversion_and_unclamped_float_targets():
    values = np.array([0.3, np.nan, 1.5, -0.2], np.float32)
    fb = gl.Framebuffer(2, 2, colors=[gl.RGBA8, gl.RGBA32F], depth=None)
    gl.draw_arrays(fb, gl.State(), program(0, fs_uniforms, n_outputs=2), gl.TRIANGLES, 0, 3,
                   attribs=FULL, uniforms=values)
    # 0.3f * 255.0f rounds to 76.5f exactly, and RNE gives 76; NaN -> 0; clamp.
    assert (fb.color[0] == [76, 0, 255, 0]).all()
    assert np.array_equal(fb.color[1], np.broadcast_to(values, (2, 2, 4)), equal_nan=True)
    for v, k in ((0.5, 128), (1 / 255, 1), (0.5 / 255, 0), (1.5 / 255, 2), (254.5 / 255, 254)):
        fb.clear()
        gl.draw_arrays(fb, gl.State(), program(0, fs_uniforms, n_outputs=2), gl.TRIANGLES, 0, 3,
                       attribs=FULL, uniforms=np.full(4, v, np.float32))
        assert fb.color[0][0, 0, 0] == int(np.rint(np.float32(v) * np.float32(255))) == k


def test_discard_leaves_colour_and_depth():
    left = full_screen(0.0, (0.0, 1.0, 0.0, 1.0))       # inputs[0] = 0 < 0.5: discarded
    fb = gl.Framebuffer(2, 2, colors=[gl.RGBA8], depth=gl.DEPTH_COMPONENT24)
    fb.clear(color=(0, 0, 1, 1), depth=1.0)
    gl.draw_arrays(fb, gl.State(depth_test=True), program(4, fs_discard), gl.TRIANGLES, 0, 3,
                   attribs=left)
    assert (fb.color[0] == [0, 0, 255, 255]).all() and (fb.depth == 16777215).all()


def mul8(a, b):
    t = a * b
    return (t + (t >> 8) + 128) >> 8


def over8(src, dst):
    """SRC_ALPHA, ONE_MINUS_SRC_ALPHA in 8 bits (docs/semantics.md)."""
    s = [int(np.rint(np.float32(c) * np.float32(255))) for c in src]
    return [min(mul8(s[c], s[3]) + mul8(dst[c], 255 - s[3]), 255) for c in range(4)]


def test_blend_order_across_primitives_and_instances():
    colours = [(1.0, 0.0, 0.0, 0.5), (0.0, 1.0, 0.0, 0.75), (0.2, 0.4, 1.0, 0.25)]
    state = gl.State(blend=True, blend_src=gl.SRC_ALPHA, blend_dst=gl.ONE_MINUS_SRC_ALPHA)
    clear = [0, 0, 51, 255]
    for order in ((0, 1, 2), (2, 1, 0)):
        rows = np.concatenate([full_screen(0.0, colours[i]) for i in order])
        fb = gl.Framebuffer(2, 2, colors=[gl.RGBA8], depth=None)
        fb.clear(color=(0.0, 0.0, 0.2, 1.0))
        gl.draw_arrays(fb, state, program(4, fs_inputs), gl.TRIANGLES, 0, 9, attribs=rows)
        expected = clear
        for i in order:
            expected = over8(colours[i], expected)
        assert (fb.color[0] == expected).all(), order
        # the same layers as instances of one triangle (instance-major, §10.5)
        uniforms = np.concatenate([[0, 0, 0, 0]] + [colours[i] for i in order]).astype(np.float32)
        fb.clear(color=(0.0, 0.0, 0.2, 1.0))
        gl.draw_arrays(fb, state, program(4, fs_inputs, vertex=vs_instanced), gl.TRIANGLES, 0, 3,
                       attribs=FULL, uniforms=uniforms, instance_count=3)
        assert (fb.color[0] == expected).all(), order


def test_float_target_blends_in_float_and_per_buffer_enables():
    state = gl.State(blend=[False, True], blend_src=gl.ONE, blend_dst=gl.ONE)
    fb = gl.Framebuffer(2, 2, colors=[gl.RGBA32F, gl.RGBA32F], depth=None)
    fb.clear(color=(0.5, 2.0, -1.0, 0.25))
    gl.draw_arrays(fb, state, program(0, fs_uniforms, n_outputs=2), gl.TRIANGLES, 0, 3,
                   attribs=FULL, uniforms=np.array([1.25, 3.0, 0.5, 0.5], np.float32))
    assert (fb.color[0] == [1.25, 3.0, 0.5, 0.5]).all()                 # buffer 0: no blend
    assert (fb.color[1] == [1.75, 5.0, -0.5, 0.75]).all()               # ONE + ONE, unclamped


def test_four_channel_blend_is_blend_unorm8_for_every_byte():
    """engine/swar8.blend_over8 (the tile kernel's FUNC_ADD, SRC_ALPHA, ONE_MINUS_SRC_ALPHA on an
    RGBA8 target) against fragment_ops.blend_unorm8 for every (s_c, s_a, d_c), each channel."""
    from numba import njit

    from refrender.raster import constants as C
    from refrender.raster.engine.swar8 import blend_over8
    from refrender.raster.fragment_ops import blend_unorm8

    @njit
    def both(d_c, out, ref):
        for s_c in range(256):
            for s_a in range(256):
                # channels: s_c over d_c, its complement, a third pair, and alpha s_a over d_c
                s = (s_c, 255 - s_c, (s_c * 7) % 256, s_a)
                d = (d_c, 255 - d_c, (d_c * 13) % 256, d_c)
                for c in range(4):
                    out[s_c, s_a, c] = d[c]
                    ref[s_c, s_a, c] = blend_unorm8(C.FUNC_ADD, C.SRC_ALPHA, C.ONE_MINUS_SRC_ALPHA,
                                                    s[c], s_a, d[c], d_c)
                blend_over8(out, s_c, s_a, s[0], s[1], s[2], s[3])

    out = np.zeros((256, 256, 4), np.uint8)
    ref = np.zeros((256, 256, 4), np.uint8)
    for d_c in range(256):
        both(d_c, out, ref)
        assert np.array_equal(out, ref), d_c
