"""Texture handles: what `Texture.handle()` returns and shaders receive (GL 4.3 §8.1 texture
objects, §8.21 sampler state). See the TextureHandle docstring for why it is a plain tuple."""

from typing import NamedTuple

import numpy as np
from numba import njit

from refrender.raster.engine.borrow import array_at


class _HandleFields(NamedTuple):
    address: int        # storage's data pointer
    layers: int         # storage.shape: (layers, height, width, channels)
    height: int
    width: int
    channels: int
    kind: object        # a zero of the storage dtype (np.uint8 or np.float32): types the view
    target: int
    filter: int         # FILTER_*
    fixed: int          # 1: LINEAR goes through the 8.8 fixed-point path, see _fixed_coord
    wrap_s: int         # GL enums
    wrap_t: int
    wrap_r: int
    border: tuple       # 4 float32, clamped to the format and as the format's components
    scale: object       # float32: 1/255 for UNORM8, 1 for float formats


class TextureHandle(_HandleFields):
    """What `Texture.handle()` returns and shaders receive: where the storage is, plus the sampling state.

    A plain (named) tuple of numbers on purpose. numba reference-counts every array it takes
    out of a tuple or a structure, with atomic operations that cost more than a bilinear
    lookup (docs/performance.md has the figures) and make threads sharing a handle stall each other. The
    samplers rebuild a view of the storage from `address` and the shape (`_view`, borrow.array_at):
    a numba array without a reference count, so a lookup does no atomic operation at all.

    The Python object keeps `storage` alive (attribute `keep`) for as long as the handle
    lives; a draw holds its `textures` tuple for the whole call. Do not keep a handle inside
    compiled code beyond the life of its Python object.
    """

    def __new__(cls, storage, target, filter, fixed, wrap_s, wrap_t, wrap_r, border, scale):
        if not storage.flags.c_contiguous or storage.ndim != 4 or storage.ctypes.data % 4:
            raise ValueError("TextureHandle: storage must be a C-contiguous, 4-byte aligned 4-D array")
        kind = np.uint8(0) if storage.dtype == np.uint8 else np.float32(0)
        self = super().__new__(cls, storage.ctypes.data, *storage.shape, kind, int(target), int(filter),
                               int(fixed), int(wrap_s), int(wrap_t), int(wrap_r),
                               tuple(np.float32(c) for c in border), np.float32(scale))
        self.keep = storage
        return self


@njit(cache=True, forceinline=True)
def view(h):
    """The handle's storage, (layers, height, width, channels) (see TextureHandle)."""
    return array_at(h.address, h.kind, (h.layers, h.height, h.width, h.channels))


FILTER_INCOMPLETE = -1     # a *_MIPMAP_* minification filter on a one-level texture (§8.17)
FILTER_NEAREST = 0
FILTER_LINEAR = 1

F0 = np.float32(0.0)
F05 = np.float32(0.5)
F1 = np.float32(1.0)
