"""What a port needs per frame besides the asset bundle: the particle buffers of the CPU
simulation and every uniform's value, exactly as the reference port sends them
(docs/porting.md, "Per-frame inputs").

    write_inputs(folder, cfg, frames, yaw, pitch)   # frame_KKKKK.npz + frame_KKKKK.json per frame

frame_K.npz: `bubbles` (bubblesPerGen, 4) float32 (offset xyz from the generator, radius),
`rays` (raysNum, 4) float32 (position xyz, visibility; far to near), `sway` (2,) float32.
frame_K.json: per draw, each uniform as {"type", "count", "data"}: data is the flat list of
the values glUniform*v takes (float32 values, exactly; mat4 column-major, as
glUniformMatrix4fv with transpose = GL_FALSE; int as glUniform1i).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from refrender.port import layout
from refrender.port.scene import uniform_bytes
from refrender.scene.frame import passes
from refrender.scene.frame.animation import Animation
from refrender.scene.frame.driver import Shot, frame_buffers, uniform_values
from refrender.scene.shaders.programs import SCENE_PROGRAMS
from refrender.scene.stages import of_kind

INPUTS_FORMAT, INPUTS_VERSION = "refrender-port-inputs", 1


def uniform_json(program: str, values: dict) -> dict:
    """name -> {"type", "count", "data"} of the bytes uniform_bytes sends for `program`."""
    out = {}
    iface = SCENE_PROGRAMS[program].interface
    raw = uniform_bytes(iface, values)
    for u in iface.uniforms:
        dtype = np.int32 if u.type == "int" else np.float32
        data = np.frombuffer(raw[u.name], dtype)
        out[u.name] = {"type": u.type, "count": len(data) // u.floats,
                       "data": [int(v) for v in data] if u.type == "int" else [float(v) for v in data]}
    return out


class _Clock:
    """What passes.*_uniform_values read from a scene: cfg, time, assets."""

    def __init__(self, cfg, assets):
        self.cfg, self.assets = cfg, assets

    def time(self, frame: int) -> float:
        return frame * float(self.cfg.timeStep)


def frame_inputs(cfg, assets, animation, frame: int, yaw: float, pitch: float, size: int) -> tuple[dict, dict]:
    """(arrays for frame_K.npz, the document for frame_K.json) of one frame."""
    clock = _Clock(cfg, assets)
    state = animation.at(frame)
    # the draws' per-frame vertex buffers (frame:bubbles -> "bubbles") and the seaweed's sway
    arrays = {name.partition(":")[2]: rows for name, rows in frame_buffers(state).items()}
    arrays["sway"] = state.sway
    shot = Shot(frame, yaw, pitch, size)
    (sea,) = (d for d in passes.draws("static") if d.object == "sea")
    (final_draw,) = passes.draws("final")
    static = {layout.FACES[face]: uniform_json("sea", uniform_values(clock, sea, shot, face=face)) for face in range(6)}
    final = uniform_json("final", uniform_values(clock, final_draw, shot))
    animated = {draw.object: uniform_json(draw.program, uniform_values(clock, draw, shot, state=state))
                for draw in passes.draws("animated")}
    doc = {"format": INPUTS_FORMAT, "version": INPUTS_VERSION, "frame": int(frame), "size": int(size),
           "camera": {"yaw": float(yaw), "pitch": float(pitch)},
           "buffers": {k: {"npz_key": k, "dtype": a.dtype.str, "shape": list(a.shape)} for k, a in arrays.items()},
           "uniforms": {"static": static, "final": final, "animated": animated},
           "final_terms": {s.name: s.terms for s in of_kind("final")}}
    return arrays, doc


def write_inputs(folder, cfg, frames, yaw: float, pitch: float, advance=None) -> Path:
    """frame_K.npz and frame_K.json for every frame in `frames`, plus inputs.json (the config
    and provenance), atomically (layout.atomic_folder)."""
    from refrender.provenance import provenance
    from refrender.scene.generate.assets import _npz_bytes, build_assets

    advance = advance or (lambda note="": None)
    assets = build_assets(cfg)
    animation = Animation(cfg, assets)
    with layout.atomic_folder(folder, "inputs.json") as tmp:
        for k in frames:
            arrays, doc = frame_inputs(cfg, assets, animation, k, yaw, pitch, cfg.winSize)
            (tmp / f"frame_{k:05d}.npz").write_bytes(_npz_bytes(arrays))
            (tmp / f"frame_{k:05d}.json").write_text(json.dumps(doc, indent=1) + "\n", encoding="utf-8")
            advance(f"frame {k}")
        top = {"format": INPUTS_FORMAT, "version": INPUTS_VERSION, "frames": list(frames),
               "provenance": provenance(cfg, size=cfg.winSize, yaw=float(yaw), pitch=float(pitch))}
        (tmp / "inputs.json").write_text(json.dumps(top, indent=1, sort_keys=True) + "\n", encoding="utf-8")
    return Path(folder)
