"""The animated pass's shaders: seaweed, bubbles, sun rays and (off by default) fish and
marine snow, blended over the final image (docs/scene.md, "Animated pass"). GLSL twins: seaweed.*,
bubble.*, ray.*, fish.*, snow.*, occlusion.glsl and animated.glsl (with fog.glsl) in this folder.

The programs share one uniform block and one pair of samplers, and test
visibility against the static scene the same way: the cube-map G-buffer holds, per
direction from the viewer, the position of the nearest static surface; a fragment at
world position X is hidden when that surface is nearer than X (``occluded``). Since the
viewer sits at the cube map's centre this is exact up to the G-buffer's resolution, and
needs no depth buffer in the camera's view.

Each fragment body is one function returning its named intermediates (``textured_fogged_terms``
for seaweed and bubbles, ``ray_terms`` for the rays, with ``occlusion_terms`` inside both):
the fragment shader keeps its colour and discard (numba inlines the body into it before
compiling, glsl_body, so the rest is dead code), and the pixel history
(refrender/scene/history/animated.py) calls the same compiled functions for one fragment
and prints their fields.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np

from refrender.raster import constants as C
# The raster modules it uses, not the package: its compiled code is cached under a digest of
# what it imports (refrender/jitcache.py), and the package imports every stage.
from refrender.raster.interface import Interface, Var
from refrender.raster.sampling import texture_2d, texture_2d_array, texture_cube
from refrender.scene.shaders.common import fog_factor, fog_mix
from refrender.scene.shaders.glsl import (F0, F05, F1, any_, clamp, dot3, glsl_body, glsl_function, glsl_inline,
                                         length3, mat4_vec4, normalize4, not_, select)

UNIFORMS = (
    Var("vp", "mat4", comment="projection * view"),
    Var("view", "mat4", comment="world to eye"),
    Var("projection", "mat4"),
    Var("mv", "mat4", comment="the camera's orientation (eye to world)"),
    Var("seaColor", "vec3"),
    Var("fogDistance", "float", comment="swFogPos for seaweed, srFog for bubbles"),
    Var("sway", "vec2", comment="(dx, dz) of the seaweed's top vertices this frame"),
    Var("light", "vec4", comment="view * vec4(normalize(lightDir) * rayLength, 0): the light in eye space"),
    Var("pointScale", "float", comment="snowSize * projection[1][1] * size / 2: a flake's point size times w"),
    Var("generators", "vec3", count=None, comment="bubble generators, one per instance"),
)
SAMPLERS = (Var("objectTex", "sampler2D"), Var("gPosition", "samplerCube"))
OUTPUTS = (Var("fragColor", "vec4"),)

SEAWEED = Interface(
    attributes=[Var("position", "vec3"), Var("uv", "vec2"), Var("top", "float")],
    uniforms=UNIFORMS, samplers=SAMPLERS, outputs=OUTPUTS,
    vertex_out=[Var("vPosition", "vec3", comment="world position"), Var("vUV", "vec2")])
BUBBLE = Interface(
    attributes=[Var("offset", "vec3", comment="from the generator"), Var("radius", "float")],
    uniforms=UNIFORMS, samplers=SAMPLERS, outputs=OUTPUTS,
    vertex_out=[Var("vSize", "float"), Var("vCentre", "vec3", comment="world position of the centre")],
    geometry_out=[Var("gUV", "vec2"), Var("gCentre", "vec3", C.FLAT)], geometry_max_vertices=4)
RAY = Interface(
    attributes=[Var("position", "vec3"), Var("visibility", "float")],
    uniforms=UNIFORMS, samplers=SAMPLERS, outputs=OUTPUTS,
    vertex_out=[Var("vVisibility", "float")],
    geometry_out=[Var("gUV", "vec2", comment="s across the ray, t along it"), Var("gVisibility", "float"),
                  Var("gEye", "vec3", comment="eye-space corner / w, for the occlusion test")],
    geometry_max_vertices=4)
FISH = Interface(
    attributes=[Var("corner", "vec2", comment="of the billboard, in [-1, 1]^2"), Var("uv", "vec2")],
    instance_attributes=[Var("centre", "vec3", comment="the fish's position (per instance)"),
                         Var("velocity", "vec2", comment="its velocity x, z"), Var("pose", "float",
                                                                                  comment="its fin pose: the layer"),
                         Var("size", "float", comment="its length")],
    uniforms=UNIFORMS, samplers=(Var("objectTex", "sampler2DArray"), Var("gPosition", "samplerCube")),
    outputs=OUTPUTS,
    vertex_out=[Var("vUV", "vec2"), Var("vPose", "float", C.FLAT), Var("vCentre", "vec3", C.FLAT)])
SNOW = Interface(
    attributes=[Var("position", "vec3"), Var("size", "float", comment="the flake's size factor")],
    uniforms=UNIFORMS, samplers=SAMPLERS, outputs=OUTPUTS,
    vertex_out=[Var("gl_PointSize", "float"), Var("vCentre", "vec3", C.FLAT, comment="world position of the flake")],
    fragment_in=[Var("gl_PointCoord", "vec2")])

U = {v.name: SEAWEED.uniform(v.name) for v in UNIFORMS}
U_VP, U_V, U_P, U_MV = U["vp"], U["view"], U["projection"], U["mv"]
U_SEA, U_FOG, U_SWAY, U_LIGHT, U_GENERATORS = U["seaColor"], U["fogDistance"], U["sway"], U["light"], U["generators"]
U_POINT_SCALE = U["pointScale"]
T_OBJECT, T_POSITION = SEAWEED.unit("objectTex"), SEAWEED.unit("gPosition")


# The fragment inputs by name (the varyings' offsets).
V_SEAWEED_POSITION, V_SEAWEED_UV = SEAWEED.varying("vPosition"), SEAWEED.varying("vUV")
V_BUBBLE_UV, V_BUBBLE_CENTRE = BUBBLE.varying("gUV"), BUBBLE.varying("gCentre")
V_RAY_UV, V_RAY_VISIBILITY, V_RAY_EYE = RAY.varying("gUV"), RAY.varying("gVisibility"), RAY.varying("gEye")
V_SNOW_CENTRE, V_SNOW_POINT_COORD = SNOW.varying("vCentre"), SNOW.varying("gl_PointCoord")
V_FISH_UV, V_FISH_POSE, V_FISH_CENTRE = FISH.varying("vUV"), FISH.varying("vPose"), FISH.varying("vCentre")
I_FISH_CENTRE, I_FISH_VELOCITY = FISH.instance_attribute("centre"), FISH.instance_attribute("velocity")
I_FISH_POSE, I_FISH_SIZE = FISH.instance_attribute("pose"), FISH.instance_attribute("size")

# The named intermediates of the fragment bodies. A part a fragment skips (the G-buffer read
# of a transparent fragment, a ray's direction) leaves its values 0 and its masks false.
Occlusion = namedtuple("Occlusion", (
    "position",                 # p = texture(gPosition, X), RGBA
    "static_distance2",         # dot(p.xyz, p.xyz)
    "object_distance2",         # dot(X, X)
    "occluded",                 # p.w > 0 && dot(p.xyz, p.xyz) < dot(X, X)
))
TexturedTerms = namedtuple("TexturedTerms", (
    "texel",                    # texture(objectTex, st), RGBA
    "occlusion",                # an Occlusion (read only where the texel's alpha is not 0)
    "distance", "fog_factor",   # length(X), clamp(distance / fogDistance, 0, 1)
    "color",                    # fragColor: the texel's rgb fogged, its alpha
    "kept",                     # alpha != 0 and not occluded (false: discard)
))
RayTerms = namedtuple("RayTerms", (
    "texel",                    # texture(objectTex, gUV), RGBA
    "alpha",                    # texel.a * gVisibility
    "world_direction",          # (mv * vec4(gEye, 0)).xyz (computed where alpha is not 0)
    "occlusion",                # an Occlusion of world_direction
    "color",                    # fragColor
    "kept",                     # alpha != 0 and not occluded (false: discard)
))


@glsl_inline
def occlusion_terms(gpos, x, y, z):
    """occluded(X) and its parts, an Occlusion (p.w > 0: a static surface was drawn there)."""
    px, py, pz, pw = texture_cube(gpos, x, y, z)
    written = pw > F0           # first, in the order the shader always had: the same machine code
    d_static, d_object = dot3((px, py, pz), (px, py, pz)), dot3((x, y, z), (x, y, z))
    return Occlusion((px, py, pz, pw), d_static, d_object, written & (d_static < d_object))


@glsl_inline
def occluded(gpos, x, y, z):
    """True where the static scene in direction (x, y, z) is nearer than the point (x, y, z):
    p.w > 0 && dot(p.xyz, p.xyz) < dot(X, X)."""
    return occlusion_terms(gpos, x, y, z).occluded


@glsl_body
def _no_occlusion(zero, no):
    """The Occlusion of a fragment that skips the G-buffer read: 0, not occluded."""
    return Occlusion((zero, zero, zero, zero), zero, zero, no)


@glsl_body
def textured_fogged_terms(u, tex, gpos, s, t, x, y, z):
    """fragColor = texture(objectTex, st) fogged by the distance of X = (x, y, z); kept unless
    the texel's alpha is 0 or X is behind the static scene (animated.glsl): a TexturedTerms."""
    return fogged_terms(u, gpos, texture_2d(tex, s, t), x, y, z)


