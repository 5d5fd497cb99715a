"""A frame's GL commands as events, in submission order, as RenderDoc's event browser lists
them (docs/explain.md, "Events"): per cube face a glClear and the static draws, the final
pass's quad, then the animated draws. Each draw says its pass, object, program, primitive
mode, counts, instancing, the GL state that matters and its targets; `after_event` renders
the targets as they stood after any event.

The rows are the frame driver's walk of passes.DRAWS (frame/driver.py) on a recording
device, the same walk the passes issue on the raster device, so the list cannot drift from
what is drawn.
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


class RecordingDevice:
    """The frame driver's device that lists the commands instead of drawing them
    (frame/driver.py): each clear and draw an event, as issued."""

    def __init__(self):
        self.events, self.targets = [], None

    def static_target(self, size):
        pass

    def face_target(self, face):
        name = FACE_NAMES[face]
        self.targets = [f"gbuffer/{a} face {name} ({fmt})" for a, fmt in FORMATS.items()]
        self.events.append({"kind": "clear", "pass": "static", "object": None, "face": name,
                            "call": "glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT)",
                            "clear": {"color": list(passes.FACE_CLEAR_COLOR), "depth": passes.FACE_CLEAR_DEPTH}, "targets": self.targets})

    def window_target(self, size):
        self.targets = ["window color (RGBA8)"]

    def draw(self, call):
        face = None if call.face is None else FACE_NAMES[call.face]
        self.events.append(_draw_event(call.draw, call.count, call.instances, self.targets, face))


def frame_events(scene, frame: int = 0) -> list[dict]:
    """Every GL command of the frame, numbered from 0 ("event"): the frame driver's walk of
    the draw table, recorded (the same walk the passes issue)."""
    from refrender.scene.frame.driver import Shot, run_frame

    events = run_frame(scene, RecordingDevice(), Shot(frame, size=int(scene.cfg.winSize))).events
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
