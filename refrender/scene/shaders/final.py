"""The final (lighting) pass: one full-screen quad over the cube-map G-buffer (docs/scene.md,
"Final pass"). GLSL twins: final.vert, final.frag (with fog.glsl) in this folder.

Per pixel, the original's ComputeVector gives the view direction; the G-buffer is looked
up in that direction and shaded:

    Ind = -1 + 2 * gl_FragCoord.xy / size
    dir = normalize(-mv[2].xyz + mv[0].xyz * Ind.x + mv[1].xyz * Ind.y)

- lighting (eq. 17-20): albedo * ambient, plus albedo * lightColor * N.L where N.L > 0
  (no specular: sand and rocks are not shiny);
- caustics: focused sunlight, albedo * lightColor * causticStrength * c where N.L > 0,
  with c the triplanar lookup of the 3D Voronoi texture scrolling with time T;
- the water surface: rays pointing up past surfaceLimit meet the plane y = waterLevel,
  where the caustics texture shimmers;
- fog: linear in the distance from the viewer up to fogDistance (srFog), toward seaColor.

The `terms` uniform switches the terms on and off, so each can be looked at (and tested)
alone.
"""

from __future__ import annotations

from refrender import raster as gl
from refrender.raster.interface import Var
from refrender.raster.sampling import texture_3d, texture_cube
from refrender.scene.shaders.common import fog
from refrender.scene.shaders.glsl import (F0, F05, F1, F2, any_, dot3, glsl_function, glsl_inline, length3, mix,
                                         normalize3, not_, select, smoothstep, vec3_at)

INTERFACE = gl.Interface(
    attributes=[Var("position", "vec2")],
    uniforms=[Var("mv", "mat4", comment="the camera's orientation (ModelView, camera to world)"),
              Var("size", "vec2", comment="Width, Height"),
              Var("lightDir", "vec3", comment="unit vector toward the sun"),
              Var("lightColor", "vec3"), Var("seaColor", "vec3"), Var("ambient", "float"),
              Var("stretch", "float", comment="world position to caustics texture space"),
              Var("time", "float", comment="T of the caustics scroll"),
              Var("fogDistance", "float", comment="srFog"),
              Var("waterLevel", "float", comment="wLvlHeight"),
              Var("surfaceLimit", "float", comment="dir.y above which the surface is seen"),
              Var("causticStrength", "float"),
              Var("surfaceColor", "vec3", comment="the brightest colour of the surface"),
              Var("surfaceStretch", "float", comment="surface position to caustics texture space"),
              Var("terms", "int", comment="LIGHT 1 | CAUSTICS 2 | SURFACE 4 | FOG 8")],
    samplers=[Var("gColor", "samplerCube"), Var("gNormal", "samplerCube"), Var("gPosition", "samplerCube"),
              Var("caustics", "sampler3D")],
    outputs=[Var("fragColor", "vec4")],
)
U = {v.name: INTERFACE.uniform(v.name) for v in INTERFACE.uniforms}
U_MV, U_SIZE, U_LIGHT_DIR, U_LIGHT_COLOR = U["mv"], U["size"], U["lightDir"], U["lightColor"]
U_SEA, U_AMBIENT, U_STRETCH, U_TIME, U_FOG = U["seaColor"], U["ambient"], U["stretch"], U["time"], U["fogDistance"]
U_WATER, U_SURFACE_LIMIT, U_CAUSTICS = U["waterLevel"], U["surfaceLimit"], U["causticStrength"]
U_SURFACE_COLOR, U_SURFACE_STRETCH, U_TERMS = U["surfaceColor"], U["surfaceStretch"], U["terms"]
T_COLOR, T_NORMAL, T_POSITION, T_CAUSTICS = (INTERFACE.unit(n) for n in ("gColor", "gNormal", "gPosition",
                                                                          "caustics"))

LIGHT, CAUSTICS, SURFACE, FOG = 1, 2, 4, 8
ALL_TERMS = LIGHT | CAUSTICS | SURFACE | FOG
# The final pass's terms shown one at a time (docs/scene.md "Final pass"), in the order they
# add up: (name, the `terms` bits, what the image shows). Each is a stage final/<name>
# (refrender/scene/stages.py: Scene.stages, the stage book, serve, the exchange layout, the
# golden cases); a new term is a row here and its branch in the shader and final.frag.
TERMS = (("albedo", 0, "the G-buffer's albedo, unlit"),
         ("lit", LIGHT, "ambient + diffuse (N.L)"),
         ("caustics", LIGHT | CAUSTICS, "lit, plus the caustics"),
         ("surface", SURFACE, "the water surface where the view looks up past surfaceLimit"),
         ("fog", LIGHT | FOG, "lit, fogged toward seaColor with distance"),
         ("all", ALL_TERMS, "every term: the final pass's output"))
