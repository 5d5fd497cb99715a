"""The static pass's shaders: sea, sand and rocks into the cube-map G-buffer (docs/scene.md,
"Static pass"). GLSL twins: terrain.vert, rock.vert, sea.frag, sand.frag, rock.frag and
gbuffer.glsl in this folder.

Outputs (layout locations): 0 albedo (RGBA8), 1 normal encoded as n * 0.5 + 0.5 from the
interpolated normal as it is (not renormalised; RGBA8, alpha 1 on objects), 2 world
position (RGBA32F, w = 1 on objects, w = 0 on the sea cube). The final pass tells sea
from objects by that w. The three programs share one interface.
"""

from __future__ import annotations

from refrender.raster.sampling import texel_fetch_2d, texture_2d
# The raster modules it uses, not the package: its compiled code is cached under a digest of
# what it imports (refrender/jitcache.py), and the package imports every stage.
from refrender.raster.interface import Interface, Var
from refrender.scene.shaders.glsl import F0, F05, F1, glsl_function, glsl_inline, mat4_vec4, mix

INTERFACE = Interface(
    attributes=[Var("position", "vec3"), Var("normal", "vec3"), Var("uv", "vec2")],
    uniforms=[Var("vp", "mat4", comment="projection * the cube face's view"),
              Var("seaColor", "vec3")],
    samplers=[Var("sandTex", "sampler2D"), Var("greenTex", "sampler2D"), Var("rockTex", "sampler2D"),
              Var("rockOffsets", "sampler2D", comment="texel (gl_InstanceID, 0): xyz offset, w scale")],
    vertex_out=[Var("vPosition", "vec3", comment="world position"), Var("vNormal", "vec3"),
                Var("vUV", "vec2")],
    outputs=[Var("fragColor", "vec4"), Var("fragNormal", "vec4"), Var("fragPosition", "vec4")],
)
U_VP = INTERFACE.uniform("vp")
U_SEA = INTERFACE.uniform("seaColor")
T_SAND, T_GREEN, T_ROCK, T_ROCK_OFFSETS = (INTERFACE.unit(n) for n in
                                           ("sandTex", "greenTex", "rockTex", "rockOffsets"))
V_POS, V_NORMAL, V_UV = (INTERFACE.varying(n) for n in ("vPosition", "vNormal", "vUV"))


@glsl_inline
def _emit(u, out, px, py, pz, nx, ny, nz, s, t):
    """gl_Position = vp * vec4(P, 1.0); vPosition = P; vNormal = N; vUV = uv."""
    out[0], out[1], out[2], out[3] = mat4_vec4(u, U_VP, px, py, pz, F1)
    out[4 + V_POS], out[5 + V_POS], out[6 + V_POS] = px, py, pz
    out[4 + V_NORMAL], out[5 + V_NORMAL], out[6 + V_NORMAL] = nx, ny, nz
    out[4 + V_UV], out[5 + V_UV] = s, t


@glsl_function
def terrain_vertex(attribs, vertex_id, instance_id, uniforms, textures, out):
    """Sand and sea (terrain.vert): positions are world space already."""
    a = attribs[vertex_id]
    _emit(uniforms, out, a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7])


@glsl_function
def rock_vertex(attribs, vertex_id, instance_id, uniforms, textures, out):
    """One rock instance (rock.vert): offset = texelFetch(rockOffsets, ivec2(gl_InstanceID, 0), 0);
    P = position * offset.w + offset.xyz (w is the instance's uniform scale)."""
    a = attribs[vertex_id]
    ox, oy, oz, scale = texel_fetch_2d(textures[T_ROCK_OFFSETS], instance_id, 0)
    _emit(uniforms, out, a[0] * scale + ox, a[1] * scale + oy, a[2] * scale + oz,
          a[3], a[4], a[5], a[6], a[7])


@glsl_inline
def _write_gbuffer(out, r, g, b, inputs, w):
    """gbuffer.glsl: fragColor = vec4(albedo, 1); fragNormal = vec4(vNormal * 0.5 + 0.5, w);
    fragPosition = vec4(vPosition, w)."""
    out[0, 0], out[0, 1], out[0, 2], out[0, 3] = r, g, b, F1
    out[1, 0] = inputs[V_NORMAL] * F05 + F05
    out[1, 1] = inputs[V_NORMAL + 1] * F05 + F05
    out[1, 2] = inputs[V_NORMAL + 2] * F05 + F05
    out[1, 3] = w
    out[2, 0], out[2, 1], out[2, 2], out[2, 3] = inputs[V_POS], inputs[V_POS + 1], inputs[V_POS + 2], w


@glsl_function
def sea_fragment(frag_coord, inputs, front_facing, uniforms, textures, out):
    """The sea cube (sea.frag): albedo = seaColor; w = 0 marks 'no object here'."""
    _write_gbuffer(out, uniforms[U_SEA], uniforms[U_SEA + 1], uniforms[U_SEA + 2], inputs, F0)
    return True


@glsl_function
def sand_fragment(frag_coord, inputs, front_facing, uniforms, textures, out):
    """sand.frag: albedo = mix(texture(sandTex, vUV), vec4(texture(greenTex, vUV).rgb, 1.0),
    texture(greenTex, vUV).a)."""
    s, t = inputs[V_UV], inputs[V_UV + 1]
    sr, sg, sb, sa = texture_2d(textures[T_SAND], s, t)
    gr, gg, gb, ga = texture_2d(textures[T_GREEN], s, t)
    _write_gbuffer(out, mix(sr, gr, ga), mix(sg, gg, ga), mix(sb, gb, ga), inputs, F1)
    return True


@glsl_function
def rock_fragment(frag_coord, inputs, front_facing, uniforms, textures, out):
    """rock.frag: albedo = texture(rockTex, vUV) (the three layers are mixed when the texture is built)."""
    r, g, b, a = texture_2d(textures[T_ROCK], inputs[V_UV], inputs[V_UV + 1])
    _write_gbuffer(out, r, g, b, inputs, F1)
    return True
