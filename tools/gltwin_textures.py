"""The texture side of the OpenGL twin: sample a texture through Mesa llvmpipe at given coordinates.

    values = gl_sample(twin, gl.TEXTURE_2D, storage, params, coords)   # (N, 4) float32
    values = gl_fetch(twin, gl.TEXTURE_3D, storage, params, indices)   # texelFetch
    values = gl_sample_shadow(twin, storage, params, coords)           # sampler2DShadow, (N,)

The same numbers refrender's `gl.sample` / `gl.fetch` take, so a test compares the two.
How: the N coordinates go, as exact float32, into an RGBA32F coordinate texture of
W x H texels (W = 64); a full-screen quad is drawn into an RGBA32F framebuffer of that
size whose fragment shader reads its coordinate with texelFetch(coords, ivec2(gl_FragCoord.xy))
and writes texture(tex, coordinate) (GL 4.3 §11.1.3.5) or texelFetch(tex, ...) (§11.1.3.2)
unclamped; the read-back is the sampled value, bit for bit as llvmpipe's shader produced it.
Cube maps are non-seamless (the twin disables TEXTURE_CUBE_MAP_SEAMLESS, GL 4.3 core's default).
"""

import numpy as np

from refrender.raster import constants as C
from refrender.raster.state import State

GRID_WIDTH = 64

_SAMPLER = {C.TEXTURE_2D: ("sampler2D", "vec2", "xy", "ivec2"),
            C.TEXTURE_3D: ("sampler3D", "vec3", "xyz", "ivec3"),
            C.TEXTURE_CUBE_MAP: ("samplerCube", "vec3", "xyz", None),
            C.TEXTURE_2D_ARRAY: ("sampler2DArray", "vec3", "xyz", "ivec3"),
            "shadow": ("sampler2DShadow", "vec3", "xyz", None)}

_VERTEX = """#version 430
layout(location = 0) in vec4 position;
void main() { gl_Position = position; }
"""

_FRAGMENT = """#version 430
layout(binding = 0) uniform {sampler} tex;
layout(binding = 1) uniform sampler2D coords;
layout(location = 0) out vec4 frag;
void main() {{
    vec4 c = texelFetch(coords, ivec2(gl_FragCoord.xy), 0);
    frag = {lookup};
}}
"""

# A full-screen quad as a triangle strip, clip coordinates.
_QUAD = np.array([[-1, -1, 0, 1], [1, -1, 0, 1], [-1, 1, 0, 1], [1, 1, 0, 1]], dtype=np.float32)

_programs = {}


def _program(twin, target, fetch):
    sampler, vec, swizzle, ivec = _SAMPLER[target]
    lookup = f"texelFetch(tex, {ivec}(c.{swizzle}), 0)" if fetch else f"texture(tex, c.{swizzle})"
    if target == "shadow":                       # a float: written to every component
        lookup = f"vec4({lookup})"
    key = (id(twin), target, fetch)
    if key not in _programs:
        _programs[key] = twin.program(_VERTEX, _FRAGMENT.format(sampler=sampler, lookup=lookup))
    return _programs[key]


def _run(twin, target, storage, params, coords, fetch, internal_format=None, shadow=False):
    coords = np.asarray(coords, dtype=np.float32)
    n, k = coords.shape
    rows = -(-n // GRID_WIDTH)
    grid = np.zeros((1, rows, GRID_WIDTH, 4), dtype=np.float32)
    grid.reshape(-1, 4)[:n, :k] = coords
    coord_tex = twin.texture(C.TEXTURE_2D, grid, min_filter=C.NEAREST, mag_filter=C.NEAREST)
    tex = twin.texture(target, storage, internal_format=internal_format, **params)
    fb = twin.framebuffer(GRID_WIDTH, rows, colors=[C.RGBA32F], depth=None)
    fb.clear(color=(0.0, 0.0, 0.0, 0.0))
    twin.draw_arrays(fb, State(), _program(twin, "shadow" if shadow else target, fetch), C.TRIANGLE_STRIP, 0, 4,
                     attribs=_QUAD, textures=(tex, coord_tex))
    out = fb.read_color(0).reshape(-1, 4)[:n].copy()
    tex.tex.release()
    coord_tex.tex.release()
    return out


def gl_sample(twin, target, storage, params, coords, internal_format=None):
    """texture() of the texture made from `storage` with `params` (set_parameters keywords).

    coords: (N, 2) (s, t) for TEXTURE_2D, (N, 3) (s, t, r) for TEXTURE_3D, directions for
    TEXTURE_CUBE_MAP. internal_format: the texture's format (None: the first of its storage's
    layout, raster/formats.py; pass SRGB8_ALPHA8 for sRGB). Returns (N, 4) float32.
    """
    return _run(twin, target, storage, params, coords, fetch=False, internal_format=internal_format)


def gl_sample_shadow(twin, storage, params, coords, internal_format=None):
    """texture(sampler2DShadow, vec3(s, t, ref)) of the 2D depth texture made from `storage`
    (1, height, width, 1) with `params` (compare_mode, compare_func among them) at (N, 3)
    coordinates; (N,) float32."""
    return _run(twin, C.TEXTURE_2D, storage, params, coords, fetch=False, internal_format=internal_format,
                shadow=True)[:, 0].copy()


def gl_fetch(twin, target, storage, params, indices, internal_format=None):
    """texelFetch(tex, ivec, 0) at integer (N, 2) or (N, 3) indices; (N, 4) float32."""
    return _run(twin, target, storage, params, np.asarray(indices, dtype=np.float32), fetch=True,
                internal_format=internal_format)
