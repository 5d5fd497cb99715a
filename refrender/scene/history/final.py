"""The final pass at one pixel, term by term (docs/scene.md, "Final pass").

Nothing is re-computed here: the values are the shader's own. The final shader's body is
one compiled function, refrender.scene.shaders.final.final_terms, which returns every named
intermediate (FinalTerms); the kernel's shader keeps its colour, and this module calls the
same function for the pixel's one fragment (from Python, float32 arguments: numba compiles
it for one fragment, the kernel for eight lanes, and both give the same bits per fragment:
tests/scene/test_scene_lanes.py) and formats its fields, each step with its rule from
SF.RULES. pixel_history still checks the colour against the fragment colour the rasterizer
recorded ("agrees").
"""

from __future__ import annotations

import numpy as np

from refrender.raster.fragment_ops import float_to_unorm8
from refrender.scene.shaders import final as SF
from refrender.scene.shaders.glsl import F1

f32 = np.float32


def out(values) -> list[float]:
    """float32 values (numba returns them as exact Python floats) as a JSON list."""
    return [float(v) for v in values]


def final_step(u: np.ndarray, textures: dict, frag_coord, traced) -> dict:
    """Every term with its inputs and the colour after it. textures: handles by sampler name;
    frag_coord: gl_FragCoord.xy of the pixel (its centre); traced: the final pass's trace
    records at the pixel."""
    t = SF.final_terms(u, textures["gColor"], textures["gNormal"], textures["gPosition"], textures["caustics"],
                       f32(frag_coord[0]), f32(frag_coord[1]))
    terms = _sea(u, t) if t.is_sea else _object(u, t)
    step = {"rule": SF.RULES["gbuffer"], "albedo": out(t.albedo), "encoded_normal": out(t.encoded),
            "position": out(t.position), "terms": terms}
    step["output"] = out((*t.color, F1))
    step["bytes"] = [int(float_to_unorm8(f32(c))) for c in step["output"]]
    (frag,) = traced                 # one full-screen quad: exactly one fragment per pixel
    step["agrees"] = list(frag["color"]) == step["output"]
    return step


def _term(name: str, values: dict, color, rule: str | None = None) -> dict:
    return {"term": name, "rule": rule or SF.RULES[name], "values": values, "color": out(color)}


def _sea(u, t) -> list[dict]:
    """p.w == 0: the open sea, and where dir.y > surfaceLimit, the shimmering surface above."""
    terms = [_term("sea", {"seaColor": out(t.sea_color)}, t.sea_color)]
    if not t.surface:
        terms.append(_term("surface", {"dir.y": float(t.dir[1]), "surfaceLimit": float(u[SF.U_SURFACE_LIMIT])},
                           t.after_surface, SF.RULES["surface_unseen"]))
        return terms
    terms.append(_term("surface", {"dist": float(t.surface_dist), "q": out(t.surface_q), "shimmer": float(t.shimmer),
                                   "smoothstep": float(t.surface_fade), "k": float(t.surface_k),
                                   "surfaceColor": out(t.surface_color)}, t.after_surface))
    return terms


def _object(u, t) -> list[dict]:
    """p.w != 0: sand or a rock, lit (eq. 17-20 without specular), caustics, fog."""
    terms = [_term("albedo", {}, t.albedo[:3]),
             _term("ambient", {"ambient": float(u[SF.U_AMBIENT])}, t.ambient),
             _term("diffuse", {"N": out(t.normal), "L": out(t.light_dir), "N.L": float(t.ndl), "lit": bool(t.lit),
                               "lightColor": out(t.light_color),
                               "diffuse": out(t.diffuse) if t.lit else [0.0, 0.0, 0.0]}, t.after_light)]
    if t.lit:
        values = {"sample": float(t.caustic_sample), "causticStrength": float(u[SF.U_CAUSTICS]),
                  "k": float(t.caustic_k), "contribution": out(t.caustic_contribution), "T": float(u[SF.U_TIME]),
                  "stretch": float(u[SF.U_STRETCH])}
    else:
        values = {"lit": False}
    terms.append(_term("caustics", values, t.after_caustics))
    terms.append(_term("fog", {"distance": float(t.distance), "fogDistance": float(u[SF.U_FOG]),
                               "factor": float(t.fog_factor), "seaColor": out(t.sea_color)}, t.after_fog))
    return terms
