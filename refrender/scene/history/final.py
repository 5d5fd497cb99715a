"""The final pass at one pixel, term by term (docs/scene.md, "Final pass").

Nothing is re-computed here: the values are the shader's own. The final shader's body is
one compiled function, refrender.scene.shaders.final.final_terms, which returns every named
intermediate (FinalTerms); the kernel's shader keeps its colour, and this module calls the
same function for the pixel's one fragment (from Python, float32 arguments: numba compiles
it for one fragment, the kernel for eight lanes, and both give the same bits per fragment:
tests/scene/test_scene_lanes.py) and formats its fields. Which steps are shown, their values
and the colour after each are the rows of SF.HISTORY, each with its rule from SF.RULES: this
module knows no term (a new term is a row there). pixel_history still checks the colour
against the fragment colour the rasterizer recorded ("agrees").
"""

from __future__ import annotations

import numpy as np

from refrender.raster.fragment_ops import float_to_unorm8
from refrender.scene.shaders import final as SF
from refrender.scene.shaders.glsl import F0, F1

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
    terms = [{"term": term, "rule": SF.RULES[rule], "values": _values(u, t, values), "color": out(_source(u, t, color))}
             for term, rule, when, values, color in SF.HISTORY if _holds(t, when)]
    step = {"rule": SF.RULES["gbuffer"], "albedo": out(t.albedo), "encoded_normal": out(t.encoded),
            "position": out(t.position), "terms": terms}
    step["output"] = out((*t.color, F1))
    step["bytes"] = [int(float_to_unorm8(f32(c))) for c in step["output"]]
    (frag,) = traced                 # one full-screen quad: exactly one fragment per pixel
    step["agrees"] = list(frag["color"]) == step["output"]
    return step


def _holds(t, when: str) -> bool:
    """Whether every mask of a HISTORY row's `when` holds ("!mask": is false)."""
    return all(bool(getattr(t, m.lstrip("!"))) != m.startswith("!") for m in when.split())


def _source(u, t, source: str):
    """The value a HISTORY source names: field, field[i], field[:n], u.<uniform>, field?mask."""
    if source.startswith("u."):
        return u[SF.U[source[2:]]]
    source, _, mask = source.partition("?")
    name, _, index = source.partition("[")
    value = getattr(t, name)
    if index:
        index = index.rstrip("]")
        value = value[:int(index[1:])] if index.startswith(":") else value[int(index)]
    if mask and not getattr(t, mask):
        value = (F0,) * len(value)
    return value


def _json(value):
    if isinstance(value, tuple):
        return out(value)
    return bool(value) if isinstance(value, (bool, np.bool_)) else float(value)


def _values(u, t, values: str) -> dict:
    """A HISTORY row's values as JSON: label -> float, bool or list of floats."""
    pairs = (item.partition("=") for item in values.split())
    return {label: _json(_source(u, t, source or label)) for label, _, source in pairs}
