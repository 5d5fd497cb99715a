"""The final (lighting) pass: one full-screen quad over the cube-map G-buffer (SCENE.md section 4).

Per pixel, the original's ComputeVector gives the view direction; the G-buffer
is looked up in that direction and shaded:

    Ind = -1 + 2 * gl_FragCoord.xy / vec2(Width, Height)
    dir = normalize(-mv[2].xyz + mv[0].xyz * Ind.x + mv[1].xyz * Ind.y)

- lighting (eq. 17-20): ambient + diffuse for sand and rocks (no specular: they
  are not shiny); where N.L < 0 only the ambient term (docs/scene.md);
- caustics: triplanar lookups of the 3D Voronoi texture scrolling with time T;
- the water surface: rays pointing up past a limit meet the plane y = wLvlHeight,
  where the caustics texture shimmers;
- fog: linear in the distance from the viewer up to srFog, toward the sea colour.

U_FLAGS switches the terms on and off, so each can be looked at (and tested) alone.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from refrender.raster.sampling import texture_3d, texture_cube
from refrender.scene.glsl import F0, F1, F2, clamp, mix, normalize3, smoothstep, vec3_at

U_MV = 0  # mat4: the camera's orientation (ModelView of SCENE.md section 1)
U_SIZE = 16  # Width, Height
U_LIGHT_DIR = 18  # unit vector toward the sun
U_LIGHT_COLOR = 21
U_SEA = 24
U_AMBIENT = 27
U_STRETCH = 28
U_TIME = 29  # T of the caustics scroll
U_FOG = 30  # srFog
U_WATER = 31  # wLvlHeight
U_SURFACE_LIMIT = 32  # dir.y above which the water surface is seen
U_CAUSTICS = 33  # caustics brightness
U_SURFACE_COLOR = 34  # vec3: the brightest colour of the surface
U_FLAGS = 37
U_SURFACE_STRETCH = 38  # scale of surface-plane positions into caustics texture space
N_UNIFORMS = 39

LIGHT, CAUSTICS, SURFACE, FOG = 1, 2, 4, 8
ALL_TERMS = LIGHT | CAUSTICS | SURFACE | FOG

T_COLOR, T_NORMAL, T_POSITION, T_CAUSTICS = 0, 1, 2, 3


@njit(cache=True)
def compute_vector(u, fx, fy):
    """The original's ComputeVector: the view direction through window point (fx, fy)."""
    ix = -F1 + F2 * fx / u[U_SIZE]
    iy = -F1 + F2 * fy / u[U_SIZE + 1]
    m = U_MV
    return normalize3((
        -u[m + 8] + u[m + 0] * ix + u[m + 4] * iy,
        -u[m + 9] + u[m + 1] * ix + u[m + 5] * iy,
        -u[m + 10] + u[m + 2] * ix + u[m + 6] * iy,
    ))


@njit(cache=True)
def caustics_triplanar(caustics, px, py, pz, nx, ny, nz, stretch, t):
    """c = tex(P*stretch + (T,0,0)).a*|N.x| + tex(P*stretch + (0,T,0)).a*|N.y| + tex(P*stretch + (0,0,T)).a*|N.z|."""
    sx, sy, sz = px * stretch, py * stretch, pz * stretch
    cx = texture_3d(caustics, sx + t, sy, sz)[3]
    cy = texture_3d(caustics, sx, sy + t, sz)[3]
    cz = texture_3d(caustics, sx, sy, sz + t)[3]
    return cx * abs(nx) + cy * abs(ny) + cz * abs(nz)


@njit(cache=True)
def final_vertex(attribs, vertex_id, instance_id, uniforms, textures, out):
    """gl_Position = vec4(position.xy, 0, 1): the full-screen quad."""
    out[0], out[1], out[2], out[3] = attribs[vertex_id, 0], attribs[vertex_id, 1], F0, F1


@njit(cache=True)
def final_fragment(frag_coord, inputs, front_facing, u, textures, out):
    flags = int(u[U_FLAGS])
    dx, dy, dz = compute_vector(u, frag_coord[0], frag_coord[1])
    sea = vec3_at(u, U_SEA)
    cr, cg, cb, ca = texture_cube(textures[T_COLOR], dx, dy, dz)
    nr, ng, nb, na = texture_cube(textures[T_NORMAL], dx, dy, dz)
    px, py, pz, pw = texture_cube(textures[T_POSITION], dx, dy, dz)
    if pw == F0:
        # No object: the open sea, and above it the water surface.
        r, g, b = sea
        if flags & SURFACE and dy > u[U_SURFACE_LIMIT]:
            dist = u[U_WATER] / dy
            qx, qz = dx * dist, dz * dist
            st, t = u[U_SURFACE_STRETCH], u[U_TIME]
            c = texture_3d(textures[T_CAUSTICS], qx * st + t, qz * st, t * np.float32(0.5))[3]
            k = c * smoothstep(u[U_SURFACE_LIMIT], F1, dy)
            sr, sg, sb = vec3_at(u, U_SURFACE_COLOR)
            r, g, b = mix(r, sr, k), mix(g, sg, k), mix(b, sb, k)
    else:
        nx, ny, nz = normalize3((nr * F2 - F1, ng * F2 - F1, nb * F2 - F1))
        lx, ly, lz = vec3_at(u, U_LIGHT_DIR)
        kr, kg, kb = vec3_at(u, U_LIGHT_COLOR)
        if flags & LIGHT:
            # Phong without the specular term (eq. 17-20): ambient + diffuse where N.L > 0.
            ndl = nx * lx + ny * ly + nz * lz
            light = u[U_AMBIENT]
            r, g, b = cr * light, cg * light, cb * light
            if ndl > F0:
                r, g, b = r + cr * kr * ndl, g + cg * kg * ndl, b + cb * kb * ndl
        else:
            r, g, b = cr, cg, cb
        if flags & CAUSTICS:
            c = caustics_triplanar(textures[T_CAUSTICS], px, py, pz, nx, ny, nz, u[U_STRETCH], u[U_TIME])
            c = c * u[U_CAUSTICS]
            r, g, b = r + c * kr, g + c * kg, b + c * kb
        if flags & FOG:
            f = clamp(math.sqrt(px * px + py * py + pz * pz) / u[U_FOG], F0, F1)
            r, g, b = mix(r, sea[0], f), mix(g, sea[1], f), mix(b, sea[2], f)
    out[0, 0], out[0, 1], out[0, 2], out[0, 3] = r, g, b, F1
    return True


# Two triangles covering the viewport, CCW.
FULL_SCREEN_QUAD = np.array([[-1, -1], [1, -1], [1, 1], [-1, -1], [1, 1], [-1, 1]], np.float32)
