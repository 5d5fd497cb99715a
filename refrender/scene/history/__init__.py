"""The complete history of one window pixel, for stepping through the deferred shading
(docs/explain.md): every step with its inputs, its result and the rule it applies.

    h = pixel_history(scene, x, y, frame=0, yaw=0.0, pitch=0.0, size=None)

Window coordinates: y = 0 is the bottom row (image row size - 1 - y). The keys, in the
order the pipeline runs: pixel, direction, face, texel, static, gbuffer, final, animated,
output. refrender.scene.history.text prints it as a trace for people.
"""

from __future__ import annotations

import numbers

import numpy as np

from refrender.errors import UserError
from refrender.raster.fragment_ops import float_to_unorm8
from refrender.scene.frame import passes
from refrender.scene.history.animated import animated_step
from refrender.scene.history.final import final_step
from refrender.scene.history.lookup import direction_step, face_step, texel_step
from refrender.scene.history.static import gbuffer_texel, static_step
from refrender.scene.shaders import final as SF


def check_pixel(x, y, size: int) -> tuple[int, int]:
    """UserError unless x and y are integers in 0 .. size - 1."""
    for name, v in (("x", x), ("y", y)):
        if isinstance(v, bool) or not isinstance(v, numbers.Integral):
            raise UserError(f"pixel {name} = {v!r}: expected an integer from 0 to {size - 1}")
        if not 0 <= int(v) < size:
            raise UserError(f"pixel ({x}, {y}): {name} = {v} is outside the {size} x {size} window; "
                            f"expected 0 to {size - 1} (window coordinates, y = 0 at the bottom)")
    return int(x), int(y)


def pixel_history(scene, x, y, frame=0, yaw=0.0, pitch=0.0, size=None) -> dict:
    size = int(size or scene.cfg.winSize)
    x, y = check_pixel(x, y, size)
    u = passes.final_uniforms(scene, frame, yaw, pitch, size, SF.ALL_TERMS)
    direction = direction_step(u, x, y)
    face = face_step(direction["result"])
    texel = texel_step(direction["result"], size, face)
    gbuffer, records = passes.gbuffer_pass(scene, size, trace=(face["face_index"], texel["i"], texel["j"]))
    fb, final_records = passes.final_pass(scene, gbuffer, frame, yaw, pitch, size, trace=(x, y))
    handles = {"gColor": gbuffer.handle("color"), "gNormal": gbuffer.handle("normal"),
               "gPosition": gbuffer.handle("position"), "caustics": scene.textures["caustics"].handle()}
    final = final_step(u, handles, direction["frag_coord"], final_records[0][1])
    start = [int(float_to_unorm8(np.float32(c))) for c in final["output"]]
    traced = passes.animated_pass(scene, fb, gbuffer, frame, yaw, pitch, trace=(x, y))
    animated, color = animated_step(scene, traced, frame, yaw, pitch, gbuffer, start, (x, y))
    stored = [int(v) for v in fb.color[0][y, x]]
    static = static_step(scene, records, face, texel, gbuffer)
    return {"pixel": {"x": x, "y": y, "image_row": size - 1 - y, "size": size, "frame": int(frame),
                      "time": float(scene.time(frame)), "yaw": float(yaw), "pitch": float(pitch)},
            "direction": direction, "face": face, "texel": texel, "static": static,
            "gbuffer": gbuffer_texel(gbuffer, face, texel, static), "final": final, "animated": animated,
            "output": {"color": color, "framebuffer": stored, "agrees": color == stored,
                       "recomputed_steps_agree": _all_agree(static, final, animated, color == stored),
                       "rule": "the RGBA8 value after the final pass and every blend, as stored"}}


def _all_agree(static: dict, final: dict, animated: list, output: bool) -> bool:
    """Every re-evaluated step equals what the rasterizer recorded or stored."""
    fragments = [fr["agrees"] for d in animated for fr in d["fragments"]]
    return bool(static["agrees"] and final["agrees"] and all(fragments) and output)
