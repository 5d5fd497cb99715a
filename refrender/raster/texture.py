"""Texture objects: targets, internal formats, storage, parameters, handles (GL 4.3 §8.5, §8.10, §8.17, §8.21).

    tex = Texture(TEXTURE_2D, width, height, depth=1, internal_format=RGBA8, data=None)
    tex.storage              # (layers, height, width, channels) uint8 / float32, row j = 0 is t = 0
    tex.set_parameters(min_filter=..., mag_filter=..., wrap_s=..., wrap_t=..., wrap_r=...,
                       border_color=(r, g, b, a), compare_mode=..., compare_func=...)
    tex.handle()             # what a draw's `textures` tuple holds; see sampling/handle.py

Formats: the texture formats of the registry (raster/formats.py; tables 8.12/8.13): RGBA8, RG8
and R8 are UNORM8 (uint8 storage, c/255 on sampling), SRGB8_ALPHA8 is uint8 whose R, G, B
sample through the sRGB decode (§8.24), RGBA32F and R32F store float32 as given. Storage has
the format's channel count: (..., 1) samples as (r, 0, 0, 1), (..., 2) as (r, g, 0, 1) (§8.21).
`tex.format` is the Format, `tex.internal_format` its GL enum. Depth textures (§8.23):
DEPTH_COMPONENT24 stores the 24-bit integer k in a uint32 (sampled as k * (1/(2^24 - 1))),
DEPTH_COMPONENT32F float32; they sample as (d, 0, 0, 1), or, with compare_mode
COMPARE_REF_TO_TEXTURE, through texture_2d_shadow (§8.23.1: compare_func, GL's default LEQUAL;
compare mode's default NONE). A depth texture layer is a depth attachment:
`Framebuffer(w, h, colors=(), depth=tex.storage[0, :, :, 0])` renders into it in place.

Targets: TEXTURE_2D (1 layer), TEXTURE_3D (`depth` layers, layer k is r-slice k),
TEXTURE_CUBE_MAP (6 square layers in GL face order +X, -X, +Y, -Y, +Z, -Z) and TEXTURE_2D_ARRAY
(`depth` layers, each sampled alone: the layer is chosen from r, §8.14.2). Only level 0
exists (no mipmaps). The initial parameters are GL's (§8.21): min filter
NEAREST_MIPMAP_LINEAR (so, with one level, the texture is incomplete, §8.17, and samples
(0, 0, 0, 1)), mag filter LINEAR, all wraps REPEAT, border colour (0, 0, 0, 0).

The handle refers to `storage` itself, never a copy: rendering into `storage[face]` through a
framebuffer and then sampling sees the rendered texels.
"""

import numpy as np

from refrender.errors import UserError
from refrender.raster import constants as C
from refrender.raster import formats, sampling
from refrender.raster.engine import overlap
from refrender.raster.sampling import (texel_fetch_2d, texel_fetch_2d_array, texel_fetch_3d, texture_2d,
                                       texture_2d_array, texture_2d_shadow, texture_3d, texture_cube)

# The import surface re-exported by refrender.raster (shaders call the sampling functions).
__all__ = ["Texture", "sample", "sample_shadow", "fetch", "texture_2d", "texture_3d", "texture_cube",
           "texture_2d_array", "texture_2d_shadow", "texel_fetch_2d", "texel_fetch_3d", "texel_fetch_2d_array"]

_TARGETS = {C.TEXTURE_2D: "TEXTURE_2D", C.TEXTURE_3D: "TEXTURE_3D", C.TEXTURE_CUBE_MAP: "TEXTURE_CUBE_MAP",
            C.TEXTURE_2D_ARRAY: "TEXTURE_2D_ARRAY"}
_COMPARE_MODES = (C.NONE, C.COMPARE_REF_TO_TEXTURE)
_COMPARE_FUNCS = (C.NEVER, C.LESS, C.EQUAL, C.LEQUAL, C.GREATER, C.NOTEQUAL, C.GEQUAL, C.ALWAYS)
_DEPTH24_MAX = 16777215
_INV_DEPTH24 = np.float32(1.0 / 16777215.0)   # llvmpipe's lp_build_unsigned_norm_to_float scale, see docs/semantics.md
_PLAIN_FILTERS = {C.NEAREST: sampling.FILTER_NEAREST, C.LINEAR: sampling.FILTER_LINEAR}
_MIPMAP_FILTERS = (C.NEAREST_MIPMAP_NEAREST, C.LINEAR_MIPMAP_NEAREST, C.NEAREST_MIPMAP_LINEAR, C.LINEAR_MIPMAP_LINEAR)
_WRAPS = (C.REPEAT, C.CLAMP_TO_EDGE, C.CLAMP_TO_BORDER, C.MIRRORED_REPEAT)
_INV255 = np.float32(1.0 / 255.0)  # llvmpipe converts UNORM8 as c * (1/255), see docs/semantics.md (Textures and sampling)


