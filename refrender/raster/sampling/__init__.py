"""Texture sampling for shaders: the numba functions a shader calls (GL 4.3 §8.13-8.17, §11.1.3.2).

What a shader sees, mirroring GLSL:

    texture_2d(h, s, t)          texture(sampler2D, vec2(s, t))
    texture_3d(h, s, t, r)       texture(sampler3D, vec3(s, t, r))
    texture_cube(h, x, y, z)     texture(samplerCube, vec3(x, y, z))
    texture_2d_array(h, s, t, r) texture(sampler2DArray, vec3(s, t, r))
    texture_2d_shadow(h, s, t, ref)  texture(sampler2DShadow, vec3(s, t, ref)): one float32
    texel_fetch_2d(h, i, j)      texelFetch(sampler2D, ivec2(i, j), 0)
    texel_fetch_3d(h, i, j, k)   texelFetch(sampler3D, ivec3(i, j, k), 0)
    texel_fetch_2d_array(h, i, j, layer)  texelFetch(sampler2DArray, ivec3(i, j, layer), 0)

each returning a 4-tuple of float32 (texture_2d_shadow: one float32). `h` is `Texture.handle()`, a TextureHandle (below).
Called with f32x8 coordinates (a lanes shader, engine/lanes.py) they return four f32x8, the
same bits lane by lane (lanes_path.py).

The package, one module per concern:
    handle.py      TextureHandle, the storage view, the filter kinds
    rules.py       the addressing rules written once: table 8.18 (cube faces), eq. 8.7-8.8
                   and table 8.19 (wraps), llvmpipe's 8.8 fixed-point coordinates
    float_path.py  NEAREST and exact-weight LINEAR (float formats, CLAMP_TO_BORDER, MIRRORED_REPEAT)
    fixed_path.py  the 8.8 fixed-point LINEAR of UNORM8 with REPEAT / CLAMP_TO_EDGE
    scalar.py      the one-fragment forms, texelFetch, nearest_cube_texel
    lanes_path.py  the eight-fragment forms (the same integers, as vector code)
    this file      the shader-facing functions, choosing the scalar or lanes form by type

The rules followed (every choice is argued in docs/semantics.md (Textures and sampling)):
- unnormalised coordinates u = w_t * s, v = h_t * t, w = d_t * r (eq. 8.7, no offsets);
- NEAREST: texel (wrap(floor(u)), wrap(floor(v)), ...) (§8.14.2); REPEAT on a size that is not a
  power of two as llvmpipe, itrunc(fract_safe(s) * size) in float32 (rules.nearest_index);
- LINEAR, float path (float formats; UNORM8 with CLAMP_TO_BORDER or MIRRORED_REPEAT):
  i0 = wrap(floor(u - 1/2)), i1 = wrap(floor(u - 1/2) + 1), alpha = frac(u - 1/2), filtered
  as nested lerps a + alpha*(b - a) in s, then t, then r: eq. 8.9 / 8.10 rearranged, as
  llvmpipe's float path does it (unfused here);
- LINEAR, fixed-point path (UNORM8 with only REPEAT / CLAMP_TO_EDGE): llvmpipe's 8.8
  fixed-point weights and 8-bit lerps (rules.fixed_coord, engine/fixed_filter.py), bit-identical to llvmpipe;
- wrap() of table 8.19 for REPEAT, CLAMP_TO_EDGE, CLAMP_TO_BORDER, MIRRORED_REPEAT; an
  index outside the image (only CLAMP_TO_BORDER produces one) reads the border colour;
- cube maps: face by table 8.18 with ties to Z, then Y, then X, and s = s_c * (0.5/|m_a|) + 0.5
  (llvmpipe's rounding of (s_c/|m_a| + 1)/2); non-seamless (§8.13.1): each face is filtered
  alone with its wrap modes;
- an incomplete texture (a *_MIPMAP_* minification filter on our single-level textures,
  §8.17) samples (0, 0, 0, 1) (§11.1.3.5), texelFetch included;
- UNORM8 texels convert as c * (1/255) in float32 (eq. 2.1, written the llvmpipe way);
  DEPTH_COMPONENT24 as k * (1/(2^24 - 1)), a depth texture samples as (d, 0, 0, 1);
- 2D arrays: layer clamp(rne(r), 0, layers - 1) as llvmpipe (rules.layer_index; the spec's
  floor(r + 1/2) but at r = k + 1/2 with k even), then the 2D lookup in that layer;
- depth comparison (§8.23.1): float_path.sample_2d_compare, the func compiled in from the
  handle's key (engine/format_key.py), D_ref clamped to [0, 1] for DEPTH_COMPONENT24, LINEAR
  filtering the four 0/1 results with llvmpipe's weights (rules.linear_axis).

All arithmetic is float32; there is no allocation and no Python object on these paths.
"""

