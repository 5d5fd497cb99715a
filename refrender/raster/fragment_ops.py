"""Per-fragment operations (GL 4.3 §17.3): depth test, depth conversion, blending,
and the float -> fixed-point colour conversion of eq. 2.3 (§2.3.4, §17.3.8-17.3.10).

Implementation-defined choices (docs/semantics.md):
- float -> UNORM8: clamp to [0, 1] (NaN -> 0, +Inf -> 255), then round-to-nearest-even
  of the float32 product c * 255.0f (what llvmpipe's cvtps2dq gives).
- DEPTH_COMPONENT24: k = RNE(clamp(z, 0, 1) * 16777215.0f), float32 product (llvmpipe and dEQP).
  DEPTH_COMPONENT32F stores clamp(z, 0, 1) as float32.
- Blending on UNORM8 targets is done in 8-bit integers, as llvmpipe does
  (lp_bld_blend_aos.c): the source colour is first converted to UNORM8 as above,
  factors are 8-bit (ONE_MINUS_X = 255 - X), each product is
  mul(a, b) = (t + (t >> 8) + 128) >> 8 with t = a b (lp_build_mul_norm, a
  rounded a b / 255 that keeps 0 and 255 exact), and sums saturate. The spec asks
  only for a result "as if" blended in float with at least the destination's
  precision (§17.3.8); a float blend with one final rounding would differ from
  llvmpipe by up to one step per layer. RGBA32F targets blend in float32, unclamped.
- sRGB (§17.3.9, GL_FRAMEBUFFER_SRGB enabled, SRGB8_ALPHA8 target): R, G, B are encoded by
  linear_to_srgb8 (llvmpipe's approximation of eq. 17.1), alpha as UNORM8; blending on such a
  target is done in float32 on the linear values: the source clamped to [0, 1], the destination
  decoded (R, G, B by formats.SRGB8_TO_LINEAR, alpha k * (1/255)), table 17.1 in float32 (blend),
  then encoded (llvmpipe blends sRGB targets in float, lp_state_fs.c). With FRAMEBUFFER_SRGB
  disabled an SRGB8_ALPHA8 target is written and blended exactly as RGBA8.
"""

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from refrender.raster import constants as C
from refrender.raster.engine.approx import FAST_RSQRT, fast_rsqrt, fma32

F0 = np.float32(0.0)
F1 = np.float32(1.0)
F255 = np.float32(255.0)
F2P24M1 = np.float32(16777215.0)
# linear_to_srgb8's constants, computed as llvmpipe's C source does (lp_bld_format_srgb.c):
# double products of float literals rounded to float32 where the source mixes them
SRGB_A = np.float32(np.float64(np.float32(0.675)) * 1.0622 * 255.0)     # 0.675f * 1.0622 * 255.0f
SRGB_B = np.float32(np.float64(np.float32(0.325)) * 1.0622 * 255.0)     # 0.325f * 1.0622 * 255.0f
SRGB_C = np.float32(0.0620) * np.float32(-255.0)                         # -0.0620f * 255.0f
SRGB_LINEAR = np.float32(12.92) * F255                                   # 12.92f * 255.0f
SRGB_THRESHOLD = np.float32(0.0031308)



class FragmentOps(NamedTuple):
    """The per-fragment operation state of a draw (§17.3; dEQP's FragmentOperationState),
    as the tile kernel reads it. Blending is enabled per draw buffer (RenderTargets)."""
    depth_func: int
    depth_mask: bool
    blend_equation: int
    blend_src: int
    blend_dst: int


def fragment_ops(state) -> FragmentOps:
    """The bundle of a raster.State (GL's initial values where the State has them)."""
    return FragmentOps(int(state.depth_func), bool(state.depth_mask), int(state.blend_equation),
                       int(state.blend_src), int(state.blend_dst))


@njit(cache=True, error_model="numpy")
def clamp01(x):
    """clamp(x, 0, 1) with NaN -> 0 (GL leaves clamp(NaN) undefined; llvmpipe's conversions give 0)."""
    if not (x > F0):        # also catches NaN
        return F0
    if x > F1:
        return F1
    return x


@njit(cache=True, error_model="numpy")
def float_to_unorm8(x):
    """Eq. 2.3 with b = 8: RNE of the float32 product clamp(x) * 255.0f."""
    return np.uint8(np.rint(clamp01(np.float32(x)) * F255))


@njit(cache=True, error_model="numpy")
def linear_to_srgb8(x):
    """§17.3.9 eq. 17.1 (c_s = 12.92 c_l for c_l < 0.0031308, else 1.055 c_l^0.41666 - 0.055) then
    eq. 2.3 with b = 8, as llvmpipe computes them (lp_build_linear_to_srgb), bit for bit:

        c = clamp(x, 0, 1)                       (NaN -> 0)
        c <= 0.0031308f:  v = c * (12.92f * 255.0f)
        else:             x05 = c * rsqrt(c);  x0375 = rsqrt(rsqrt(x05 * c))      (c^0.5, c^0.375)
                          v = A * x0375 + fma(B, x05, C)
        result = RNE(v)

    with A = 0.675 * 1.0622 * 255, B = 0.325 * 1.0622 * 255, C = -0.062 * 255 (SRGB_A/B/C) and
    rsqrt the CPU's approximate reciprocal square root (engine/approx.fast_rsqrt, x86 RSQRTPS;
    where llvmpipe has none it takes x05 = sqrt(c), x0375 = sqrt(sqrt(x05 * c)), and so does
    this). llvmpipe's stated error bound: 0.6 of an 8-bit step from the exact curve."""
    c = clamp01(np.float32(x))
    if c <= SRGB_THRESHOLD:
        v = c * SRGB_LINEAR
    else:
        if FAST_RSQRT:
            x05 = c * fast_rsqrt(c)
            x0375 = fast_rsqrt(fast_rsqrt(x05 * c))
        else:
            x05 = np.float32(math.sqrt(c))
            x0375 = np.float32(math.sqrt(np.float32(math.sqrt(x05 * c))))
        v = SRGB_A * x0375 + fma32(SRGB_B, x05, SRGB_C)
    return np.uint8(np.rint(v))


