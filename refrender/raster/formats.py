"""The format registry: every texture and attachment format refrender knows, in one table
(GL 4.3 §8.5 tables 8.12-8.13 sized internal formats, §9.4 renderability, §8.24 and §17.3.9
sRGB; after Mesa's util_format_description and dEQP's tcu::TextureFormat).

    fmt = formats.by_enum(gl.SRGB8_ALPHA8)   # or formats.SRGB8_ALPHA8
    fmt.dtype, fmt.channels, fmt.kind        # uint8, 4, "srgb"
    fmt.key                                  # the compile-time format key (= fmt.gl_enum)

A Format says how a texel is stored and what it means:
- `gl_enum`, `name`: the sized internal format (glcorearb.h value, GL's name without GL_);
- `dtype`, `channels`: the storage of one texel, `channels` values of `dtype`
  (a texture's storage is (layers, height, width, channels), an attachment's (height, width, channels));
- `kind`: "unorm" (c / (2^b - 1), eq. 2.1), "srgb" (R, G, B decoded by the sRGB EOTF, §8.24;
  alpha unorm), "float" (stored as is) or "depth" (DEPTH_COMPONENT24 as a 24-bit integer in a
  uint32, DEPTH_COMPONENT32F as float32);
- `bits`: bits per channel (24 for DEPTH_COMPONENT24, which uses 24 of the uint32's 32 bits);
- `base`: the base internal format (table 8.11), which says what a lookup returns
  (table 15.1 / §8.21 texture base-format conversion: RED -> (r, 0, 0, 1), RG -> (r, g, 0, 1),
  RGBA -> (r, g, b, a));
- `renderable`: a colour (or depth) attachment may have it (§9.4);
- `filterable`: a texture of it may be sampled (the colour formats, and the depth formats: depth
  textures, sampled as (d, 0, 0, 1) or through a depth comparison, §8.23);
- `moderngl`: (components, dtype string) as moderngl spells it for ctx.texture, so the OpenGL
  twin (refrender/port/twin.py) makes the same format from this table; `moderngl_internal`
  is the internal_format moderngl must be given explicitly (sRGB: moderngl's default for
  (4, 'f1') is RGBA8), else None. Depth formats have none (the twin makes them itself, with
  glTexImage2D).

The compile-time key: a format's `key` is its GL enum. Texture handles carry it in their numba
type (sampling/handle.py), so each lookup compiles for the one format it reads; the tile kernel's
variant key has DEPTH_FORMAT and SRGB_WRITES (tiles.py). Adding a format is a row here plus its
rules where they differ (a conversion in sampling/float_path.texel and fragment_ops, a load in the
fixed-point filter if it takes the 8.8 path).

The conversions (see docs/semantics.md, Formats):
- UNORM8 -> float: c * (1/255.0f) (eq. 2.1 as llvmpipe computes it);
- DEPTH_COMPONENT24 -> float: k * (float)(1/(2^24 - 1)) (eq. 2.1; llvmpipe's
  lp_build_unsigned_norm_to_float for 24 bits, which fit a float32 mantissa);
- float -> UNORM8: RNE(clamp(c) * 255.0f) (eq. 2.3; fragment_ops.float_to_unorm8);
- sRGB8 -> linear (§8.24, eq. 8.14 approximated as llvmpipe does): SRGB8_TO_LINEAR below;
- linear -> sRGB8 (§17.3.9, eq. 17.1 approximated as llvmpipe does): fragment_ops.linear_to_srgb8.
"""

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from refrender.raster import constants as C

KINDS = ("unorm", "srgb", "float", "depth")
BASES = {"RED": 1, "RG": 2, "RGBA": 4, "DEPTH_COMPONENT": 1}


@dataclass(frozen=True)
class Format:
    """One sized internal format (see the module docstring for each field)."""
    name: str
    gl_enum: int
    dtype: type
    channels: int
    kind: str
    bits: int
    base: str
    renderable: bool
    filterable: bool
    moderngl: tuple
    moderngl_internal: int = None

    @property
    def key(self) -> int:
        """The compile-time format key: the GL enum (as DEPTH_FORMAT's values are)."""
        return self.gl_enum

    @property
    def is_color(self) -> bool:
        return self.kind != "depth"

    @property
    def is_8bit(self) -> bool:
        """Stored as 8-bit integers (UNORM8 or sRGB8): 8-bit attachments, clears and blending."""
        return self.kind in ("unorm", "srgb") and self.bits == 8


