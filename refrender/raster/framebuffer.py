"""Framebuffer objects: colour attachments, a depth attachment, and clears
(GL 4.3 §9.2 framebuffer objects, §9.2.8 attaching texture images, §17.4.3 clearing).

Arrays are stored bottom-up like GL: row 0 is window y = 0. A colour attachment
is an ndarray (height, width, channels) of uint8 (RGBA8/R8) or float32
(RGBA32F/R32F); passing an existing array (e.g. `tex.storage[face]`) renders into
it in place, which is how a cube-map face is attached (§9.2.8).
"""

import numpy as np

from refrender.errors import UserError
from refrender.raster import constants as C
from refrender.raster.engine import overlap
from refrender.raster.fragment_ops import clamp01, depth_to_unorm24, float_to_unorm8

COLOR_FORMATS = {C.RGBA8: (np.uint8, 4), C.RGBA32F: (np.float32, 4),
                 C.R8: (np.uint8, 1), C.R32F: (np.float32, 1)}
DEPTH_FORMATS = {C.DEPTH_COMPONENT24: np.uint32, C.DEPTH_COMPONENT32F: np.float32}
# The one format each storage layout holds (an attached array's format, §9.2.8)
_COLOR_FORMAT_OF = {(np.dtype(d), n): f for f, (d, n) in COLOR_FORMATS.items()}
_DEPTH_FORMAT_OF = {np.dtype(d): f for f, d in DEPTH_FORMATS.items()}
_DEPTH24_MAX = 16777215.0


def _color_attachment(i, entry, width, height):
    if isinstance(entry, np.ndarray):
        if (entry.ndim != 3 or entry.shape[:2] != (height, width) or entry.shape[2] not in (1, 4)
                or entry.dtype not in (np.uint8, np.float32)):
            raise UserError(f"raster Framebuffer: colors[{i}] has shape {entry.shape} dtype "
                            f"{entry.dtype}; expected ({height}, {width}, 4 or 1) uint8 or float32")
        if not entry.flags.c_contiguous or not entry.flags.writeable:
            raise UserError(f"raster Framebuffer: colors[{i}] must be a writeable C-contiguous "
                            "array (e.g. tex.storage[face])")
        return entry, _COLOR_FORMAT_OF[(entry.dtype, entry.shape[2])]
    if entry not in COLOR_FORMATS:
        raise UserError(f"raster Framebuffer: colors[{i}]={entry!r}; expected RGBA8, RGBA32F, "
                        "R8, R32F or an ndarray")
    dtype, channels = COLOR_FORMATS[entry]
    return np.zeros((height, width, channels), dtype), entry


def _depth_attachment(entry, width, height):
    """(array, format) of the depth attachment, (None, None) without one."""
    if entry is None:
        return None, None
    if isinstance(entry, np.ndarray):
        if (entry.shape != (height, width) or entry.dtype not in (np.uint32, np.float32)
                or not entry.flags.c_contiguous):
            raise UserError(f"raster Framebuffer: depth has shape {entry.shape} dtype {entry.dtype}; "
                            f"expected a C-contiguous ({height}, {width}) uint32 (DEPTH24) or float32")
        return entry, _DEPTH_FORMAT_OF[entry.dtype]
    if entry not in DEPTH_FORMATS:
        raise UserError(f"raster Framebuffer: depth={entry!r}; expected DEPTH_COMPONENT24, "
                        "DEPTH_COMPONENT32F, None or an ndarray")
    # The initial contents are undefined in GL; start at the clear value 1.0.
    if entry == C.DEPTH_COMPONENT24:
        return np.full((height, width), int(_DEPTH24_MAX), np.uint32), entry
    return np.ones((height, width), np.float32), entry


def _fill(target, value):
    """target[...] = value (one pixel), as a plain memory fill where the layout allows."""
    if (value == value[0]).all() and not np.isnan(value[0]):
        target.fill(value[0])
    elif target.dtype == np.uint8 and target.shape[2] == 4:
        target.view(np.uint32).fill(value.view(np.uint32)[0])      # 4 bytes = one pixel
    elif target.dtype == np.float32 and target.shape[2] == 4:
        pair = value.view(np.uint64)                                # 2 channels per word
        words = target.view(np.uint64).reshape(-1, 2)
        words[:, 0] = pair[0]
        words[:, 1] = pair[1]
    else:
        target[...] = value


class Framebuffer:
    """A framebuffer object with colour attachments (draw buffers 0..n-1) and a depth buffer.

    color[i] and depth are the attachments' arrays; color_formats[i] and depth_format their
    internal formats (an attached array has the one format its layout holds: uint8 with 4
    channels is RGBA8, a uint32 depth array DEPTH_COMPONENT24, ...)."""

    def __init__(self, width, height, colors=(C.RGBA8,), depth=C.DEPTH_COMPONENT24):
        width, height = int(width), int(height)
        if width <= 0 or height <= 0:
            raise UserError(f"raster Framebuffer: size {width}x{height}; expected positive")
        self.width, self.height = width, height
        attached = [_color_attachment(i, e, width, height) for i, e in enumerate(colors)]
        self.color = [a for a, _ in attached]
        self.color_formats = [f for _, f in attached]
        self.depth, self.depth_format = _depth_attachment(depth, width, height)

    def clear(self, color=(0.0, 0.0, 0.0, 0.0), depth=1.0, buffers=None):
        """§17.4.3: clear the colour attachments listed in `buffers` (None = all) and
        the depth buffer (depth=None leaves it). Clear values are converted like
        fragment values: clamped and RNE-rounded for fixed-point attachments."""
        if len(color) != 4:
            raise UserError(f"raster Framebuffer.clear: color={color!r}; expected (r, g, b, a)")
        # after every earlier draw into these attachments (engine/overlap.py)
        overlap.finish_if_sharing(self.color + ([self.depth] if self.depth is not None else []))
        indices = range(len(self.color)) if buffers is None else buffers
        for i in indices:
            if not 0 <= i < len(self.color):
                raise UserError(f"raster Framebuffer.clear: buffers has {i}; the framebuffer "
                                f"has {len(self.color)} colour attachments")
            target = self.color[i]
            nc = target.shape[2]
            if target.dtype == np.uint8:
                value = np.array([float_to_unorm8(np.float32(c)) for c in color[:nc]], np.uint8)
            else:
                value = np.array(color[:nc], np.float32)
            _fill(target, value)
        if depth is not None and self.depth is not None:
            if self.depth_format == C.DEPTH_COMPONENT24:
                self.depth[...] = depth_to_unorm24(np.float32(depth))
            else:
                self.depth[...] = clamp01(np.float32(depth))

    def read_depth(self):
        """The depth buffer as float64 values in [0, 1] (k / (2^24 - 1) for DEPTH24)."""
        if self.depth is None:
            raise UserError("raster Framebuffer.read_depth: the framebuffer has no depth buffer")
        overlap.finish_if_sharing([self.depth])
        if self.depth_format == C.DEPTH_COMPONENT24:
            return self.depth.astype(np.float64) / _DEPTH24_MAX
        return self.depth.astype(np.float64)