@njit(cache=True, error_model="numpy")
def unorm8_to_float(k):
    """Eq. 2.1: c / (2^8 - 1), as a float32 division."""
    return np.float32(k) / F255


@njit(cache=True, error_model="numpy")
def depth_to_unorm24(z):
    """Eq. 2.3 with b = 24 for a DEPTH_COMPONENT24 buffer: RNE(clamp(z) * 16777215.0f)."""
    return np.uint32(np.rint(clamp01(np.float32(z)) * F2P24M1))


@njit(cache=True, error_model="numpy")
def depth_passes(func, z_frag, z_stored):
    """§17.3.6: compare the incoming depth with the stored one (same representation)."""
    if func == C.LESS:
        return z_frag < z_stored
    if func == C.LEQUAL:
        return z_frag <= z_stored
    if func == C.GREATER:
        return z_frag > z_stored
    if func == C.GEQUAL:
        return z_frag >= z_stored
    if func == C.EQUAL:
        return z_frag == z_stored
    if func == C.NOTEQUAL:
        return z_frag != z_stored
    if func == C.ALWAYS:
        return True
    return False            # NEVER


@njit(cache=True, error_model="numpy")
def blend_factor(factor, s_c, s_a, d_c, d_a):
    """Table 17.2: the factor for one channel, from that channel's source and
    destination values (s_c, d_c) and the alphas (s_a, d_a)."""
    if factor == C.ZERO:
        return F0
    if factor == C.ONE:
        return F1
    if factor == C.SRC_ALPHA:
        return s_a
    if factor == C.ONE_MINUS_SRC_ALPHA:
        return F1 - s_a
    if factor == C.SRC_COLOR:
        return s_c
    if factor == C.ONE_MINUS_SRC_COLOR:
        return F1 - s_c
    if factor == C.DST_ALPHA:
        return d_a
    if factor == C.ONE_MINUS_DST_ALPHA:
        return F1 - d_a
    if factor == C.DST_COLOR:
        return d_c
    return F1 - d_c         # ONE_MINUS_DST_COLOR


@njit(cache=True, error_model="numpy")
def blend(equation, src_f, dst_f, s_c, s_a, d_c, d_a):
    """Table 17.1 with the factors of table 17.2 for one channel (float32)."""
    fs = blend_factor(src_f, s_c, s_a, d_c, d_a)
    fd = blend_factor(dst_f, s_c, s_a, d_c, d_a)
    if equation == C.FUNC_ADD:
        return s_c * fs + d_c * fd
    if equation == C.FUNC_SUBTRACT:
        return s_c * fs - d_c * fd
    if equation == C.FUNC_REVERSE_SUBTRACT:
        return d_c * fd - s_c * fs
    if equation == C.MIN:
        return min(s_c, d_c)
    return max(s_c, d_c)    # MAX


@njit(cache=True, error_model="numpy")
def mul_norm8(a, b):
    """a * b / 255 rounded, for 8-bit a, b (llvmpipe's lp_build_mul_norm)."""
    t = np.int64(a) * np.int64(b)
    return (t + (t >> 8) + 128) >> 8


@njit(cache=True, error_model="numpy")
def blend_factor8(factor, s_c, s_a, d_c, d_a):
    """Table 17.2 on 8-bit values (0..255)."""
    if factor == C.ZERO:
        return 0
    if factor == C.ONE:
        return 255
    if factor == C.SRC_ALPHA:
        return s_a
    if factor == C.ONE_MINUS_SRC_ALPHA:
        return 255 - s_a
    if factor == C.SRC_COLOR:
        return s_c
    if factor == C.ONE_MINUS_SRC_COLOR:
        return 255 - s_c
    if factor == C.DST_ALPHA:
        return d_a
    if factor == C.ONE_MINUS_DST_ALPHA:
        return 255 - d_a
    if factor == C.DST_COLOR:
        return d_c
    return 255 - d_c        # ONE_MINUS_DST_COLOR


@njit(cache=True, error_model="numpy")
def blend_unorm8(equation, src_f, dst_f, s_c, s_a, d_c, d_a):
    """Table 17.1 in 8-bit integers with saturation; returns the stored byte."""
    if equation == C.MIN:
        return np.uint8(min(s_c, d_c))
    if equation == C.MAX:
        return np.uint8(max(s_c, d_c))
    s = mul_norm8(s_c, blend_factor8(src_f, s_c, s_a, d_c, d_a))
    d = mul_norm8(d_c, blend_factor8(dst_f, s_c, s_a, d_c, d_a))
    if equation == C.FUNC_ADD:
        v = s + d
    elif equation == C.FUNC_SUBTRACT:
        v = s - d
    else:                   # FUNC_REVERSE_SUBTRACT
        v = d - s
    return np.uint8(min(max(v, 0), 255))