from numba import njit
from numba.extending import overload

from refrender.raster.constants import TEXTURE_2D, TEXTURE_2D_ARRAY, TEXTURE_3D
from refrender.raster.engine.lanes import f32x8
from refrender.raster.sampling.handle import FILTER_INCOMPLETE, FILTER_LINEAR, FILTER_NEAREST, TextureHandle  # noqa: F401
from refrender.raster.sampling.lanes_path import (texture_2d_array_lanes, texture_2d_lanes, texture_2d_shadow_lanes,
                                                  texture_3d_lanes, texture_cube_lanes)
from refrender.raster.sampling.rules import cube_face_st  # noqa: F401
from refrender.raster.sampling.scalar import (nearest_cube_texel, texel_fetch_2d, texel_fetch_2d_array,  # noqa: F401
                                              texel_fetch_3d, texture_2d_array_scalar, texture_2d_scalar,
                                              texture_2d_shadow_scalar, texture_3d_scalar, texture_cube_scalar)


@njit(cache=True, forceinline=True)
def texture_2d(h, s, t):
    """texture(sampler2D, vec2(s, t)) (§8.14-8.15, §11.1.3.5 for the incomplete case)."""
    return _texture_2d(h, s, t)


@njit(cache=True, forceinline=True)
def texture_3d(h, s, t, r):
    """texture(sampler3D, vec3(s, t, r)): NEAREST or trilinear LINEAR (eq. 8.10)."""
    return _texture_3d(h, s, t, r)


@njit(cache=True, forceinline=True)
def texture_cube(h, x, y, z):
    """texture(samplerCube, vec3(x, y, z)): face by table 8.18, then a 2D lookup in that face alone."""
    return _texture_cube(h, x, y, z)


@njit(cache=True, forceinline=True)
def texture_2d_array(h, s, t, r):
    """texture(sampler2DArray, vec3(s, t, r)) (§8.14.2): the layer clamp(rne(r), 0, layers - 1)
    as llvmpipe rounds it (rules.layer_index), then the 2D lookup of that layer alone: NEAREST,
    or LINEAR by the 8.8 fixed-point path or the float path as for texture_2d."""
    return _texture_2d_array(h, s, t, r)


@njit(cache=True, forceinline=True)
def texture_2d_shadow(h, s, t, ref):
    """texture(sampler2DShadow, vec3(s, t, ref)) (§8.23.1) on a depth texture: one float32 (an
    f32x8 in lanes), the comparison D_ref FUNC D_t of the texel NEAREST reads (0 or 1), or of
    the four LINEAR reads filtered with llvmpipe's weights (float_path.sample_2d_compare)."""
    return _texture_2d_shadow(h, s, t, ref)


# Each texture function has a scalar form and a lanes form, chosen by the coordinates' type;
# both give the same bits lane by lane. Both are inlined into the shader (a call costs about
# 4 ns, a third of a bilinear lookup); the float path inside them stays a call.

def _texture_2d(h, s, t):
    raise NotImplementedError("jitted code only")


