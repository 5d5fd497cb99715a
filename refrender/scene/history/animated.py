"""The animated pass at one pixel: every fragment of seaweed, bubbles and sun rays that
reached it, why it was discarded or how it was blended (GL 4.3 §17.3.8).

Each fragment's shader inputs are the ones the rasterizer interpolated (raster's trace
gives them), read by name through the program's Interface; nothing is re-computed: the
fragment bodies are compiled functions returning their named intermediates
(refrender.scene.shaders.animated: textured_fogged_terms, ray_terms), which the shaders
call for their colour and this module calls for one fragment, as history/final.py does.
"""

from __future__ import annotations

import numpy as np

from refrender import raster as gl
from refrender.raster.fragment_ops import blend_factor8, blend_unorm8, float_to_unorm8
from refrender.scene.frame import passes
from refrender.scene.frame.driver import Shot, uniform_values
from refrender.scene.history.static import triangle_vertices
from refrender.scene.shaders import animated as SA
from refrender.scene.shaders.glsl import F0

f32 = np.float32


def _floats(values) -> list[float]:
    return [float(f32(v)) for v in values]


def occlusion(occ) -> dict:
    """occluded(X) = p.w > 0 && dot(p.xyz, p.xyz) < dot(X, X), p = texture(gPosition, X): an
    SA.Occlusion as JSON."""
    return {"gbuffer_position": _floats(occ.position), "static_distance2": float(occ.static_distance2),
            "object_distance2": float(occ.object_distance2), "occluded": bool(occ.occluded)}


def shade(obj: str, interface: gl.Interface, inputs, u, tex, gpos) -> dict:
    """One animated fragment's shader steps; inputs = (z_w, 1/w, varyings...), the varyings
    named by the program's interface."""
    v = interface.fragment_inputs([f32(a) for a in inputs[2:]])
    if obj == "rays":
        (s, t), (vis,) = v["gUV"], v["gVisibility"]
        k = SA.ray_terms(u, tex, gpos, np.array(inputs[2:], np.float32))
        step = {"uv": _floats((s, t)), "texel": _floats(k.texel), "visibility": float(vis), "alpha": float(k.alpha)}
        if k.alpha == F0:
            return {**step, "kept": False, "reason": "alpha = texel.a * visibility is 0 (discard)"}
        occ = occlusion(k.occlusion)
        step.update(world_direction=_floats(k.world_direction), occlusion=occ, color=_floats(k.color))
        return {**step, "kept": bool(k.kept), "reason": _behind(occ)}
    if obj == "seaweed":
        (x, y, z), (s, t) = v["vPosition"], v["vUV"]
    else:                               # bubbles: gUV, then the flat centre
        (s, t), (x, y, z) = v["gUV"], v["gCentre"]
    k = SA.textured_fogged_terms(u, tex, gpos, s, t, x, y, z)
    step = {"uv": _floats((s, t)), "position": _floats((x, y, z)), "texel": _floats(k.texel)}
    if k.texel[3] == F0:
        return {**step, "kept": False, "reason": "the texel is transparent (alpha 0): discard"}
    occ = occlusion(k.occlusion)
    step.update(occlusion=occ, fog={"distance": float(k.distance), "fogDistance": float(u[SA.U_FOG]),
                                    "factor": float(k.fog_factor)}, color=_floats(k.color))
    return {**step, "kept": bool(k.kept), "reason": _behind(occ)}


def _behind(occ: dict) -> str | None:
    if not occ["occluded"]:
        return None
    return (f"behind the static scene: |G-buffer position|^2 = {occ['static_distance2']:.6g} < "
            f"|X|^2 = {occ['object_distance2']:.6g} (discard)")


def describe_primitive(scene, obj: str, row: dict, frame_state) -> dict:
    """Which object instance a fragment came from, in words and indices."""
    p, k = row["primitive"], row["instance"]
    if obj == "seaweed":
        verts = triangle_vertices(scene.assets.buffers["seaweed_indices"], p)
        return {"triangle": p, "vertices": verts, "bundle": verts[0] // 12, "quad": verts[0] % 12 // 4,
                "note": "triangle p of seaweed_indices, which lists the triangles far to near; "
                        "bundle = vertex // 12, quad = vertex % 12 // 4"}
    if obj == "bubbles":
        return {"generator": k, "particle": p, "offset": _floats(frame_state.bubbles[p, :3]),
                "radius": float(frame_state.bubbles[p, 3]),
                "note": "instance = generator (gl_InstanceID), primitive = particle of this frame"}
    return {"ray": p, "surface_point": _floats(frame_state.rays[p, :3]), "visibility": float(frame_state.rays[p, 3]),
            "note": "primitive = ray of this frame, in its far-to-near order"}


def blend_step(state: gl.State, src, dst: list[int]) -> dict:
    """§17.3.8, table 17.1/17.2 on the RGBA8 target: each channel RNE(src * 255), then
    s * f_s + d * f_d in 8-bit fixed point (fragment_ops.blend_unorm8, llvmpipe's rounding)."""
    s = [int(float_to_unorm8(f32(c))) for c in src]
    f_s = int(blend_factor8(state.blend_src, s[0], s[3], dst[0], dst[3]))
    f_d = int(blend_factor8(state.blend_dst, s[0], s[3], dst[0], dst[3]))
    after = [int(blend_unorm8(state.blend_equation, state.blend_src, state.blend_dst, np.int64(s[c]),
                              np.int64(s[3]), np.int64(dst[c]), np.int64(dst[3]))) for c in range(4)]
    name = gl.enum_name
    return {"rule": f"GL 4.3 §17.3.8: c = s * {name(state.blend_src, 'blend_factor')} + d * "
                    f"{name(state.blend_dst, 'blend_factor')} ({name(state.blend_equation, 'blend_equation')}), "
                    "in 8-bit fixed point", "source": s, "source_factor": f_s, "destination": list(dst),
            "destination_factor": f_d, "after": after}


def animated_step(scene, traced, frame: int, yaw: float, pitch: float, gbuffer, start: list[int]) -> tuple[list, list]:
    """(draws, colour): per animated draw, its fragments at the pixel; the colour after the last blend."""
    frame_state = scene.animation.at(frame)
    by_object = {d.object: d for d in passes.draws("animated")}
    gpos = gbuffer.handle("position")
    color, out = list(start), []
    for obj, rows in traced:
        draw = by_object[obj]
        values = uniform_values(scene, draw, Shot(frame, yaw, pitch), state=frame_state)
        interface = passes.SCENE_PROGRAMS[draw.program].interface
        u = interface.pack_uniforms(values)
        tex = scene.textures[draw.textures[0]].handle()
        fragments = []
        for row in rows:
            frag = {"primitive": row["primitive"], "instance": row["instance"],
                    "source": describe_primitive(scene, obj, row, frame_state), "result": row["result"],
                    "shader": shade(obj, interface, row["inputs"], u, tex, gpos)}
            frag["agrees"] = frag["shader"]["kept"] == (row["result"] == "written") and (
                not frag["shader"]["kept"] or frag["shader"]["color"] == list(row["color"]))
            if row["result"] == "written":
                frag["blend"] = blend_step(draw.state, row["color"], color)
                color = frag["blend"]["after"]
            fragments.append(frag)
        out.append({"object": obj, "fragments": fragments})
    return out, color
