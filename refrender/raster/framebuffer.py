"""Framebuffer objects: colour attachments, a depth attachment, and clears
(GL 4.3 §9.2 framebuffer objects, §9.2.8 attaching texture images, §17.4.3 clearing).

Arrays are stored bottom-up like GL: row 0 is window y = 0. A colour attachment has a
renderable colour format of the registry (raster/formats.py: RGBA8, RG8, R8, SRGB8_ALPHA8,
RGBA32F, R32F) and is an ndarray (height, width, channels) of its dtype. `colors` entries are
formats (a new array), `(array, format)` pairs, or bare arrays, which are taken to have the
first format of their layout (uint8 x 4 is RGBA8: pass (array, SRGB8_ALPHA8) for sRGB); passing
an existing array (e.g. `tex.storage[face]`, or `(tex.storage[face], tex.internal_format)`)
renders into it in place, which is how a cube-map face is attached (§9.2.8).
"""

import numpy as np

from refrender.errors import UserError
from refrender.raster import constants as C
from refrender.raster import formats
from refrender.raster.engine import overlap
from refrender.raster.fragment_ops import clamp01, depth_to_unorm24, float_to_unorm8

_DEPTH24_MAX = 16777215.0


def _format_of(entry, allowed):
    """The Format of a GL enum among `allowed`, else None."""
    fmt = formats.BY_ENUM.get(entry) if isinstance(entry, (int, np.integer)) and not isinstance(entry, bool) else None
    return fmt if fmt in allowed else None


def _color_attachment(i, entry, width, height):
    """(array, Format) of colour attachment i: a format, an (array, format) pair or an array."""
    fmt = None
    if isinstance(entry, tuple) and len(entry) == 2 and isinstance(entry[0], np.ndarray):
        entry, fmt = entry
        fmt = _format_of(fmt, formats.COLOR_FORMATS)
        if fmt is None:
            raise UserError(f"raster Framebuffer: colors[{i}] pairs an array with {entry!r}; expected one of "
                            f"{formats.names(formats.COLOR_FORMATS)}")
    if isinstance(entry, np.ndarray):
        if fmt is None:
            fmt = formats.layout_default(entry.dtype, entry.shape[2] if entry.ndim == 3 else 0,
                                         formats.COLOR_FORMATS)
        if (entry.ndim != 3 or entry.shape[:2] != (height, width) or fmt is None
                or entry.dtype != fmt.dtype or entry.shape[2] != fmt.channels):
            raise UserError(f"raster Framebuffer: colors[{i}] has shape {entry.shape} dtype "
                            f"{entry.dtype}; expected ({height}, {width}, channels) of a colour format "
                            f"({formats.names(formats.COLOR_FORMATS)})")
        if not entry.flags.c_contiguous or not entry.flags.writeable:
            raise UserError(f"raster Framebuffer: colors[{i}] must be a writeable C-contiguous "
                            "array (e.g. tex.storage[face])")
        return entry, fmt
    fmt = _format_of(entry, formats.COLOR_FORMATS)
    if fmt is None:
        raise UserError(f"raster Framebuffer: colors[{i}]={entry!r}; expected one of "
                        f"{formats.names(formats.COLOR_FORMATS)}, an (array, format) pair or an ndarray")
    return np.zeros((height, width, fmt.channels), fmt.dtype), fmt


def _depth_attachment(entry, width, height):
    """(array, format) of the depth attachment, (None, None) without one."""
    if entry is None:
        return None, None
    if isinstance(entry, np.ndarray):
        if (entry.shape != (height, width) or entry.dtype not in (np.uint32, np.float32)
                or not entry.flags.c_contiguous):
            raise UserError(f"raster Framebuffer: depth has shape {entry.shape} dtype {entry.dtype}; "
                            f"expected a C-contiguous ({height}, {width}) uint32 (DEPTH24) or float32")
        return entry, formats.layout_default(entry.dtype, 1, formats.DEPTH_FORMATS).gl_enum
    if _format_of(entry, formats.DEPTH_FORMATS) is None:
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

    color[i] and depth are the attachments' arrays; formats[i] is colour attachment i's Format
    (raster/formats.py), color_formats[i] its GL enum, depth_format the depth buffer's GL enum (a
    bare attached array has the first format its layout holds: uint8 with 4 channels is RGBA8,
    a uint32 depth array DEPTH_COMPONENT24, ...)."""

    def __init__(self, width, height, colors=(C.RGBA8,), depth=C.DEPTH_COMPONENT24):
        width, height = int(width), int(height)
        if width <= 0 or height <= 0:
            raise UserError(f"raster Framebuffer: size {width}x{height}; expected positive")
        self.width, self.height = width, height
        attached = [_color_attachment(i, e, width, height) for i, e in enumerate(colors)]
        self.color = [a for a, _ in attached]
        self.formats = [f for _, f in attached]
        self.color_formats = [f.gl_enum for f in self.formats]
        self.depth, self.depth_format = _depth_attachment(depth, width, height)

    def clear(self, color=(0.0, 0.0, 0.0, 0.0), depth=1.0, buffers=None, framebuffer_srgb=False):
        """§17.4.3: clear the colour attachments listed in `buffers` (None = all) and
        the depth buffer (depth=None leaves it). Clear values are converted like
        fragment values: clamped and RNE-rounded for fixed-point attachments, and for an
        SRGB8_ALPHA8 attachment with framebuffer_srgb (GL_FRAMEBUFFER_SRGB enabled) R, G, B
        encoded linear -> sRGB (§17.3.9) as llvmpipe clears (formats.clear_srgb8: Mesa's CPU
        encode, which differs from the shader's fragment_ops.linear_to_srgb8)."""
        if len(color) != 4:
            raise UserError(f"raster Framebuffer.clear: color={color!r}; expected (r, g, b, a)")
        # after every earlier draw into these attachments (engine/overlap.py)
        overlap.finish_if_sharing(self.color + ([self.depth] if self.depth is not None else []))
        indices = range(len(self.color)) if buffers is None else buffers
        for i in indices:
            if not 0 <= i < len(self.color):
                raise UserError(f"raster Framebuffer.clear: buffers has {i}; the framebuffer "
                                f"has {len(self.color)} colour attachments")
            target, fmt = self.color[i], self.formats[i]
            nc = target.shape[2]
            if fmt.kind == "srgb" and framebuffer_srgb:
                value = np.array([formats.clear_srgb8(np.float32(clamp01(np.float32(c)))) for c in color[:3]]
                                 + [float_to_unorm8(np.float32(color[3]))], np.uint8)
            elif target.dtype == np.uint8:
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