@glsl_body
def fish_terms(u, tex, gpos, s, t, layer, x, y, z):
    """textured_fogged_terms with the layer `layer` of a texture array: texture(objectTex,
    vec3(s, t, layer)) (fish.frag)."""
    return fogged_terms(u, gpos, texture_2d_array(tex, s, t, layer), x, y, z)


@glsl_body
def fogged_terms(u, gpos, texel, x, y, z):
    """The texel's rgb fogged by the distance of X = (x, y, z), its alpha; kept unless the alpha
    is 0 or X is behind the static scene (animated.glsl, texturedFogged after its lookup)."""
    r, g, b, a = texel
    kept = a != F0
    occ = _no_occlusion(select(kept, F0, F0), kept & not_(kept))
    if any_(kept):            # the G-buffer is read only where some fragment is not transparent
        occ = occlusion_terms(gpos, x, y, z)
        kept = kept & not_(occ.occluded)
    distance, fog_distance = length3((x, y, z)), u[U_FOG]
    sea_r, sea_g, sea_b = u[U_SEA], u[U_SEA + 1], u[U_SEA + 2]
    f = fog_factor(distance, fog_distance)
    fr, fg, fb = fog_mix(r, g, b, f, sea_r, sea_g, sea_b)
    return TexturedTerms((r, g, b, a), occ, distance, f, (fr, fg, fb, a), kept)


