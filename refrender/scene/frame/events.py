"""A frame's GL commands as events, in submission order, as RenderDoc's event browser lists
them (docs/explain.md, "Events"): per cube face a glClear and the static draws, the final
pass's quad, then the animated draws. Each draw says its pass, object, program, primitive
mode, counts, instancing, the GL state that matters and its targets; `after_event` renders
the targets as they stood after any event.

The rows come from passes.DRAWS (the same table the passes issue), so the list cannot
drift from what is drawn.
"""

from __future__ import annotations

from refrender import raster as gl
from refrender.errors import UserError
from refrender.scene.frame import passes
from refrender.scene.history.lookup import FACE_NAMES

FORMATS = {"color": "RGBA8", "normal": "RGBA8", "position": "RGBA32F", "depth": "DEPTH_COMPONENT24"}


def _state(state: gl.State) -> dict:
    s = passes.state_dict(state)
    keep = ("depth_test", "depth_func", "depth_mask", "blend", "blend_src", "blend_dst", "blend_equation",
            "cull_face", "cull_mode")
    return {k: s[k] for k in keep}


def _call(draw: passes.Draw, count: int, instances: int) -> str:
    mode = gl.enum_name(draw.mode, "mode")
    if draw.indices is None:
        return f"glDrawArraysInstanced(GL_{mode}, 0, {count}, {instances})"
    return f"glDrawElementsInstanced(GL_{mode}, {count}, GL_UNSIGNED_INT, 0, {instances})"


def _draw_event(draw: passes.Draw, count: int, instances: int, targets: list, face=None) -> dict:
    triangles = draw.mode == gl.TRIANGLES
    return {"kind": "draw", "pass": draw.pass_name, "object": draw.object, "program": draw.program, "face": face,
            "call": _call(draw, count, instances), "mode": gl.enum_name(draw.mode, "mode"),
            "count": count, "indexed": draw.indices is not None,
            "primitives": count // 3 if triangles else count, "instances": instances,
            "instances_from": draw.instances if isinstance(draw.instances, str) else None,
            "geometry_shader": None if triangles else "each point becomes a quad (a strip of 2 triangles)",
            "state": _state(draw.state), "targets": targets, "textures": list(draw.textures)}


def frame_events(scene, frame: int = 0) -> list[dict]:
    """Every GL command of the frame, numbered from 0 ("event")."""
    cfg, buffers = scene.cfg, scene.assets.buffers
    events = []
    for face, name in enumerate(FACE_NAMES):
        targets = [f"gbuffer/{a} face {name} ({fmt})" for a, fmt in FORMATS.items()]
        events.append({"kind": "clear", "pass": "static", "object": None, "face": name,
                       "call": "glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT)",
                       "clear": {"color": [0.0, 0.0, 0.0, 0.0], "depth": 1.0}, "targets": targets})
        for draw in passes.draws("static"):
            n = passes.instance_count(draw, cfg)
            if n:
                events.append(_draw_event(draw, len(buffers[draw.indices]), n, targets, name))
    (final,) = passes.draws("final")
    window = ["window color (RGBA8)"]
    events.append(_draw_event(final, len(buffers[final.vertices]), 1, window))
    for d in passes.animated_draws(buffers, cfg, scene.animation.at(frame)):   # as animated_pass issues them
        events.append(_draw_event(d.draw, d.count, d.instances, window))
    for i, e in enumerate(events):
        e["event"] = i
    return events


def event_at(events: list, event) -> dict:
    """events[event]; UserError unless event is one of their numbers."""
    if isinstance(event, bool) or not isinstance(event, int) or not 0 <= event < len(events):
        raise UserError(f"event {event!r}: expected an event number from 0 to {len(events) - 1}")
    return events[event]


def after_event(scene, event: int, frame: int = 0, yaw: float = 0.0, pitch: float = 0.0, size=None) -> dict:
    """The targets of event `event` as they stood after it: the G-buffer's arrays
    (passes.GBuffer.arrays()) for a static event, else {"frame": image (row 0 = top)}."""
    events = frame_events(scene, frame)
    e = event_at(events, event)
    size = int(size or scene.cfg.winSize)
    if e["pass"] == "static":
        return passes.gbuffer_pass(scene, size, stop=event + 1)[0].arrays()
    objects = tuple(x["object"] for x in events[:event + 1] if x["pass"] == "animated")
    return {"frame": scene.render(frame, yaw, pitch, size, objects=objects)}
