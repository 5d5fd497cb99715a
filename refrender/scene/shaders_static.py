"""The static pass's shaders: sea, sand and rocks into the cube-map G-buffer (SCENE.md section 4).

Outputs (layout locations): 0 albedo (RGBA8), 1 normal encoded as n * 0.5 + 0.5
(RGBA8, alpha 1 on objects), 2 world position (RGBA32F, w = 1 on objects,
w = 0 on the sea cube). The final pass tells sea from objects by that w.

Uniforms (float32 array): U_VP = projection * face view (mat4), U_SEA = sea colour.
Textures: (sand, green, rock, rock_offsets).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from refrender.raster.sampling import texel_fetch_2d, texture_2d
from refrender.scene.glsl import F05, F0, F1, mat4_vec4, mix

U_VP = 0
U_SEA = 16
N_UNIFORMS = 19

T_SAND, T_GREEN, T_ROCK, T_ROCK_OFFSETS = 0, 1, 2, 3

# Varyings: world position (3), normal (3), uv (2)
N_VARYINGS = 8


@njit(cache=True)
def _emit(u, out, px, py, pz, nx, ny, nz, s, t):
    """gl_Position = vp * vec4(P, 1); vPos = P; vNormal = N; vUV = uv."""
    out[0], out[1], out[2], out[3] = mat4_vec4(u, U_VP, px, py, pz, F1)
    out[4], out[5], out[6] = px, py, pz
    out[7], out[8], out[9] = nx, ny, nz
    out[10], out[11] = s, t


@njit(cache=True)
def terrain_vertex(attribs, vertex_id, instance_id, uniforms, textures, out):
    """Sand and sea: in vec3 position; in vec3 normal; in vec2 uv (world space already)."""
    a = attribs[vertex_id]
    _emit(uniforms, out, a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7])


@njit(cache=True)
def rock_vertex(attribs, vertex_id, instance_id, uniforms, textures, out):
    """One rock instance: offset = texelFetch(rockOffsets, ivec2(gl_InstanceID, 0), 0);
    P = position * offset.w + offset.xyz (w is the instance's uniform scale)."""
    a = attribs[vertex_id]
    ox, oy, oz, scale = texel_fetch_2d(textures[T_ROCK_OFFSETS], instance_id, 0)
    _emit(uniforms, out, a[0] * scale + ox, a[1] * scale + oy, a[2] * scale + oz,
          a[3], a[4], a[5], a[6], a[7])


@njit(cache=True)
def _write_gbuffer(out, r, g, b, inputs, w):
    out[0, 0], out[0, 1], out[0, 2], out[0, 3] = r, g, b, F1
    out[1, 0] = inputs[3] * F05 + F05
    out[1, 1] = inputs[4] * F05 + F05
    out[1, 2] = inputs[5] * F05 + F05
    out[1, 3] = w
    out[2, 0], out[2, 1], out[2, 2], out[2, 3] = inputs[0], inputs[1], inputs[2], w


@njit(cache=True)
def sea_fragment(frag_coord, inputs, front_facing, uniforms, textures, out):
    """The sea cube: fragColor = seaColor; position w = 0 marks 'no object here'."""
    _write_gbuffer(out, uniforms[U_SEA], uniforms[U_SEA + 1], uniforms[U_SEA + 2], inputs, F0)
    return True


@njit(cache=True)
def sand_fragment(frag_coord, inputs, front_facing, uniforms, textures, out):
    """fragColor = mix(texture(sand, uv), vec4(texture(green, uv).rgb, 1), texture(green, uv).a)."""
    s, t = inputs[6], inputs[7]
    sr, sg, sb, sa = texture_2d(textures[T_SAND], s, t)
    gr, gg, gb, ga = texture_2d(textures[T_GREEN], s, t)
    _write_gbuffer(out, mix(sr, gr, ga), mix(sg, gg, ga), mix(sb, gb, ga), inputs, F1)
    return True


@njit(cache=True)
def rock_fragment(frag_coord, inputs, front_facing, uniforms, textures, out):
    """fragColor = texture(rock, uv): the three layers are mixed when the texture is built."""
    r, g, b, a = texture_2d(textures[T_ROCK], inputs[6], inputs[7])
    _write_gbuffer(out, r, g, b, inputs, F1)
    return True


def sea_cube(half: float = 1000.0):
    """The sea: a cube around the viewer (36 vertices, faces toward the inside), layout as the sand's."""
    h = np.float32(half)
    corners = np.array([[x, y, z] for x in (-h, h) for y in (-h, h) for z in (-h, h)], np.float32)
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    tris = []
    for a, b, c, d in quads:
        tris += [a, b, c, a, c, d]
    v = np.zeros((len(tris), 8), np.float32)
    v[:, 0:3] = corners[tris]
    return v
