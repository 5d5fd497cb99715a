"""The animated pass's shaders: seaweed, bubbles and sun rays, blended over the final image (SCENE.md section 5).

All three share one uniform array (layout below) and test visibility against
the static scene the same way: the cube-map G-buffer holds, per direction from
the viewer, the position of the nearest static surface; a fragment at world
position X is hidden when that surface is nearer than X (``occluded``). Since
the viewer sits at the cube map's centre this is exact up to the G-buffer's
resolution, and needs no depth buffer in the camera's view (docs/scene.md).

Textures: (the object's texture, the G-buffer's position cube map).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from refrender.raster.sampling import texture_2d, texture_cube
from refrender.scene.glsl import F0, F1, clamp, mat4_vec4, mix

U_VP = 0  # projection * view
U_V = 16  # view (world -> eye)
U_P = 32  # projection
U_MV = 48  # the camera's orientation (eye -> world)
U_SEA = 64
U_FOG = 67  # fog distance of the object kind drawn (swFogPos for seaweed, srFog else)
U_SWAY = 68  # (dx, dz) of the seaweed's top vertices this frame
U_LIGHT = 70  # vec4: the light in eye space, w = 0 (SCENE.md eq. for the rays' quads)
U_GENERATORS = 74  # bubble generators: 3 floats each
N_FIXED_UNIFORMS = 74

T_OBJECT, T_POSITION = 0, 1


@njit(cache=True)
def occluded(gpos, x, y, z):
    """True where the static scene in direction (x, y, z) is nearer than the point (x, y, z)."""
    px, py, pz, pw = texture_cube(gpos, x, y, z)
    return pw > F0 and px * px + py * py + pz * pz < x * x + y * y + z * z


@njit(cache=True)
def _fogged(u, r, g, b, x, y, z):
    f = clamp(math.sqrt(x * x + y * y + z * z) / u[U_FOG], F0, F1)
    return mix(r, u[U_SEA], f), mix(g, u[U_SEA + 1], f), mix(b, u[U_SEA + 2], f)


@njit(cache=True)
def _textured_fogged(u, textures, s, t, x, y, z, out):
    """fragColor = texture(object, st) fogged by the distance of (x, y, z); discard where the
    texel is transparent or the point is behind the static scene."""
    r, g, b, a = texture_2d(textures[T_OBJECT], s, t)
    if a == F0 or occluded(textures[T_POSITION], x, y, z):
        return False  # discard
    r, g, b = _fogged(u, r, g, b, x, y, z)
    out[0, 0], out[0, 1], out[0, 2], out[0, 3] = r, g, b, a
    return True


# --- seaweed: crossed quads whose top vertices sway --------------------------------------

@njit(cache=True)
def seaweed_vertex(attribs, vertex_id, instance_id, u, textures, out):
    """P = position + top * vec3(sway.x, 0, sway.y); gl_Position = vp * vec4(P, 1)."""
    a = attribs[vertex_id]
    x = a[0] + a[5] * u[U_SWAY]
    z = a[2] + a[5] * u[U_SWAY + 1]
    out[0], out[1], out[2], out[3] = mat4_vec4(u, U_VP, x, a[1], z, F1)
    out[4], out[5], out[6] = x, a[1], z
    out[7], out[8] = a[3], a[4]


@njit(cache=True)
def seaweed_fragment(frag_coord, inputs, front_facing, u, textures, out):
    """inputs: world position (3), uv (2)."""
    return _textured_fogged(u, textures, inputs[3], inputs[4], inputs[0], inputs[1], inputs[2], out)


# --- bubbles: points, instanced per generator, expanded into billboards -------------------

@njit(cache=True)
def bubble_vertex(attribs, vertex_id, instance_id, u, textures, out):
    """World = generator[gl_InstanceID] + offset; gl_Position = view * world (eye space, for the GS); Size = radius."""
    a = attribs[vertex_id]
    g = U_GENERATORS + 3 * instance_id
    x, y, z = u[g] + a[0], u[g + 1] + a[1], u[g + 2] + a[2]
    out[0], out[1], out[2], out[3] = mat4_vec4(u, U_V, x, y, z, F1)
    out[4] = a[3]
    out[5], out[6], out[7] = x, y, z


@njit(cache=True)
def bubble_geometry(inp, u, textures, out, ends):
    """layout(points) in; layout(triangle_strip, max_vertices = 4) out;
    gl_Position = m * (vec4(+-Size, +-Size, 0, 0) + gl_in[0].gl_Position), corners BL, BR, TL, TR."""
    size = inp[4]
    k = 0
    for cy in (-F1, F1):
        for cx in (-F1, F1):
            out[k, 0], out[k, 1], out[k, 2], out[k, 3] = mat4_vec4(
                u, U_P, inp[0] + cx * size, inp[1] + cy * size, inp[2], inp[3])
            out[k, 4] = (cx + F1) * np.float32(0.5)
            out[k, 5] = (cy + F1) * np.float32(0.5)
            out[k, 6], out[k, 7], out[k, 8] = inp[5], inp[6], inp[7]
            ends[k] = False
            k += 1
    ends[3] = True
    return 4


@njit(cache=True)
def bubble_fragment(frag_coord, inputs, front_facing, u, textures, out):
    """inputs: uv (2), world position of the bubble's centre (3, flat)."""
    return _textured_fogged(u, textures, inputs[0], inputs[1], inputs[2], inputs[3], inputs[4], out)