@overload(_texture_2d, jit_options={"forceinline": True})
def _choose_2d(h, s, t):
    if f32x8 in (s, t):
        return texture_2d_lanes
    return lambda h, s, t: texture_2d_scalar(h, s, t)


def _texture_3d(h, s, t, r):
    raise NotImplementedError("jitted code only")


def _texture_cube(h, x, y, z):
    raise NotImplementedError("jitted code only")


@overload(_texture_3d, jit_options={"forceinline": True})
def _choose_3d(h, s, t, r):
    if f32x8 in (s, t, r):
        return texture_3d_lanes
    return lambda h, s, t, r: texture_3d_scalar(h, s, t, r)


@overload(_texture_cube, jit_options={"forceinline": True})
def _choose_cube(h, x, y, z):
    if f32x8 in (x, y, z):
        return texture_cube_lanes
    return lambda h, x, y, z: texture_cube_scalar(h, x, y, z)


def _three_coordinate_lookup(lanes_form, scalar_form):
    """A stub whose overload is `lanes_form` where a coordinate is an f32x8, else `scalar_form`
    (the lookups added with arguments (h, a, b, c), as their lanes forms take them)."""
    def stub(h, a, b, c):
        raise NotImplementedError("jitted code only")

    def choose(h, a, b, c):
        if f32x8 in (a, b, c):
            return lanes_form
        return lambda h, a, b, c: scalar_form(h, a, b, c)

    overload(stub, jit_options={"forceinline": True})(choose)
    return stub


_texture_2d_array = _three_coordinate_lookup(texture_2d_array_lanes, texture_2d_array_scalar)
_texture_2d_shadow = _three_coordinate_lookup(texture_2d_shadow_lanes, texture_2d_shadow_scalar)


# ---- array helpers for tests and tools (one lookup per row) ----


@njit(cache=True)
def handle_target(h):
    """The texture target a handle was made for."""
    return h.target


@njit(cache=True)
def sample_many(h, coords, out):
    """out[n] = texture_2d/3d/cube/2d_array(h, *coords[n]) by the handle's target: coords (N, 2) or (N, 3)."""
    target = h.target
    for n in range(coords.shape[0]):
        if target == TEXTURE_2D:
            texel = texture_2d(h, coords[n, 0], coords[n, 1])
        elif target == TEXTURE_2D_ARRAY:
            texel = texture_2d_array(h, coords[n, 0], coords[n, 1], coords[n, 2])
        elif target == TEXTURE_3D:
            texel = texture_3d(h, coords[n, 0], coords[n, 1], coords[n, 2])
        else:
            texel = texture_cube(h, coords[n, 0], coords[n, 1], coords[n, 2])
        out[n, 0], out[n, 1], out[n, 2], out[n, 3] = texel


@njit(cache=True)
def fetch_many(h, indices, out):
    """out[n] = texel_fetch_2d/3d/2d_array(h, *indices[n]): indices (N, 2) for 2D, (N, 3) for 3D
    and 2D arrays."""
    target = h.target
    for n in range(indices.shape[0]):
        if target == TEXTURE_2D:
            texel = texel_fetch_2d(h, indices[n, 0], indices[n, 1])
        elif target == TEXTURE_2D_ARRAY:
            texel = texel_fetch_2d_array(h, indices[n, 0], indices[n, 1], indices[n, 2])
        else:
            texel = texel_fetch_3d(h, indices[n, 0], indices[n, 1], indices[n, 2])
        out[n, 0], out[n, 1], out[n, 2], out[n, 3] = texel


@njit(cache=True)
def sample_shadow_many(h, coords, out):
    """out[n] = texture_2d_shadow(h, *coords[n]): coords (N, 3) (s, t, ref), out (N,)."""
    for n in range(coords.shape[0]):
        out[n] = texture_2d_shadow(h, coords[n, 0], coords[n, 1], coords[n, 2])
