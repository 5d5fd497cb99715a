"""Shader helpers the scene's passes share (GLSL twin: fog.glsl in this folder)."""

from __future__ import annotations

from refrender.scene.shaders.glsl import F0, F1, clamp, glsl_inline, mix


@glsl_inline
def fog_factor(distance, fog_distance):
    """f = clamp(distance / fogDistance, 0, 1): how much of the sea colour a point at that
    distance shows (0 at the viewer, 1 from fogDistance on)."""
    return clamp(distance / fog_distance, F0, F1)


@glsl_inline
def fog_mix(r, g, b, f, sea_r, sea_g, sea_b):
    """mix(colour, seaColor, f), f = fog_factor(...)."""
    return mix(r, sea_r, f), mix(g, sea_g, f), mix(b, sea_b, f)


@glsl_inline
def fog(r, g, b, distance, fog_distance, sea_r, sea_g, sea_b):
    """Linear distance fog (docs/scene.md, "Fog"): mix(colour, seaColor, clamp(distance /
    fogDistance, 0, 1)), the same for the final pass and every animated object. The shaders'
    terms functions call its two halves, fog_factor and fog_mix, to keep the factor."""
    return fog_mix(r, g, b, fog_factor(distance, fog_distance), sea_r, sea_g, sea_b)