# --- sun rays: points on the surface, expanded into quads pointing away from the sun ------

@njit(cache=True)
def ray_vertex(attribs, vertex_id, instance_id, u, textures, out):
    """gl_Position = view * vec4(position, 1) (eye space, for the GS); visibility passes through."""
    a = attribs[vertex_id]
    out[0], out[1], out[2], out[3] = mat4_vec4(u, U_V, a[0], a[1], a[2], F1)
    out[4] = a[3]


@njit(cache=True)
def ray_geometry(inp, u, textures, out, ends):
    """k = vec2(-1, 1) * normalize(P - l).yx; emit m * (vec4(+-k, 0, 0) + P - l), then m * (vec4(+-k, 0, 0) + P)."""
    px, py, pz, pw = inp[0], inp[1], inp[2], inp[3]
    l = U_LIGHT
    dx, dy, dz, dw = px - u[l], py - u[l + 1], pz - u[l + 2], pw - u[l + 3]
    inv = F1 / math.sqrt(dx * dx + dy * dy + dz * dz + dw * dw)
    kx, ky = -dy * inv, dx * inv
    k = 0
    for along in (0, 1):  # 0: the far end P - l, 1: the surface end P
        bx, by, bz, bw = (dx, dy, dz, dw) if along == 0 else (px, py, pz, pw)
        for side in (F1, -F1):
            ex, ey = bx + side * kx, by + side * ky
            out[k, 0], out[k, 1], out[k, 2], out[k, 3] = mat4_vec4(u, U_P, ex, ey, bz, bw)
            out[k, 4] = (F1 - side) * np.float32(0.5)  # s across the ray
            out[k, 5] = np.float32(along)  # t along it
            out[k, 6] = inp[4]  # visibility
            # eye-space position of the corner / w, for the occlusion test
            out[k, 7], out[k, 8], out[k, 9] = ex / bw, ey / bw, bz / bw
            ends[k] = False
            k += 1
    ends[3] = True
    return 4


@njit(cache=True)
def ray_fragment(frag_coord, inputs, front_facing, u, textures, out):
    r, g, b, a = texture_2d(textures[T_OBJECT], inputs[0], inputs[1])
    a = a * inputs[2]
    if a == F0:
        return False
    # eye -> world direction with the camera's orientation (a rotation: lengths are kept)
    ex, ey, ez = inputs[3], inputs[4], inputs[5]
    x, y, z, w = mat4_vec4(u, U_MV, ex, ey, ez, F0)
    if occluded(textures[T_POSITION], x, y, z):
        return False
    out[0, 0], out[0, 1], out[0, 2], out[0, 3] = r, g, b, a
    return True

