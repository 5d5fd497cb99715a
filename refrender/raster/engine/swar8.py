"""The scene's blend (FUNC_ADD, SRC_ALPHA, ONE_MINUS_SRC_ALPHA) on an RGBA8 pixel with its four
channels in one 64-bit integer, for speed only: tiles.write_unorm8_batch's blend for that function
and a four-channel target (llvmpipe blends the four channels in one vector likewise).

The same integers as fragment_ops.blend_unorm8 (GL 4.3 §17.3.8, table 17.1 in 8-bit fixed
point): per channel mul_norm8(s_c, s_a) + mul_norm8(d_c, 255 - s_a), saturated to 255, with
mul_norm8(a, b) = (t + (t >> 8) + 128) >> 8, t = a b. Each channel sits in its own 16-bit
field, and no field carries into the next: a b <= 255 * 255 = 65025, plus (t >> 8) <= 254 plus
128 stays below 65536; (t >> 8) is masked to its field before it is added; the two products'
sum is at most 510, so only bit 8 of a field can be set, and that is what saturates it.
tests/raster/test_fragment_ops.py compares it with blend_unorm8 for every (s_c, s_a, d_c).
"""

import numpy as np
from numba import njit

_LOW = np.uint64(0x00FF00FF00FF00FF)       # the low byte of each 16-bit field
_HALF = np.uint64(0x0080008000800080)      # 128 in each field
_BIT8 = np.uint64(0x0001000100010001)      # bit 8 of a field, shifted down to bit 0
_S8, _S16, _S32, _S48 = np.uint64(8), np.uint64(16), np.uint64(32), np.uint64(48)
_FF = np.uint64(0xFF)


@njit(cache=True, error_model="numpy", forceinline=True)
def spread(c0, c1, c2, c3):
    """Four bytes into the low bytes of four 16-bit fields."""
    return np.uint64(c0) | (np.uint64(c1) << _S16) | (np.uint64(c2) << _S32) | (np.uint64(c3) << _S48)


@njit(cache=True, error_model="numpy", forceinline=True)
def mul_norm8_fields(v, b):
    """mul_norm8 of each field of v by the byte b (fragment_ops.mul_norm8)."""
    t = v * b
    t = t + ((t >> _S8) & _LOW) + _HALF
    return (t >> _S8) & _LOW


@njit(cache=True, error_model="numpy", forceinline=True)
def blend_over8(target, y, x, s0, s1, s2, s3):
    """Pixel (x, y) of target (uint8 (height, width, 4): R, G, B, A) = the source (s0..s3, bytes)
    blended over it."""
    a = np.uint64(s3)
    v = (mul_norm8_fields(spread(s0, s1, s2, s3), a)
         + mul_norm8_fields(spread(target[y, x, 0], target[y, x, 1], target[y, x, 2], target[y, x, 3]),
                            np.uint64(255) - a))
    v = (v | (((v >> _S8) & _BIT8) * _FF)) & _LOW
    target[y, x, 0] = np.uint8(v & _FF)
    target[y, x, 1] = np.uint8((v >> _S16) & _FF)
    target[y, x, 2] = np.uint8((v >> _S32) & _FF)
    target[y, x, 3] = np.uint8((v >> _S48) & _FF)
