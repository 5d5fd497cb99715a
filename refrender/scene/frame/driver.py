"""One frame driver over devices (docs/scene.md, "The frame driver").

A frame is the rows of draws.DRAWS (frame/draws.py) in submission order. ``run_frame`` walks them once:
per cube face a glClear and the static draws, the final pass's quad, the animated draws;
it resolves each row's buffers (the asset bundle's, or the frame's particles for
``frame:...``), its instance count and its uniform values (``uniform_values``: one
function per program), applies the one skip rule, and hands a device one command at a
time. After dEQP's ``sglr::Context`` (a ReferenceContext and a GLContext behind one
interface), the devices are:

    refrender's raster pipeline     passes.RasterDevice (with a trace: the pixel history's records)
    a real GL through moderngl      refrender.port.scene.GLDevice (the reference port)
    the events list                 frame/events.py's RecordingDevice (RenderDoc's event browser)

A device has four methods; each clear and each draw is one command, numbered as the
events list numbers them, and ``run_frame(stop=k)`` issues only the first k:

    static_target(size)     allocate the cube-map G-buffer (docs/scene.md, "G-buffer")
    face_target(face)       bind its face `face` (colour, normal and position of that cube face
                            and the face's own depth buffer) and glClear it: colour 0, depth 1
    window_target(size)     a new size x size RGBA8 window framebuffer, every byte 0
    draw(call)              issue one DrawCall (glDrawArrays/ElementsInstanced)

A device resolves a draw's textures itself (bundle textures, or ``gbuffer:<attachment>``:
its own G-buffer), since textures live on the device.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from refrender.scene.frame import draws as table   # DRAWS and the uniform values
from refrender.scene.shaders import final as SF


class Shot(NamedTuple):
    """What one image of the frame is of: the frame number, the camera (degrees) and the
    window's size in pixels (None: the config's winSize, where a Scene resolves it). A
    frozen value; ``scene.render(*shot)`` takes its fields in order."""
    frame: int = 0
    yaw: float = 0.0
    pitch: float = 0.0
    size: int | None = None


@dataclass(frozen=True)
class DrawCall:
    """One row of DRAWS as it is issued: its vertex rows and indices (None: glDrawArrays),
    its instance count, its program's uniform values by name (the program's Interface packs
    them), and the cube face for a static draw."""
    draw: table.Draw
    vertices: np.ndarray
    indices: np.ndarray | None
    instances: int
    uniforms: dict
    face: int | None = None
    instance_rows: np.ndarray | None = None    # the row's instance_vertices (divisor 1), if any

    @property
    def count(self) -> int:
        """Indices drawn, or vertices where the draw has no index buffer."""
        return len(self.indices) if self.indices is not None else len(self.vertices)


FRAME_BUFFER = "frame:"   # a draw row's vertices named frame:<field> are that field of the frame's state


def frame_buffers(state) -> dict:
    """The vertex buffers a frame's animation state supplies: for each draw row whose
    vertices are ``frame:<field>``, that field of ``state`` (frame/animation.py's FrameState)."""
    names = [n for d in table.DRAWS for n in (d.vertices, d.instance_vertices) if n and n.startswith(FRAME_BUFFER)]
    return {n: getattr(state, n[len(FRAME_BUFFER):]) for n in names}


def uniform_values(scene, draw: table.Draw, shot: Shot, terms: int = SF.ALL_TERMS, state=None, face=None,
                   clip_offset=None) -> dict:
    """The uniform values of one draw, by its pass (docs/scene.md): the static programs' per
    cube face, the final pass's for the shot and its `terms`, the animated programs' for the
    shot's camera, the frame's ``state`` and the draw row's fog keyword. clip_offset: see
    draws.clip_shift (refrender.port.variants only)."""
    if draw.pass_name == "static":
        return table.face_uniforms(face, scene.cfg, clip_offset)
    if draw.pass_name == "final":
        return table.final_uniform_values(scene, shot.frame, shot.yaw, shot.pitch, shot.size, terms)
    return table.animated_uniform_values(scene, state, shot.yaw, shot.pitch, table.fog_distance(scene.cfg, draw),
                                          shot.size if shot.size is not None else scene.cfg.winSize, clip_offset)


def _call(scene, draw, shot, terms, state, face, clip_offset, extra, uniforms=None) -> DrawCall | None:
    """The DrawCall of a row, or None where GL would draw nothing (no instance, no vertex or
    no index): every device skips the same draws. ``uniforms``: the values, where the
    caller has them (the static draws of a face share theirs)."""
    def buffer(name):      # the frame's (frame:...) or the bundle's
        return extra.get(name, scene.assets.buffers.get(name))

    vertices = buffer(draw.vertices)
    indices = scene.assets.buffers[draw.indices] if draw.indices else None
    n = table.instance_count(draw, scene.cfg)
    if n == 0 or len(vertices) == 0 or (indices is not None and len(indices) == 0):
        return None
    if uniforms is None:
        uniforms = uniform_values(scene, draw, shot, terms, state, face, clip_offset)
    rows = buffer(draw.instance_vertices) if draw.instance_vertices else None
    return DrawCall(draw, vertices, indices, n, uniforms, face, rows)


def commands(scene, shot: Shot, terms: int = SF.ALL_TERMS, objects=table.ANIMATED_OBJECTS,
             passes_run=("static", "final", "animated"), static_objects=None, clip_offset=None):
    """The frame's commands in submission order: (method, argument) for the device's
    targets, a DrawCall for each draw GL would issue (run_frame's arguments)."""
    if "static" in passes_run:
        yield "static_target", shot.size
        static = table.draws("static")
        for face in range(6):
            yield "face_target", face
            values = uniform_values(scene, static[0], shot, terms, None, face, clip_offset)   # one set a face
            for draw in static:
                if static_objects is None or draw.object in static_objects:
                    yield _call(scene, draw, shot, terms, None, face, clip_offset, {}, values)
    if "final" in passes_run:
        yield "window_target", shot.size
        (draw,) = table.draws("final")
        yield _call(scene, draw, shot, terms, None, None, clip_offset, {})
    if "animated" in passes_run:
        state = scene.animation.at(shot.frame)
        extra = frame_buffers(state)
        for draw in table.draws("animated"):
            if draw.object in objects:
                yield _call(scene, draw, shot, terms, state, None, clip_offset, extra)


def run_frame(scene, device, shot: Shot, terms: int = SF.ALL_TERMS, objects=table.ANIMATED_OBJECTS,
              passes_run=("static", "final", "animated"), static_objects=None, stop=None, clip_offset=None):
    """Issue the frame's commands to ``device`` (module doc) and return it. ``scene`` is
    anything with cfg, assets, animation and time(frame) (a Scene, a ScenePort).
    passes_run: which passes (the animated one alone draws into the device's current window
    target); objects: the animated objects drawn; static_objects: the static ones (None:
    all); stop: the number of commands (clears and draws) to issue."""
    issued = 0
    for command in commands(scene, shot, terms, objects, passes_run, static_objects, clip_offset):
        if command is None:
            continue   # a draw GL would not issue
        counted = isinstance(command, DrawCall) or command[0] == "face_target"
        if counted and stop is not None and issued >= stop:
            break
        issued += counted
        if isinstance(command, DrawCall):
            device.draw(command)
        else:
            getattr(device, command[0])(command[1])
    return device