TERM_SETS = {name: bits for name, bits, _ in TERMS}


@glsl_inline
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


@glsl_inline
def caustics_triplanar(caustics, px, py, pz, nx, ny, nz, stretch, t):
    """c = texture(caustics, P * stretch + vec3(T, 0, 0)).a * |N.x|
         + texture(caustics, P * stretch + vec3(0, T, 0)).a * |N.y|
         + texture(caustics, P * stretch + vec3(0, 0, T)).a * |N.z|."""
    sx, sy, sz = px * stretch, py * stretch, pz * stretch
    cx = texture_3d(caustics, sx + t, sy, sz)[3]
    cy = texture_3d(caustics, sx, sy + t, sz)[3]
    cz = texture_3d(caustics, sx, sy, sz + t)[3]
    return cx * abs(nx) + cy * abs(ny) + cz * abs(nz)


@glsl_function
def final_vertex(attribs, vertex_id, instance_id, uniforms, textures, out):
    """gl_Position = vec4(position, 0.0, 1.0): the full-screen quad."""
    out[0], out[1], out[2], out[3] = attribs[vertex_id, 0], attribs[vertex_id, 1], F0, F1


@glsl_function
def final_fragment(frag_coord, inputs, front_facing, u, textures, out):
    """One fragment, or eight in lanes: every choice on a value is a select (the sea or an
    object, N.L > 0, the surface's limit), and a whole part is skipped when no lane needs it
    (any_), so one fragment computes exactly the branch it takes."""
    terms = int(u[U_TERMS])
    dx, dy, dz = compute_vector(u, frag_coord[0], frag_coord[1])
    sea_r, sea_g, sea_b = vec3_at(u, U_SEA)
    cr, cg, cb, ca = texture_cube(textures[T_COLOR], dx, dy, dz)
    nr, ng, nb, na = texture_cube(textures[T_NORMAL], dx, dy, dz)
    px, py, pz, pw = texture_cube(textures[T_POSITION], dx, dy, dz)
    is_sea = pw == F0
    # No object: the open sea, and above it the water surface.
    r, g, b = select(is_sea, sea_r, F0), select(is_sea, sea_g, F0), select(is_sea, sea_b, F0)
    surface = is_sea & (dy > u[U_SURFACE_LIMIT])
    if terms & SURFACE and any_(surface):
        dist = u[U_WATER] / dy
        qx, qz = dx * dist, dz * dist
        st, t = u[U_SURFACE_STRETCH], u[U_TIME]
        c = texture_3d(textures[T_CAUSTICS], qx * st + t, qz * st, t * F05)[3]
        k = c * smoothstep(u[U_SURFACE_LIMIT], F1, dy)
        sr, sg, sb = vec3_at(u, U_SURFACE_COLOR)
        r, g, b = select(surface, mix(r, sr, k), r), select(surface, mix(g, sg, k), g), select(surface, mix(b, sb, k), b)
    if any_(not_(is_sea)):
        n = normalize3((nr * F2 - F1, ng * F2 - F1, nb * F2 - F1))
        kr, kg, kb = vec3_at(u, U_LIGHT_COLOR)
        ndl = dot3(n, vec3_at(u, U_LIGHT_DIR))
        lit = ndl > F0
        if terms & LIGHT:
            # Phong without the specular term (eq. 17-20): ambient + diffuse where N.L > 0.
            amb = u[U_AMBIENT]
            or_, og, ob = cr * amb, cg * amb, cb * amb
            or_ = select(lit, or_ + cr * kr * ndl, or_)
            og = select(lit, og + cg * kg * ndl, og)
            ob = select(lit, ob + cb * kb * ndl, ob)
        else:
            or_, og, ob = cr, cg, cb
        if terms & CAUSTICS and any_(lit):
            # Caustics are focused sunlight: light the albedo reflects, on faces that see the sun.
            k = caustics_triplanar(textures[T_CAUSTICS], px, py, pz, n[0], n[1], n[2],
                                   u[U_STRETCH], u[U_TIME]) * u[U_CAUSTICS]
            or_ = select(lit, or_ + cr * kr * k, or_)
            og = select(lit, og + cg * kg * k, og)
            ob = select(lit, ob + cb * kb * k, ob)
        if terms & FOG:
            or_, og, ob = fog(or_, og, ob, length3((px, py, pz)), u[U_FOG], sea_r, sea_g, sea_b)
        r, g, b = select(is_sea, r, or_), select(is_sea, g, og), select(is_sea, b, ob)
    out[0, 0], out[0, 1], out[0, 2], out[0, 3] = r, g, b, F1
    return True