RGBA8 = Format("RGBA8", C.RGBA8, np.uint8, 4, "unorm", 8, "RGBA", True, True, (4, "f1"))
RG8 = Format("RG8", C.RG8, np.uint8, 2, "unorm", 8, "RG", True, True, (2, "f1"))
R8 = Format("R8", C.R8, np.uint8, 1, "unorm", 8, "RED", True, True, (1, "f1"))
SRGB8_ALPHA8 = Format("SRGB8_ALPHA8", C.SRGB8_ALPHA8, np.uint8, 4, "srgb", 8, "RGBA", True, True, (4, "f1"),
                      C.SRGB8_ALPHA8)
RGBA32F = Format("RGBA32F", C.RGBA32F, np.float32, 4, "float", 32, "RGBA", True, True, (4, "f4"))
R32F = Format("R32F", C.R32F, np.float32, 1, "float", 32, "RED", True, True, (1, "f4"))
# depth: moderngl's ctx.depth_texture() is DEPTH_COMPONENT24; it has no DEPTH_COMPONENT32F (the
# twin makes both with glTexImage2D), so neither has a moderngl spelling. Both are textures too
# (depth textures, §8.23): D24 samples as k * (1/(2^24 - 1)) in float32, D32F as stored.
DEPTH_COMPONENT24 = Format("DEPTH_COMPONENT24", C.DEPTH_COMPONENT24, np.uint32, 1, "depth", 24,
                           "DEPTH_COMPONENT", True, True, None)
DEPTH_COMPONENT32F = Format("DEPTH_COMPONENT32F", C.DEPTH_COMPONENT32F, np.float32, 1, "depth", 32,
                            "DEPTH_COMPONENT", True, True, None)

REGISTRY = (RGBA8, RG8, R8, SRGB8_ALPHA8, RGBA32F, R32F, DEPTH_COMPONENT24, DEPTH_COMPONENT32F)
BY_ENUM = {f.gl_enum: f for f in REGISTRY}
COLOR_FORMATS = tuple(f for f in REGISTRY if f.is_color and f.renderable)
TEXTURE_FORMATS = tuple(f for f in REGISTRY if f.filterable)    # colour formats first (layout_default)
DEPTH_FORMATS = tuple(f for f in REGISTRY if f.kind == "depth")


def by_enum(value) -> Format:
    """The Format of a GL enum (KeyError when refrender has none)."""
    return BY_ENUM[int(value)]


def names(formats) -> str:
    """'RGBA8, RG8, ...': for messages."""
    return ", ".join(f.name for f in formats)


def layout_default(dtype, channels, formats):
    """The first of `formats` stored as `channels` values of `dtype`: the format a bare array
    attachment is taken to have (RGBA8 for uint8 x 4; pass (array, format) for SRGB8_ALPHA8)."""
    for f in formats:
        if np.dtype(f.dtype) == np.dtype(dtype) and f.channels == channels:
            return f
    return None


# ---- sRGB decode (§8.24): llvmpipe's, tabulated --------------------------------------------
# GL 4.3 §8.24 eq. 8.14: c_l = c_s / 12.92 for c_s <= 0.04045, else ((c_s + 0.055) / 1.055)^2.4,
# c_s = k / 255. llvmpipe (Mesa lp_bld_format_srgb.c, lp_build_srgb_to_linear) approximates it,
# for the 8-bit value k as a float32 x = k:
#     k <= 15:  x * (1.0f / (12.6f * 255.0f))
#     else:     p(x) = fma(fma(x*x, c3, c1), x, fma(x*x, c2, c0))        (lp_build_polynomial)
#     c0 = 0.0023f, c1 = 0.0030f / 255.0f, c2 = 0.6935f / (255.0f * 255.0f),
#     c3 = 0.3012f / (255.0f * 255.0f * 255.0f)                            (float32 arithmetic)
# with fused multiply-adds (llvmpipe's lp_build_mad is llvm.fmuladd, an FMA on the CPUs that have
# one). The 256 results, as float32, are the table; measured equal to llvmpipe for all 256 (Mesa
# 22.3.6, tests/raster/test_formats_llvmpipe.py). Within 0.0012 of eq. 8.14 (0.3 UNORM8 steps).

def _fma32(a, b, c):
    """fma(a, b, c) rounded once to float32: the float64 product of two float32 is exact, and the
    sum rounded to float64 then float32 equals the single rounding for these 256 inputs (checked
    against llvmpipe, and against an exact rational evaluation in the tests)."""
    return np.float32(np.float64(a) * np.float64(b) + np.float64(c))


