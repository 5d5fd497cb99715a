"""Texture handles: what `Texture.handle()` returns and shaders receive (GL 4.3 §8.1 texture
objects, §8.21 sampler state). See the TextureHandle docstring for why it is a plain tuple."""

from typing import NamedTuple

import numpy as np
from numba import njit
from numba.extending import overload

from refrender.raster import formats

from refrender.raster.engine.borrow import array_at
from refrender.raster.engine.format_key import FormatKey, key_of


class _HandleFields(NamedTuple):
    address: int        # storage's data pointer
    layers: int         # storage.shape: (layers, height, width, channels)
    height: int
    width: int
    channels: int
    kind: object        # a zero of the storage dtype (np.uint8, np.uint32 or np.float32): types the view
    format: object      # FormatKey: the format (raster/formats.py) and the compare func in the handle's numba type
    target: int
    filter: int         # FILTER_*
    fixed: int          # 1: LINEAR goes through the 8.8 fixed-point path, see _fixed_coord
    wrap_s: int         # GL enums
    wrap_t: int
    wrap_r: int
    border: tuple       # 4 float32, clamped to the format and as the format's components
    scale: object       # float32: 1/255 for UNORM8 and sRGB8 (its alpha), 1/(2^24-1) for DEPTH24, 1 for float formats


class TextureHandle(_HandleFields):
    """What `Texture.handle()` returns and shaders receive: where the storage is, plus the sampling state.

    A plain (named) tuple of numbers on purpose (and a FormatKey, a one-byte record scalar never
    read, whose dtype makes the format part of the handle's numba type: engine/format_key.py).
    numba reference-counts every array it takes
    out of a tuple or a structure, with atomic operations that cost more than a bilinear
    lookup (docs/performance.md has the figures) and make threads sharing a handle stall each other. The
    samplers rebuild a view of the storage from `address` and the shape (`_view`, borrow.array_at):
    a numba array without a reference count, so a lookup does no atomic operation at all.

    The Python object keeps `storage` alive (attribute `keep`) for as long as the handle
    lives; a draw holds its `textures` tuple for the whole call. Do not keep a handle inside
    compiled code beyond the life of its Python object.
    """

    def __new__(cls, storage, fmt, target, filter, fixed, wrap_s, wrap_t, wrap_r, border, scale, compare=0):
        """`fmt` is the texture's Format (raster/formats.py); storage has its dtype and channels.
        `compare`: the depth comparison func (GL enum) where TEXTURE_COMPARE_MODE is
        COMPARE_REF_TO_TEXTURE, else 0; it goes into the format key (engine/format_key.py)."""
        if not storage.flags.c_contiguous or storage.ndim != 4 or storage.ctypes.data % 4:
            raise ValueError("TextureHandle: storage must be a C-contiguous, 4-byte aligned 4-D array")
        if storage.dtype != fmt.dtype or storage.shape[3] != fmt.channels:
            raise ValueError(f"TextureHandle: storage {storage.dtype} x {storage.shape[3]} is not {fmt.name}")
        kind = storage.dtype.type(0)
        self = super().__new__(cls, storage.ctypes.data, *storage.shape, kind, FormatKey(fmt.key, compare),
                               int(target),
                               int(filter),
                               int(fixed), int(wrap_s), int(wrap_t), int(wrap_r),
                               tuple(np.float32(c) for c in border), np.float32(scale))
        self.keep = storage
        return self


@njit(cache=True, forceinline=True)
def view(h):
    """The handle's storage, (layers, height, width, channels) (see TextureHandle)."""
    return array_at(h.address, h.kind, (h.layers, h.height, h.width, h.channels))


def fixed_word(fmt):
    """A zero of the integer one texel of an 8-bit UNORM format loads as on the 8.8 fixed-point
    path (engine/fixed_filter.py, lanes_path.py), chosen at compile time from the format key:
    uint32 for RGBA8 (r in the low byte), uint16 for RG8 (r, g), uint8 for R8; the missing
    components read as (.., 0, 255), the base-format conversion RG -> (r, g, 0, 1), RED ->
    (r, 0, 0, 1) (§8.21)."""
    raise NotImplementedError("jitted code only")


@overload(fixed_word, jit_options={"forceinline": True})
def _fixed_word_of_format(fmt):
    word = {4: np.uint32, 2: np.uint16, 1: np.uint8}[formats.by_enum(key_of(fmt)).channels]
    return lambda fmt: word(0)


def plain_rgba(fmt):
    """True (a compile-time constant) for RGBA8 and RGBA32F: four stored components returned as
    c * scale, the formats lanes_path.nearest_cube gathers directly."""
    raise NotImplementedError("jitted code only")


@overload(plain_rgba, jit_options={"forceinline": True})
def _plain_rgba_of_format(fmt):
    f = formats.by_enum(key_of(fmt))
    plain = f.channels == 4 and f.kind in ("unorm", "float")
    return lambda fmt: plain


FILTER_INCOMPLETE = -1     # a *_MIPMAP_* minification filter on a one-level texture (§8.17)
FILTER_NEAREST = 0
FILTER_LINEAR = 1

F0 = np.float32(0.0)
F05 = np.float32(0.5)
F1 = np.float32(1.0)
