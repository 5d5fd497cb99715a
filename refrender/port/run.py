"""Every stage of the exchange layout, from the shipped GLSL port or from refrender.

    shot = Shot(frame, yaw, pitch, size)                  # refrender/scene/frame/driver.py
    arrays = port_stages(ScenePort(assets), shot)         # the GLSL port on this GL
    arrays = reference_stages(Scene(cfg), shot)           # refrender
    write_run(folder, run_meta(cfg, size, frame, yaw, pitch, port.twin), arrays)

Both return {stage name: array} in the layout's orientation (refrender.port.layout):
cube faces as read back (row 0 = t = 0), window images upright (row 0 = top).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from refrender.port import layout
from refrender.scene.frame import passes
from refrender.scene.frame.driver import Shot


@lru_cache(maxsize=2)
def scene_for(cfg):
    """refrender's Scene for a config, kept for the next use of the same config in this
    process (building the assets takes seconds; a Scene's outputs never change)."""
    from refrender.scene.render import Scene

    return Scene(cfg)


def _upright(color: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(color[::-1])


def port_stages(port, shot: Shot, select=None, advance=None) -> dict:
    """The selected stages (all by default) rendered by a ScenePort; advance() after each pass."""
    advance = advance or (lambda note="": None)
    select = select or layout.stages()
    g = port.static_pass(shot.size)
    advance("static pass")
    out = {}
    for stage in select:
        if stage.is_face:
            out[stage.name] = np.ascontiguousarray(g[stage.attachment][stage.face])
        else:
            out[stage.name] = _upright(port.frame(g, *shot, stage.terms, stage.objects))
            advance(stage.name)
    return out


def reference_image(scene, g, stage, shot: Shot, clip_offset=None, coverage_offset=None) -> np.ndarray:
    """One window stage by refrender from G-buffer g (clip_offset moves the animated objects'
    geometry, passes.clip_shift; coverage_offset grows or shrinks their coverage, passes._issue)."""
    fb, _ = passes.final_pass(scene, g, *shot, stage.terms)
    if stage.objects:
        passes.animated_pass(scene, fb, g, *shot[:3], stage.objects, clip_offset=clip_offset,
                             coverage_offset=coverage_offset)
    return _upright(fb.color[0])


def reference_stages(scene, shot: Shot, select=None, g=None,
                     clip_offset=None, advance=None, coverage_offset=None) -> dict:
    """The selected stages rendered by refrender (G-buffer g, or the scene's own; clip_offset
    and coverage_offset: see reference_image, applied to the static pass too when g is None)."""
    advance = advance or (lambda note="": None)
    select = select or layout.stages()
    if g is None:
        g = (scene.gbuffer(shot.size) if clip_offset is None and not coverage_offset else
             passes.gbuffer_pass(scene, shot.size, clip_offset=clip_offset, coverage_offset=coverage_offset)[0])
    advance("static pass")
    arrays = g.arrays()
    out = {}
    for stage in select:
        if stage.is_face:
            out[stage.name] = np.ascontiguousarray(arrays[stage.attachment][stage.face])
        else:
            out[stage.name] = reference_image(scene, g, stage, shot, clip_offset, coverage_offset)
            advance(stage.name)
    return out


def run_meta(cfg, size: int, frame: int, yaw: float, pitch: float, twin, port: str, command: str | None = None,
             stage_names=None) -> dict:
    """run.json of a run: what was rendered (the full config, size, frame, camera), by which
    GL (glGetString / glGetIntegerv), by which port, and how to reproduce it."""
    from refrender.provenance import config_dict, provenance

    meta = {"format": layout.FORMAT, "version": layout.VERSION, "size": int(size), "frame": int(frame),
            "camera": {"yaw": float(yaw), "pitch": float(pitch)}, "config": config_dict(cfg),
            "gl": {"GL_RENDERER": twin.renderer, "GL_VERSION": twin.version},
            "port": port, "provenance": provenance()}
    if getattr(twin, "vendor", None):
        meta["gl"]["GL_VENDOR"] = twin.vendor
    if getattr(twin, "subpixel_bits", None) is not None:
        meta["gl"]["GL_SUBPIXEL_BITS"] = int(twin.subpixel_bits)
    if command:
        meta["command"] = command
    if stage_names is not None:
        meta["stages"] = list(stage_names)
    return meta
