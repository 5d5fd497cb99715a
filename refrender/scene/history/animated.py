"""The animated pass at one pixel: every fragment of seaweed, bubbles, sun rays, fish and
marine snow that reached it, why it was discarded or how it was blended (GL 4.3 §17.3.8); for a
point sprite (snow), also how its point became the square of fragments (``point_sprite``).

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
    elif obj == "fish":                 # uv, the layer (the fin pose) and the centre, flat
        (s, t), (layer,), (x, y, z) = v["vUV"], v["vPose"], v["vCentre"]
        k = SA.fish_terms(u, tex, gpos, s, t, layer, x, y, z)
        step = {"uv": _floats((s, t)), "layer": float(layer), "position": _floats((x, y, z)),
                "texel": _floats(k.texel)}
        return _textured_step(step, k, u)
    elif obj == "snow":                 # the flat centre, then gl_PointCoord after the varyings
        (x, y, z) = v["vCentre"]
        pc = interface.varying("gl_PointCoord")
        s, t = f32(inputs[2 + pc]), f32(inputs[3 + pc])
    else:                               # bubbles: gUV, then the flat centre
        (s, t), (x, y, z) = v["gUV"], v["gCentre"]
    k = SA.textured_fogged_terms(u, tex, gpos, s, t, x, y, z)
    step = {"uv": _floats((s, t)), "position": _floats((x, y, z)), "texel": _floats(k.texel)}
    return _textured_step(step, k, u)


def _textured_step(step: dict, k, u) -> dict:
    """A TexturedTerms fragment's steps after its texel: discard, occlusion, fog, colour."""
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


def point_sprite(frame_state, state: gl.State, u, p: int, size: int, pixel) -> dict:
    """How flake p became the square of fragments this pixel is one of (GL 4.3 §14.4, §14.4.1;
    llvmpipe's rules, docs/semantics.md "Points"): its vertex shader's gl_Position and
    gl_PointSize (the compiled snow_vertex, run again on its row), its window position, the
    side snapped to 1/256 pixel, the pixels covered, and gl_PointCoord's rule at this pixel."""
    from refrender.raster.clip import window_position
    from refrender.raster.draw import viewport_transform
    from refrender.raster.points import covered_range, snapped_size

    out = np.zeros(4 + SA.SNOW.n_vs_out, f32)
    SA.snow_vertex(np.ascontiguousarray(frame_state.snow, f32), p, 0, u, (), out)
    vp, _ = viewport_transform(state, size, size)      # the draw's, in the size x size window
    w = np.zeros(4, f32)
    window_position(out[:4], vp, True, w)
    point_size = f32(out[4 + SA.SNOW.vertex_output("gl_PointSize")])
    fw = int(snapped_size(point_size))
    (x0, x1), (y0, y1) = covered_range(w[0], fw), covered_range(w[1], fw)
    px, py = pixel
    return {"gl_Position": _floats(out[:4]), "gl_PointSize": float(point_size),
            "size_rule": "gl_PointSize = clamp(pointScale * size / gl_Position.w, 1, 16) (PROGRAM_POINT_SIZE)",
            "window": _floats(w[:2]), "side_256ths": fw,
            "covered": {"x": [int(x0), int(x1)], "y": [int(y0), int(y1)]},
            "square_rule": "side fw = max(256, round(256 min(size, 255))) in 1/256 pixel; pixels p with "
                           "X <= 256 p < X + fw, X = round(256 (x_w - 1/2)) - fw / 2 (each axis)",
            "point_coord_rule": "gl_PointCoord = (1/2 + (x + 1/2 - x_w) / size, 1/2 - (y + 1/2 - y_w) / size) "
                                "(UPPER_LEFT), size = fw / 256",
            "point_coord_formula": [0.5 + (px + 0.5 - float(w[0])) * 256.0 / fw,
                                    0.5 - (py + 0.5 - float(w[1])) * 256.0 / fw]}


def describe_primitive(scene, obj: str, row: dict, frame_state) -> dict:
    """Which object instance a fragment came from, in words and indices."""
    p, k = row["primitive"], row["instance"]
    if obj == "fish":
        f = frame_state.fish[k]
        return {"fish": k, "corner_triangle": p, "position": _floats(f[:3]), "velocity": _floats(f[3:5]),
                "fin_pose": float(f[5]), "note": "instance = fish of this frame, in its far-to-near order (its "
                                                 "per-instance attributes, divisor 1); primitive = triangle of "
                                                 "the billboard; the fin pose is the texture array's layer"}
    if obj == "snow":
        return {"flake": p, "position": _floats(frame_state.snow[p, :3]), "size_factor": float(frame_state.snow[p, 3]),
                "note": "primitive = flake of this frame, in its far-to-near order (POINTS, one fragment square each)"}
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


def animated_step(scene, traced, frame: int, yaw: float, pitch: float, gbuffer, start: list[int],
                  pixel=(0, 0)) -> tuple[list, list]:
    """(draws, colour): per animated draw, its fragments at the pixel (x, y), GL window
    coordinates; the colour after the last blend."""
    frame_state = scene.animation.at(frame)
    by_object = {d.object: d for d in passes.draws("animated")}
    gpos = gbuffer.handle("position")
    color, out = list(start), []
    for obj, rows in traced:
        draw = by_object[obj]
        values = uniform_values(scene, draw, Shot(frame, yaw, pitch, gbuffer.size), state=frame_state)
        interface = passes.SCENE_PROGRAMS[draw.program].interface
        u = interface.pack_uniforms(values)
        tex = scene.textures[draw.textures[0]].handle()
        fragments = []
        for row in rows:
            frag = {"primitive": row["primitive"], "instance": row["instance"],
                    "source": describe_primitive(scene, obj, row, frame_state), "result": row["result"],
                    "shader": shade(obj, interface, row["inputs"], u, tex, gpos)}
            if obj == "snow":   # a point sprite: how its point became a square of fragments
                frag["point"] = point_sprite(frame_state, draw.state, u, row["primitive"], gbuffer.size, pixel)
            frag["agrees"] = frag["shader"]["kept"] == (row["result"] == "written") and (
                not frag["shader"]["kept"] or frag["shader"]["color"] == list(row["color"]))
            if row["result"] == "written":
                frag["blend"] = blend_step(draw.state, row["color"], color)
                color = frag["blend"]["after"]
            fragments.append(frag)
        out.append({"object": obj, "fragments": fragments})
    return out, color