@glsl_inline
def _textured_fogged(u, textures, s, t, x, y, z, out):
    """textured_fogged_terms' colour into out; returns false to discard."""
    k = textured_fogged_terms(u, textures[T_OBJECT], textures[T_POSITION], s, t, x, y, z)
    out[0, 0], out[0, 1], out[0, 2], out[0, 3] = k.color
    return k.kept


@glsl_body
def ray_terms(u, tex, gpos, inputs):
    """alpha = texture(objectTex, gUV).a * gVisibility; kept unless alpha is 0 or the ray's
    point (its eye-space corner gEye turned to world space) is behind the static scene: a
    RayTerms. inputs: the fragment's inputs (RAY's varyings)."""
    r, g, b, a0 = texture_2d(tex, inputs[V_RAY_UV], inputs[V_RAY_UV + 1])
    a = a0 * inputs[V_RAY_VISIBILITY]
    kept = a != F0
    zero = select(kept, F0, F0)
    x = y = z = zero
    occ = _no_occlusion(zero, kept & not_(kept))
    if any_(kept):
        # eye -> world direction with the camera's orientation (a rotation: lengths are kept)
        e = V_RAY_EYE
        x, y, z, w = mat4_vec4(u, U_MV, inputs[e], inputs[e + 1], inputs[e + 2], F0)
        occ = occlusion_terms(gpos, x, y, z)
        kept = kept & not_(occ.occluded)
    return RayTerms((r, g, b, a0), a, (x, y, z), occ, (r, g, b, a), kept)


# --- seaweed: crossed quads whose top vertices sway --------------------------------------

@glsl_function
def seaweed_vertex(attribs, vertex_id, instance_id, u, textures, out):
    """P = (position.x + top * sway.x, position.y, position.z + top * sway.y); gl_Position = vp * vec4(P, 1)."""
    a = attribs[vertex_id]
    x = a[0] + a[5] * u[U_SWAY]
    z = a[2] + a[5] * u[U_SWAY + 1]
    out[0], out[1], out[2], out[3] = mat4_vec4(u, U_VP, x, a[1], z, F1)
    out[4], out[5], out[6] = x, a[1], z
    out[7], out[8] = a[3], a[4]


