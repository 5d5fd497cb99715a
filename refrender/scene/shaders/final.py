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

The whole body is one function, ``final_terms``: it returns every named intermediate (the
direction, the G-buffer reads, N.L, ambient, diffuse, the caustics' k, the fog factor, the
colour after each term) as a ``FinalTerms`` record. The shader ``final_fragment`` keeps only
its colour (numba inlines final_terms into it before compiling, glsl_body, so the values it
does not use are dead code and the machine code is the shader's own); the pixel history (refrender/scene/history/final.py) calls the same compiled
function for one fragment and prints its fields, with the rules of ``RULES`` below: what it
shows is the shader's own arithmetic, not a re-computation.
"""

from __future__ import annotations

from collections import namedtuple

# The raster modules it uses, not the package: its compiled code is cached under a digest of
# what it imports (refrender/jitcache.py), and the package imports every stage.
from refrender.raster.interface import Interface, Var
from refrender.raster.sampling import texture_3d, texture_cube
from refrender.scene.shaders.common import fog_factor, fog_mix
from refrender.scene.shaders.glsl import (F0, F05, F1, F2, any_, dot3, glsl_body, glsl_function, glsl_inline, length3,
                                         mix, normalize3, not_, select, smoothstep, vec3_at)

INTERFACE = Interface(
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
# The rule of each step the pixel history shows (refrender/scene/history/final.py), in the
# order the shader takes them: the G-buffer read, then on the open sea "sea" and "surface"
# (or "surface_unseen"), on an object "albedo", "ambient", "diffuse", "caustics", "fog".
# "ambient" and "diffuse" are the two halves of the stage "lit"; "sea" is no stage.
RULES = {
    "gbuffer": "docs/scene.md, Final pass; the G-buffer is read with texture(samplerCube, dir) "
               "(NEAREST, so the texel above)",
    "sea": "p.w == 0: no object in this direction, c = seaColor",
    "surface_unseen": "dir.y > surfaceLimit is false: the surface is not seen",
    "surface": "dist = waterLevel / dir.y; q = dir.xz * dist; shimmer = texture(caustics, (q.x * surfaceStretch "
               "+ T, q.y * surfaceStretch, T * 0.5)).a; c = mix(c, surfaceColor, shimmer * smoothstep(surfaceLimit, "
               "1, dir.y))",
    "albedo": "c = albedo (gColor.rgb)",
    "ambient": "c = albedo * ambient (eq. 17)",
    "diffuse": "N = normalize(encoded * 2 - 1); where N.L > 0: c += albedo * lightColor * N.L (eq. 18-20, "
               "no specular)",
    "caustics": "where N.L > 0: c += albedo * lightColor * k, k = causticStrength * (texture(caustics, "
                "P*stretch + (T,0,0)).a |N.x| + (0,T,0) .a |N.y| + (0,0,T) .a |N.z|)",
    "fog": "f = clamp(length(P) / fogDistance, 0, 1); c = mix(c, seaColor, f)",
}

# The steps the pixel history shows (refrender/scene/history/final.py formats them, knowing no
# term), in the order the shader takes them: (term, its rule in RULES, when, values, colour).
# when: the FinalTerms masks that must hold for the step to be shown ("!" for false); values:
# the step's named inputs and intermediates, "label=source" (or "source" alone, its own label),
# a source being a FinalTerms field, a field's component "dir[1]", a uniform "u.<name>", or
# "field?mask" (the field where the mask holds, zeros where it does not); colour: the
# FinalTerms field of the colour after the step, "albedo[:3]" its rgb. A new term is a row.
HISTORY = (
    ("sea", "sea", "is_sea", "seaColor=sea_color", "sea_color"),
    ("surface", "surface_unseen", "is_sea !surface", "dir.y=dir[1] surfaceLimit=u.surfaceLimit", "after_surface"),
    ("surface", "surface", "is_sea surface", "dist=surface_dist q=surface_q shimmer smoothstep=surface_fade "
     "k=surface_k surfaceColor=surface_color", "after_surface"),
    ("albedo", "albedo", "!is_sea", "", "albedo[:3]"),
    ("ambient", "ambient", "!is_sea", "ambient=u.ambient", "ambient"),
    ("diffuse", "diffuse", "!is_sea", "N=normal L=light_dir N.L=ndl lit lightColor=light_color diffuse=diffuse?lit",
     "after_light"),
    ("caustics", "caustics", "!is_sea lit", "sample=caustic_sample causticStrength=u.causticStrength k=caustic_k "
     "contribution=caustic_contribution T=u.time stretch=u.stretch", "after_caustics"),
    ("caustics", "caustics", "!is_sea !lit", "lit", "after_caustics"),
    ("fog", "fog", "!is_sea", "distance fogDistance=u.fogDistance factor=fog_factor seaColor=sea_color", "after_fog"),
)

# What final_terms returns: every named value of the shader, for one fragment or eight lanes.
# Vectors are tuples; a part the fragment skips (the surface on an object, the caustics where
# N.L <= 0, a term switched off) leaves its values 0 (and its masks false), the colours
# after it equal to the colour before.
FinalTerms = namedtuple("FinalTerms", (
    "dir",                      # the view direction (ComputeVector)
    "sea_color",                # the seaColor uniform
    "albedo", "encoded", "position",  # texture(gColor | gNormal | gPosition, dir), RGBA
    "is_sea",                   # position.w == 0: no object in this direction
    # the open sea: the water surface
    "surface",                  # is_sea and dir.y > surfaceLimit: the surface is seen
    "surface_dist", "surface_q", "shimmer", "surface_fade", "surface_k", "surface_color",
    "after_surface",            # c on the sea: seaColor, mixed toward surfaceColor by surface_k
    # an object
    "normal", "light_dir", "light_color", "ndl", "lit",   # N, L, lightColor, N.L, N.L > 0
    "ambient", "diffuse",       # albedo * ambient, albedo * lightColor * N.L (before `lit` picks it)
    "after_light",              # c after the LIGHT term (albedo where it is off)
    "caustic_sample", "caustic_k", "caustic_contribution", "after_caustics",
    "distance", "fog_factor", "after_fog",  # length(P), clamp(distance / fogDistance, 0, 1)
    "color",                    # fragColor.rgb
))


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


@glsl_inline
def lit_add(lit, c, albedo, light, s):
    """One channel of light the albedo reflects where N.L > 0 (diffuse, caustics):
    (c + albedo * lightColor * s where lit, else c; albedo * lightColor * s)."""
    x = albedo * light * s
    return select(lit, c + x, c), x


@glsl_function
def final_vertex(attribs, vertex_id, instance_id, uniforms, textures, out):
    """gl_Position = vec4(position, 0.0, 1.0): the full-screen quad."""
    out[0], out[1], out[2], out[3] = attribs[vertex_id, 0], attribs[vertex_id, 1], F0, F1


@glsl_body
def final_terms(u, g_color, g_normal, g_position, caustics, fx, fy):
    """The final pass at window point (fx, fy) (gl_FragCoord.xy), every named intermediate
    as a FinalTerms. One fragment, or eight in lanes: every choice on a value is a select (the
    sea or an object, N.L > 0, the surface's limit), and a whole part is skipped when no lane
    needs it (any_), so one fragment computes exactly the branch it takes. The operations keep
    the order the shader body always had (each channel's product beside its sum: lit_add; the
    uniforms read where they are used): the kernel compiles to the same machine code as before."""
    terms = int(u[U_TERMS])
    dx, dy, dz = compute_vector(u, fx, fy)
    sea_r, sea_g, sea_b = vec3_at(u, U_SEA)
    cr, cg, cb, ca = texture_cube(g_color, dx, dy, dz)
    nr, ng, nb, na = texture_cube(g_normal, dx, dy, dz)
    px, py, pz, pw = texture_cube(g_position, dx, dy, dz)
    is_sea = pw == F0
    # The value of a part this fragment skips: 0 (false), shaped as one fragment or eight lanes.
    zero, no = select(is_sea, F0, F0), is_sea & not_(is_sea)
    # No object: the open sea, and above it the water surface.
    r, g, b = select(is_sea, sea_r, F0), select(is_sea, sea_g, F0), select(is_sea, sea_b, F0)
    surface = is_sea & (dy > u[U_SURFACE_LIMIT])
    sr = sg = sb = zero
    dist = qx = qz = shimmer = fade = ks = zero
    if terms & SURFACE and any_(surface):
        dist = u[U_WATER] / dy
        qx, qz = dx * dist, dz * dist
        st, t = u[U_SURFACE_STRETCH], u[U_TIME]
        shimmer = texture_3d(caustics, qx * st + t, qz * st, t * F05)[3]
        fade = smoothstep(u[U_SURFACE_LIMIT], F1, dy)
        ks = shimmer * fade
        sr, sg, sb = vec3_at(u, U_SURFACE_COLOR)
        r, g, b = (select(surface, mix(r, sr, ks), r), select(surface, mix(g, sg, ks), g),
                   select(surface, mix(b, sb, ks), b))
    after_surface = (r, g, b)
    kr = kg = kb = lx = ly = lz = zero
    n = (zero, zero, zero)
    ndl, lit = zero, no
    ambient = diffuse = light = caustic = fogged = contribution = (zero, zero, zero)
    sample = k = distance = f = zero
    if any_(not_(is_sea)):
        n = normalize3((nr * F2 - F1, ng * F2 - F1, nb * F2 - F1))
        kr, kg, kb = vec3_at(u, U_LIGHT_COLOR)
        lx, ly, lz = vec3_at(u, U_LIGHT_DIR)
        ndl = dot3(n, (lx, ly, lz))
        lit = ndl > F0
        if terms & LIGHT:
            # Phong without the specular term (eq. 17-20): ambient + diffuse where N.L > 0.
            amb = u[U_AMBIENT]
            ar, ag, ab = cr * amb, cg * amb, cb * amb
            or_, dr = lit_add(lit, ar, cr, kr, ndl)
            og, dg = lit_add(lit, ag, cg, kg, ndl)
            ob, db = lit_add(lit, ab, cb, kb, ndl)
            ambient, diffuse = (ar, ag, ab), (dr, dg, db)
        else:
            or_, og, ob = cr, cg, cb
        light = (or_, og, ob)
        if terms & CAUSTICS and any_(lit):
            # Caustics are focused sunlight: light the albedo reflects, on faces that see the sun.
            sample = caustics_triplanar(caustics, px, py, pz, n[0], n[1], n[2], u[U_STRETCH], u[U_TIME])
            k = sample * u[U_CAUSTICS]
            or_, xr = lit_add(lit, or_, cr, kr, k)
            og, xg = lit_add(lit, og, cg, kg, k)
            ob, xb = lit_add(lit, ob, cb, kb, k)
            contribution = (xr, xg, xb)
        caustic = (or_, og, ob)
        if terms & FOG:
            distance = length3((px, py, pz))
            f = fog_factor(distance, u[U_FOG])
            or_, og, ob = fog_mix(or_, og, ob, f, sea_r, sea_g, sea_b)
        fogged = (or_, og, ob)
        r, g, b = select(is_sea, r, or_), select(is_sea, g, og), select(is_sea, b, ob)
    return FinalTerms(dir=(dx, dy, dz), sea_color=(sea_r, sea_g, sea_b), albedo=(cr, cg, cb, ca),
                      encoded=(nr, ng, nb, na), position=(px, py, pz, pw), is_sea=is_sea,
                      surface=surface, surface_dist=dist, surface_q=(qx, qz), shimmer=shimmer, surface_fade=fade,
                      surface_k=ks, surface_color=(sr, sg, sb), after_surface=after_surface,
                      normal=n, light_dir=(lx, ly, lz), light_color=(kr, kg, kb), ndl=ndl, lit=lit,
                      ambient=ambient, diffuse=diffuse, after_light=light, caustic_sample=sample, caustic_k=k,
                      caustic_contribution=contribution, after_caustics=caustic, distance=distance,
                      fog_factor=f, after_fog=fogged, color=(r, g, b))


@glsl_function
def final_fragment(frag_coord, inputs, front_facing, u, textures, out):
    """fragColor = vec4(c, 1), c from final_terms (its other values are dropped here)."""
    c = final_terms(u, textures[T_COLOR], textures[T_NORMAL], textures[T_POSITION], textures[T_CAUSTICS],
                    frag_coord[0], frag_coord[1]).color
    out[0, 0], out[0, 1], out[0, 2], out[0, 3] = c[0], c[1], c[2], F1
    return True