class Texture:
    """One texture object with a single level (level 0)."""

    def __init__(self, target, width, height, depth=1, internal_format=C.RGBA8, data=None):
        if target not in _TARGETS:
            raise UserError(f"Texture: target {C.enum_name(target, 'target')} is not TEXTURE_2D, TEXTURE_3D, "
                            "TEXTURE_CUBE_MAP or TEXTURE_2D_ARRAY")
        fmt = formats.BY_ENUM.get(internal_format) if isinstance(internal_format, (int, np.integer)) else None
        if fmt not in formats.TEXTURE_FORMATS:
            raise UserError(
                f"Texture: internal_format {C.enum_name(internal_format, 'format')} "
                f"is not one of {formats.names(formats.TEXTURE_FORMATS)}"
            )
        for name, value in (("width", width), ("height", height), ("depth", depth)):
            if not isinstance(value, (int, np.integer)) or value < 1:
                raise UserError(f"Texture: {name} must be a positive integer, got {value!r}")
        if target == C.TEXTURE_CUBE_MAP and width != height:
            raise UserError(f"Texture: cube-map faces must be square (§8.5), got width {width}, height {height}")
        if target not in (C.TEXTURE_3D, C.TEXTURE_2D_ARRAY) and depth != 1:
            raise UserError(f"Texture: depth must be 1 for {_TARGETS[target]}, got {depth}")
        if fmt.kind == "depth" and target not in (C.TEXTURE_2D, C.TEXTURE_2D_ARRAY):
            raise UserError(f"Texture: depth formats are for TEXTURE_2D and TEXTURE_2D_ARRAY, not {_TARGETS[target]}")
        layers = {C.TEXTURE_2D: 1, C.TEXTURE_3D: depth, C.TEXTURE_CUBE_MAP: 6, C.TEXTURE_2D_ARRAY: depth}[target]
        self.target = int(target)
        self.internal_format = int(internal_format)
        self.width, self.height, self.depth = int(width), int(height), int(depth)
        self.format = fmt
        self.storage = np.zeros((layers, height, width, fmt.channels), dtype=fmt.dtype)
        self._unorm = fmt.kind in ("unorm", "srgb")      # 8-bit integer storage
        self._depth24 = fmt.name == "DEPTH_COMPONENT24"  # 24-bit integers in uint32 storage
        # Initial state, §8.21 (table 23.14/23.15).
        self.min_filter = C.NEAREST_MIPMAP_LINEAR
        self.mag_filter = C.LINEAR
        self.wrap_s = self.wrap_t = self.wrap_r = C.REPEAT
        self.border_color = (0.0, 0.0, 0.0, 0.0)
        self.compare_mode = C.NONE
        self.compare_func = C.LEQUAL
        if data is not None:
            self.upload(data)

    def upload(self, data, layer=None):
        """Copy texels into storage (glTexSubImage*, in place).

        `data` has the storage's shape, or that of one layer (height, width, channels) when
        `layer` is given (or the texture has one layer); for one-channel formats the last axis
        may be left out. Row 0 is the bottom row (t = 0). The 8-bit formats (RGBA8, RG8, R8,
        SRGB8_ALPHA8, whose bytes are sRGB-encoded) want uint8; DEPTH_COMPONENT24 wants integers
        in [0, 2^24 - 1] (the stored k, depth k / (2^24 - 1)); the float formats
        (DEPTH_COMPONENT32F included) take any float array and store it as float32.
        """
        data = np.asarray(data)
        overlap.finish()                     # no pending draw still samples or writes it
        target = self.storage if layer is None else self.storage[layer]
        if layer is None and self.storage.shape[0] == 1 and data.ndim in (2, 3) and data.shape[:2] == target.shape[1:3]:
            target = self.storage[0]
        shape = target.shape
        if data.shape != shape and not (shape[-1] == 1 and data.shape == shape[:-1]):
            raise UserError(f"Texture.upload: data has shape {data.shape}, expected {shape}")
        if self._unorm and data.dtype != np.uint8:
            raise UserError(f"Texture.upload: 8-bit formats take uint8 data, got dtype {data.dtype}")
        if self._depth24:
            if data.dtype.kind not in "ui" or (data.size and (data.min() < 0 or data.max() > _DEPTH24_MAX)):
                raise UserError("Texture.upload: DEPTH_COMPONENT24 takes integers in [0, 2^24 - 1]")
        elif not self._unorm and data.dtype.kind != "f":
            raise UserError(f"Texture.upload: float formats take float data, got dtype {data.dtype}")
        target[...] = data.reshape(shape)

    def set_parameters(self, min_filter=None, mag_filter=None, wrap_s=None, wrap_t=None, wrap_r=None, border_color=None,
                       compare_mode=None, compare_func=None):
        """glTexParameter: set any of the listed parameters, keep the others (§8.10).

        compare_mode NONE or COMPARE_REF_TO_TEXTURE, compare_func one of the eight depth
        functions (§8.23.1); they apply to depth formats only (a colour texture keeps them as
        state and samples as without them, as GL)."""
        if compare_mode is not None:
            if compare_mode not in _COMPARE_MODES:
                raise UserError(f"Texture.set_parameters: compare_mode {C.enum_name(compare_mode, 'compare_mode')} "
                                "is not NONE or COMPARE_REF_TO_TEXTURE")
            self.compare_mode = int(compare_mode)
        if compare_func is not None:
            if compare_func not in _COMPARE_FUNCS:
                raise UserError(f"Texture.set_parameters: compare_func {C.enum_name(compare_func, 'depth_func')} "
                                "is not a depth function (NEVER ... ALWAYS)")
            self.compare_func = int(compare_func)
        if min_filter is not None:
            if min_filter not in _PLAIN_FILTERS and min_filter not in _MIPMAP_FILTERS:
                raise UserError(f"Texture.set_parameters: min_filter {C.enum_name(min_filter, 'filter')} is not a filter (table 8.16)")
            self.min_filter = int(min_filter)
        if mag_filter is not None:
            if mag_filter not in _PLAIN_FILTERS:
                raise UserError(f"Texture.set_parameters: mag_filter {C.enum_name(mag_filter, 'filter')} is not NEAREST or LINEAR")
            self.mag_filter = int(mag_filter)
        for name, value in (("wrap_s", wrap_s), ("wrap_t", wrap_t), ("wrap_r", wrap_r)):
            if value is not None:
                if value not in _WRAPS:
                    raise UserError(
                        f"Texture.set_parameters: {name} {C.enum_name(value, 'wrap')} is not REPEAT, CLAMP_TO_EDGE, "
                        "CLAMP_TO_BORDER or MIRRORED_REPEAT"
                    )
                setattr(self, name, int(value))  # plain ints: one numba handle type
        if border_color is not None:
            values = tuple(float(c) for c in border_color)
            if len(values) != 4:
                raise UserError(f"Texture.set_parameters: border_color needs 4 values (r, g, b, a), got {len(values)}")
            self.border_color = values
        return self

    @property
    def complete(self):
        """§8.17: with only level 0, a mipmapping minification filter makes the texture incomplete."""
        return self.min_filter in _PLAIN_FILTERS

    def _border(self):
        """The border colour as sampled: clamped to [0, 1] for the 8-bit formats and
        DEPTH_COMPONENT24 (§8.14.2), as the base format's components (RED and DEPTH_COMPONENT
        (r, 0, 0, 1), RG (r, g, 0, 1), §8.21). sRGB8: used as given (linear), not decoded, as
        llvmpipe does (the 3D CLAMP_TO_BORDER cross-check)."""
        border = np.array(self.border_color, dtype=np.float32)
        if self._unorm or self._depth24:
            border = np.minimum(np.maximum(border, np.float32(0.0)), np.float32(1.0))
        if self.format.base in ("RED", "DEPTH_COMPONENT"):
            border = np.array([border[0], 0.0, 0.0, 1.0], dtype=np.float32)
        elif self.format.base == "RG":
            border = np.array([border[0], border[1], 0.0, 1.0], dtype=np.float32)
        return tuple(np.float32(c) for c in border)

    def handle(self):
        """A sampling.TextureHandle: the tuple shaders read, referring to `storage` itself.

        Without derivatives we cannot tell minification from magnification, so different plain
        min and mag filters are not emulated and raise here (set both to the same filter).
        The handle is made again only when the storage array or a parameter has changed (a
        draw asks for every texture's handle, and making one costs more than small draws).
        """
        state = (self.storage, self.min_filter, self.mag_filter, self.wrap_s, self.wrap_t, self.wrap_r,
                 self.border_color, self.compare_mode, self.compare_func)
        made = getattr(self, "_made", None)
        if made is None or made[0][0] is not state[0] or made[0][1:] != state[1:]:
            made = self._made = (state, self._new_handle())
        return made[1]

    def _new_handle(self):
        if not self.complete:
            filt = sampling.FILTER_INCOMPLETE
        elif self.min_filter != self.mag_filter:
            raise UserError(
                f"Texture.handle: min_filter {C.enum_name(self.min_filter, 'filter')} differs from "
                f"mag_filter {C.enum_name(self.mag_filter, 'filter')}; choosing between them needs "
                "derivatives, which are not emulated: set both to the same filter"
            )
        else:
            filt = _PLAIN_FILTERS[self.min_filter]
        scale = _INV255 if self._unorm else (_INV_DEPTH24 if self._depth24 else np.float32(1.0))
        # llvmpipe's 8.8 fixed-point path: UNORM8, LINEAR, and only REPEAT / CLAMP_TO_EDGE on the
        # axes the target uses (r for 3D only); everything else takes the float path (sRGB8
        # included: llvmpipe decodes its texels to float before filtering them, §8.24).
        axes = {C.TEXTURE_2D: 2, C.TEXTURE_CUBE_MAP: 2, C.TEXTURE_2D_ARRAY: 2, C.TEXTURE_3D: 3}[self.target]
        simple = all(w in (C.REPEAT, C.CLAMP_TO_EDGE) for w in (self.wrap_s, self.wrap_t, self.wrap_r)[:axes])
        fixed = int(self.format.kind == "unorm" and filt == sampling.FILTER_LINEAR and simple)
        # the depth comparison applies to depth formats only (§8.23.1); its func is compiled in
        compare = self.compare_func if self.format.kind == "depth" and self.compare_mode == C.COMPARE_REF_TO_TEXTURE else 0
        handle = sampling.TextureHandle(
            self.storage, self.format, self.target, filt, fixed, self.wrap_s, self.wrap_t, self.wrap_r, self._border(), scale,
            compare
        )
        return handle