@glsl_function
def seaweed_fragment(frag_coord, inputs, front_facing, u, textures, out):
    """inputs: vPosition (3), vUV (2)."""
    p, uv = V_SEAWEED_POSITION, V_SEAWEED_UV
    return _textured_fogged(u, textures, inputs[uv], inputs[uv + 1], inputs[p], inputs[p + 1], inputs[p + 2], out)


# --- bubbles: points, instanced per generator, expanded into billboards -------------------

@glsl_function
def bubble_vertex(attribs, vertex_id, instance_id, u, textures, out):
    """X = generators[gl_InstanceID] + offset; gl_Position = view * vec4(X, 1) (eye space,
    for the GS); vSize = radius; vCentre = X."""
    a = attribs[vertex_id]
    g = U_GENERATORS + 3 * instance_id
    x, y, z = u[g] + a[0], u[g + 1] + a[1], u[g + 2] + a[2]
    out[0], out[1], out[2], out[3] = mat4_vec4(u, U_V, x, y, z, F1)
    out[4] = a[3]
    out[5], out[6], out[7] = x, y, z


@glsl_function
def bubble_geometry(inp, u, textures, out, ends):
    """gl_Position = projection * (gl_in[0].gl_Position + vec4(+-vSize, +-vSize, 0, 0)), corners
    BL, BR, TL, TR (a strip of two counter-clockwise triangles); gUV from the corner; gCentre flat."""
    size = inp[4]
    k = 0
    for cy in (-F1, F1):
        for cx in (-F1, F1):
            out[k, 0], out[k, 1], out[k, 2], out[k, 3] = mat4_vec4(
                u, U_P, inp[0] + cx * size, inp[1] + cy * size, inp[2], inp[3])
            out[k, 4] = (cx + F1) * F05
            out[k, 5] = (cy + F1) * F05
            out[k, 6], out[k, 7], out[k, 8] = inp[5], inp[6], inp[7]
            ends[k] = False
            k += 1
    ends[3] = True
    return 4


@glsl_function
def bubble_fragment(frag_coord, inputs, front_facing, u, textures, out):
    """inputs: gUV (2), gCentre (3, flat): the discard test and the fog use the bubble's centre."""
    uv, c = V_BUBBLE_UV, V_BUBBLE_CENTRE
    return _textured_fogged(u, textures, inputs[uv], inputs[uv + 1], inputs[c], inputs[c + 1], inputs[c + 2], out)


# --- sun rays: points on the surface, expanded into quads pointing away from the sun ------

@glsl_function
def ray_vertex(attribs, vertex_id, instance_id, u, textures, out):
    """gl_Position = view * vec4(position, 1) (eye space, for the GS); vVisibility = visibility."""
    a = attribs[vertex_id]
    out[0], out[1], out[2], out[3] = mat4_vec4(u, U_V, a[0], a[1], a[2], F1)
    out[4] = a[3]


@glsl_function
def ray_geometry(inp, u, textures, out, ends):
    """d = P - light; k = vec2(-1, 1) * normalize(d).yx; emit projection * (d + vec4(+-k, 0, 0)),
    then projection * (P + vec4(+-k, 0, 0)): far end first, +k before -k."""
    px, py, pz, pw = inp[0], inp[1], inp[2], inp[3]
    l = U_LIGHT
    dx, dy, dz, dw = px - u[l], py - u[l + 1], pz - u[l + 2], pw - u[l + 3]
    n = normalize4((dx, dy, dz, dw))
    kx, ky = -n[1], n[0]
    k = 0
    for along in (0, 1):  # 0: the far end P - l, 1: the surface end P
        bx, by, bz, bw = (dx, dy, dz, dw) if along == 0 else (px, py, pz, pw)
        for side in (F1, -F1):
            ex, ey = bx + side * kx, by + side * ky
            out[k, 0], out[k, 1], out[k, 2], out[k, 3] = mat4_vec4(u, U_P, ex, ey, bz, bw)
            out[k, 4] = (F1 - side) * F05  # s across the ray
            out[k, 5] = F0 if along == 0 else F1  # t along it
            out[k, 6] = inp[4]  # visibility
            out[k, 7], out[k, 8], out[k, 9] = ex / bw, ey / bw, bz / bw
            ends[k] = False
            k += 1
    ends[3] = True
    return 4


