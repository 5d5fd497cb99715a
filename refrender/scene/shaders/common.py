"""Shader helpers the scene's passes share (GLSL twin: fog.glsl in this folder)."""

from __future__ import annotations

from refrender.scene.shaders.glsl import F0, F1, clamp, glsl_inline, mix


@glsl_inline
def fog(r, g, b, distance, fog_distance, sea_r, sea_g, sea_b):
    """Linear distance fog (docs/scene.md, "Fog"): mix(colour, seaColor, clamp(distance /
    fogDistance, 0, 1)), the same for the final pass and every animated object."""
    f = clamp(distance / fog_distance, F0, F1)
    return mix(r, sea_r, f), mix(g, sea_g, f), mix(b, sea_b, f)