def sample(texture, coords):
    """texture()/texelFetch-free lookups at many coordinates: (N, 2) for 2D, (N, 3) for 3D, cube
    and 2D arrays ((s, t, layer)).

    Returns float32 (N, 4). `texture` is a Texture or a handle. Cube coordinates are directions.
    """
    h = texture.handle() if isinstance(texture, Texture) else texture
    coords = np.ascontiguousarray(coords, dtype=np.float32)
    out = np.zeros((coords.shape[0], 4), dtype=np.float32)
    target = sampling.handle_target(h)
    need = 2 if target == C.TEXTURE_2D else 3
    if coords.ndim != 2 or coords.shape[1] != need:
        raise UserError(f"sample: coords must have shape (N, {need}) for {_TARGETS[target]}, got {coords.shape}")
    sampling.sample_many(h, coords, out)
    return out


def sample_shadow(texture, coords):
    """texture(sampler2DShadow, vec3(s, t, ref)) at many (N, 3) coordinates (s, t, ref) of a 2D
    depth texture; float32 (N,)."""
    h = texture.handle() if isinstance(texture, Texture) else texture
    coords = np.ascontiguousarray(coords, dtype=np.float32)
    if sampling.handle_target(h) != C.TEXTURE_2D or coords.ndim != 2 or coords.shape[1] != 3:
        raise UserError(f"sample_shadow: a TEXTURE_2D and coords (N, 3) (s, t, ref), got {coords.shape}")
    out = np.zeros(coords.shape[0], dtype=np.float32)
    sampling.sample_shadow_many(h, coords, out)
    return out


def fetch(texture, indices):
    """texelFetch at many integer texel positions: (N, 2) (i, j) for 2D, (N, 3) (i, j, k) for 3D
    and (i, j, layer) for 2D arrays."""
    h = texture.handle() if isinstance(texture, Texture) else texture
    indices = np.ascontiguousarray(indices, dtype=np.int64)
    out = np.zeros((indices.shape[0], 4), dtype=np.float32)
    target = sampling.handle_target(h)
    need = {C.TEXTURE_2D: 2, C.TEXTURE_3D: 3, C.TEXTURE_2D_ARRAY: 3}.get(target)
    if need is None or indices.ndim != 2 or indices.shape[1] != need:
        raise UserError(f"fetch: indices must be (N, 2) for TEXTURE_2D or (N, 3) for TEXTURE_3D and "
                        f"TEXTURE_2D_ARRAY, got {indices.shape}")
    sampling.fetch_many(h, indices, out)
    return out
