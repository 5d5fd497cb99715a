"""The static pass at one G-buffer texel: every fragment of sea, sand and rocks that covered
it, with its depth against the stored value (GL 4.3 §17.3.6) and what it wrote."""

from __future__ import annotations

import numpy as np

from refrender import raster as gl
from refrender.raster.fragment_ops import depth_passes, depth_to_unorm24, float_to_unorm8
from refrender.scene.frame import passes
from refrender.scene.shaders.programs import GBUFFER_STATE

DEPTH24_MAX = 2 ** 24 - 1
RESULT_WORDS = {"written": "passed, written", "depth_fail": "failed: not written",
                "discarded": "discarded by the fragment shader"}


def triangle_vertices(indices, primitive: int) -> list[int] | None:
    """The vertex indices of GL_TRIANGLES primitive p: indices[3p .. 3p+2] (§10.1.8)."""
    if indices is None:
        return None
    return [int(v) for v in indices[3 * primitive: 3 * primitive + 3]]


def static_step(scene, records, face: dict, texel: dict, gbuffer) -> dict:
    """The texel's fragments in submission order (sea, sand, rocks), the stored depth before
    each one and the LEQUAL test's verdict; the stored value starts at the clear value 1.0."""
    state = GBUFFER_STATE
    func = gl.enum_name(state.depth_func, "depth_func")
    stored = DEPTH24_MAX                     # glClear(DEPTH_BUFFER_BIT) with depth 1.0
    by_object = {d.object: d for d in passes.draws("static")}
    fragments = []
    for obj, rows in records:
        draw = by_object[obj]
        indices = scene.assets.buffers[draw.indices]
        for row in rows:
            z24 = int(depth_to_unorm24(np.float32(row["depth"])))
            passed = bool(depth_passes(state.depth_func, np.uint32(z24), np.uint32(stored)))
            frag = {"object": obj, "primitive": row["primitive"], "instance": row["instance"],
                    "vertices": triangle_vertices(indices, row["primitive"]),
                    "z_w": row["depth"], "depth24": z24, "stored_before": stored, "depth_func": func,
                    "passed": passed, "result": row["result"], "written": row["result"] == "written"}
            if frag["written"]:
                frag["albedo_out"] = list(row["color"])
                frag["albedo_bytes"] = [int(float_to_unorm8(np.float32(c))) for c in row["color"]]
                if state.depth_mask:
                    stored = z24
            fragments.append(frag)
    i, j, f = texel["i"], texel["j"], face["face_index"]
    return {"rule": "GL 4.3 §17.3.6: a fragment passes when its depth, converted to DEPTH24 as "
                    "RNE(clamp(z_w) * (2^24 - 1)), is LEQUAL the stored one; a passing fragment writes "
                    "its outputs and its depth (depth mask on)",
            "face": face["face"], "texel": [i, j], "clear_depth": DEPTH24_MAX, "fragments": fragments,
            "final_depth24": stored, "agrees": stored == int(gbuffer.depth[f, j, i])}


def gbuffer_texel(gbuffer, face: dict, texel: dict, static: dict) -> dict:
    """The four attachments at the texel, and which object's fragment wrote them last."""
    f, i, j = face["face_index"], texel["i"], texel["j"]
    written = [fr for fr in static["fragments"] if fr["written"]]
    depth = int(gbuffer.depth[f, j, i])
    return {"rule": "the texel the final pass reads (NEAREST): albedo RGBA8, normal RGBA8 (n * 0.5 + 0.5), "
                    "position RGBA32F (w = 1 on an object, 0 for the open sea), depth DEPTH24",
            "face": face["face"], "texel": [i, j],
            "color": [int(v) for v in gbuffer.color.storage[f, j, i]],
            "normal": [int(v) for v in gbuffer.normal.storage[f, j, i]],
            "position": [float(v) for v in gbuffer.position.storage[f, j, i]],
            "depth24": depth, "depth": depth / DEPTH24_MAX,
            "written_by": written[-1]["object"] if written else None}