@glsl_function
def ray_fragment(frag_coord, inputs, front_facing, u, textures, out):
    """alpha = texture(objectTex, gUV).a * gVisibility; discard where 0 or behind the static scene."""
    k = ray_terms(u, textures[T_OBJECT], textures[T_POSITION], inputs)
    out[0, 0], out[0, 1], out[0, 2], out[0, 3] = k.color
    return k.kept


# --- marine snow: points whose size the vertex shader writes, textured by gl_PointCoord ---

F16 = np.float32(16.0)   # the largest flake, pixels (below every GL's point size limit: llvmpipe 255)


@glsl_function
def snow_vertex(attribs, vertex_id, instance_id, u, textures, out):
    """gl_Position = vp * vec4(position, 1); gl_PointSize = clamp(pointScale * size / gl_Position.w,
    1, 16) (GL 4.3 §14.4, PROGRAM_POINT_SIZE: the flake's diameter seen at its distance); vCentre = position."""
    a = attribs[vertex_id]
    out[0], out[1], out[2], out[3] = mat4_vec4(u, U_VP, a[0], a[1], a[2], F1)
    out[4] = clamp(u[U_POINT_SCALE] * a[3] / out[3], F1, F16)
    out[5], out[6], out[7] = a[0], a[1], a[2]


@glsl_function
def snow_fragment(frag_coord, inputs, front_facing, u, textures, out):
    """inputs: gl_PointSize (unused), vCentre (3, flat), gl_PointCoord (2): the flake texture (snow) at
    gl_PointCoord, fogged by the flake's distance; discard where transparent or behind the static scene."""
    c, pc = V_SNOW_CENTRE, V_SNOW_POINT_COORD
    return _textured_fogged(u, textures, inputs[pc], inputs[pc + 1], inputs[c], inputs[c + 1], inputs[c + 2], out)


# --- fish: instanced billboards (glVertexAttribDivisor 1), fins from a texture array's layer --

F025 = np.float32(0.25)


@glsl_function
def fish_vertex(attribs, instance_in, vertex_id, instance_id, u, textures, out):
    """p = view * vec4(centre, 1); gl_Position = projection * vec4(p.x + corner.x * 0.5 * size,
    p.y + corner.y * 0.25 * size, p.z, p.w) (a billboard facing the camera, twice as long as
    high); the texture's s mirrored (1 - s) where the fish swims to the camera's left
    (velocity.x * mv[0][0] + velocity.y * mv[0][2] < 0, mv[0] the camera's right); vPose = pose
    and vCentre = centre, flat."""
    a = attribs[vertex_id]
    c, v = I_FISH_CENTRE, I_FISH_VELOCITY
    size = instance_in[I_FISH_SIZE]
    px, py, pz, pw = mat4_vec4(u, U_V, instance_in[c], instance_in[c + 1], instance_in[c + 2], F1)
    out[0], out[1], out[2], out[3] = mat4_vec4(u, U_P, px + a[0] * F05 * size, py + a[1] * F025 * size, pz, pw)
    left = instance_in[v] * u[U_MV] + instance_in[v + 1] * u[U_MV + 2] < F0
    out[4] = select(left, F1 - a[2], a[2])
    out[5] = a[3]
    out[6] = instance_in[I_FISH_POSE]
    out[7], out[8], out[9] = instance_in[c], instance_in[c + 1], instance_in[c + 2]


@glsl_function
def fish_fragment(frag_coord, inputs, front_facing, u, textures, out):
    """inputs: vUV (2), vPose (flat), vCentre (3, flat): texture(objectTex, vec3(vUV, vPose)) fogged
    by the fish's distance; discard where transparent or behind the static scene."""
    uv, c = V_FISH_UV, V_FISH_CENTRE
    k = fish_terms(u, textures[T_OBJECT], textures[T_POSITION], inputs[uv], inputs[uv + 1], inputs[V_FISH_POSE],
                   inputs[c], inputs[c + 1], inputs[c + 2])
    out[0, 0], out[0, 1], out[0, 2], out[0, 3] = k.color
    return k.kept