def _srgb8_to_linear_table():
    f = np.float32
    c0, c1 = f(0.0023), f(0.0030) / f(255.0)
    c2 = f(0.6935) / (f(255.0) * f(255.0))
    c3 = f(0.3012) / (f(255.0) * f(255.0) * f(255.0))
    lin = f(1.0) / (f(12.6) * f(255.0))
    table = np.empty(256, np.float32)
    for k in range(256):
        x = f(k)
        if k <= 15:
            table[k] = x * lin
        else:
            x2 = x * x
            table[k] = _fma32(_fma32(x2, c3, c1), x, _fma32(x2, c2, c0))
    return table


SRGB8_TO_LINEAR = _srgb8_to_linear_table()
SRGB8_TO_LINEAR.setflags(write=False)


# ---- sRGB encode of clear colours (§17.4.3 with §17.3.9): Mesa's, as llvmpipe clears ----------
# A clear is not shaded: llvmpipe packs the clear colour on the CPU with Mesa's
# util_format_linear_float_to_srgb_8unorm (src/util/format_srgb.h), a piecewise-linear fit of
# eq. 17.1 (with exponent 0.41666666) over 104 buckets of float32 bit patterns, not the shader's
# fragment_ops.linear_to_srgb8 (the two differ by one step for about 8% of values). The bucket
# table is the least-squares line through 255 * curve(x) + 0.5 of every 32nd float32 x of the
# bucket (Mesa's format_srgb.py), computed here once, on first use (clear_srgb8).

@njit(cache=True)
def _srgb8_clear_buckets():
    """The 104 (bias << 16 | scale) words of Mesa's util_format_linear_to_srgb_helper_table."""
    numexp, mantissa_msb, stepshift, mantshift = 13, 3, 5, 12
    nbuckets = numexp << mantissa_msb
    bucketsize = (1 << (23 - mantissa_msb)) >> stepshift
    sum_aa, sum_ab, sum_bb = float(bucketsize), 0.0, 0.0
    for i in range(bucketsize):
        j = (i << stepshift) >> mantshift
        sum_ab += j
        sum_bb += j * j
    inv_det = 1.0 / (sum_aa * sum_bb - sum_ab * sum_ab)
    words = np.empty(nbuckets, np.int64)
    bits = np.empty(1, np.uint32)
    as_float = bits.view(np.float32)
    for bucket in range(nbuckets):
        start = ((127 - numexp) << 23) + bucket * (bucketsize << stepshift)
        sum_a, sum_b = 0.0, 0.0
        for i in range(bucketsize):
            j = (i << stepshift) >> mantshift
            bits[0] = start + (i << stepshift)
            x = float(as_float[0])
            if x >= 0.0031308:
                curve = 1.055 * math.pow(x, 0.41666666) - 0.055
            else:
                curve = 12.92 * x
            val = curve * 255.0 + 0.5
            sum_a += val
            sum_b += j * val
        solved_a = inv_det * (sum_bb * sum_a - sum_ab * sum_b)
        solved_b = inv_det * (sum_aa * sum_b - sum_ab * sum_a)
        words[bucket] = (int(solved_a * 65536.0 / 512.0 + 0.5) << 16) + int(solved_b * 65536.0 + 0.5)
    return words


_CLEAR_BUCKETS = []


def clear_srgb8(x) -> int:
    """The sRGB8 byte llvmpipe stores for linear clear value x (Mesa's
    util_format_linear_float_to_srgb_8unorm): x clamped to [2^-13, 1 - 2^-24] (NaN -> 2^-13),
    bucket (bits(x) - bits(2^-13)) >> 20 of the table, t = bits(x) >> 12 & 255, result
    ((bias << 9) + scale * t) >> 16."""
    if not _CLEAR_BUCKETS:
        _CLEAR_BUCKETS.append(_srgb8_clear_buckets())
    minval, almostone = np.uint32((127 - 13) << 23), np.uint32(0x3F7FFFFF)
    x = np.float32(x)
    if not x > minval.view(np.float32):
        x = minval.view(np.float32)
    if x > almostone.view(np.float32):
        x = almostone.view(np.float32)
    b = int(np.float32(x).view(np.uint32))
    word = int(_CLEAR_BUCKETS[0][(b - int(minval)) >> 20])
    bias, scale = (word >> 16) << 9, word & 0xFFFF
    return (bias + scale * ((b >> 12) & 0xFF)) >> 16
