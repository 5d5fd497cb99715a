"""The skybox's passes on refrender.raster (docs/scene.md).

    gbuffer_pass   sea, sand and rocks into the six faces of the cube-map G-buffer
                   (albedo RGBA8, normal RGBA8, position RGBA32F, depth DEPTH24, LEQUAL)
    final_pass     one full-screen quad: ComputeVector, G-buffer lookups, lighting,
                   caustics, water surface, fog
    animated_pass  seaweed, bubbles, sun rays, blended (SRC_ALPHA, ONE_MINUS_SRC_ALPHA)

Every draw of a frame is a row of DRAWS (frame/draws.py, with each pass's uniform values):
the passes below are the frame driver (frame/driver.py) on the raster device, so they
issue exactly these, as every other device does. Each pass
returns numpy arrays (through raster.Framebuffer / raster.Texture), so every pass can be
looked at, tested and diffed against a GPU port on its own.
"""

from __future__ import annotations

import copy

import numpy as np

from refrender import raster as gl
# the draw table and the uniforms, re-exported: the passes' callers reach them as passes.X
from refrender.scene.frame.draws import (ANIMATED_OBJECTS, DRAWS, STATIC_TEXTURES, Draw, animated_uniform_values,  # noqa: F401
                                         caustics_time, clip_shift, draws, face_uniforms, final_uniform_values,
                                         final_uniforms, fog_distance, instance_count, light_direction)
from refrender.scene.frame.cull import face_primitives
from refrender.scene.frame.driver import Shot, run_frame
from refrender.scene.shaders import final as SF
from refrender.scene.shaders.programs import SCENE_PROGRAMS


PROGRAMS = {name: p.program() for name, p in SCENE_PROGRAMS.items()}


def _issue(fb, draw: Draw, attribs, indices, uniforms, textures, instances, trace, coverage_offset=None,
           primitives=None, instance_rows=None):
    """One draw call (glDrawArrays/ElementsInstanced) of a DRAWS row. coverage_offset: the
    row's state with raster.State.coverage_offset set (only refrender.port.variants uses it);
    primitives: raster.draw_elements' (frame/cull.py); instance_rows: the row's per-instance
    attributes, divisor 1 (§10.3.4), or None."""
    prog = PROGRAMS[draw.program]
    state = draw.state
    if coverage_offset:
        state = copy.copy(state)
        state.coverage_offset = float(coverage_offset)
    per_instance = {} if instance_rows is None else {"instance_attribs": instance_rows, "divisor": 1}
    if indices is None:
        return gl.draw_arrays(fb, state, prog, draw.mode, 0, len(attribs), attribs=attribs,
                              uniforms=uniforms, textures=textures, instance_count=instances, trace=trace,
                              **per_instance)
    return gl.draw_elements(fb, state, prog, draw.mode, indices, attribs=attribs, uniforms=uniforms,
                            textures=textures, instance_count=instances, trace=trace, primitives=primitives,
                            **per_instance)


# --- static pass ----------------------------------------------------------------------------

GBUFFER_ATTACHMENTS = ("color", "normal", "position", "depth")   # GBuffer.arrays()'s keys, in order
FACE_CLEAR_COLOR, FACE_CLEAR_DEPTH = (0.0, 0.0, 0.0, 0.0), 1.0   # each face's glClear (every device's)


class GBuffer:
    """The cube-map G-buffer: three cube textures (albedo, normal, position) and six depth buffers."""

    def __init__(self, size: int):
        self.size = size
        self.color = gl.Texture(gl.TEXTURE_CUBE_MAP, size, size, internal_format=gl.RGBA8)
        self.normal = gl.Texture(gl.TEXTURE_CUBE_MAP, size, size, internal_format=gl.RGBA8)
        self.position = gl.Texture(gl.TEXTURE_CUBE_MAP, size, size, internal_format=gl.RGBA32F)
        for tex in (self.color, self.normal, self.position):
            # Looked up at the final pass's own resolution: NEAREST keeps positions and
            # normals from blending across object edges (docs/scene.md).
            tex.set_parameters(min_filter=gl.NEAREST, mag_filter=gl.NEAREST,
                               wrap_s=gl.CLAMP_TO_EDGE, wrap_t=gl.CLAMP_TO_EDGE)
        self.depth = np.zeros((6, size, size), np.uint32)

    def arrays(self) -> dict[str, np.ndarray]:
        """Every attachment as (6, size, size, ...) arrays, face order +X -X +Y -Y +Z -Z, row 0 = t 0."""
        return {"color": self.color.storage, "normal": self.normal.storage,
                "position": self.position.storage, "depth": self.depth}

    def handle(self, name: str):
        return getattr(self, name).handle()


def _textures(scene, names, gbuffer=None):
    return tuple(gbuffer.handle(n.split(":")[1]) if n.startswith("gbuffer:") else scene.textures[n].handle()
                 for n in names)


def gbuffer_pass(scene, size: int, trace=None, clip_offset=None, stop=None,
                 coverage_offset=None, objects=None) -> tuple[GBuffer, list]:
    """Render sea, sand and rocks into the six faces (glFramebufferTexture2D per face).

    Returns (G-buffer, records): with trace=(face, x, y), records lists (object, fragments)
    per static draw, raster's pixel-trace records of that texel; else it is empty.
    clip_offset: see clip_shift; coverage_offset: see _issue; objects: only the static draws of
    these objects (None: all; refrender.port.variants draws sand and rocks apart). stop=k issues
    only the pass's first k GL commands (per face a glClear, then its draws; frame/events.py
    numbers them), leaving the rest of the G-buffer as allocated (zeros), to show the G-buffer
    as it stood after one of them."""
    device = RasterDevice(scene, static_trace=trace, coverage_offset=coverage_offset)
    with gl.overlapped():   # a draw's tiles run on the threads while the next is set up
        run_frame(scene, device, Shot(size=size), passes_run=("static",), static_objects=objects, stop=stop,
                  clip_offset=clip_offset)
    return device.gbuffer, device.records


class RasterDevice:
    """refrender's raster pipeline as a device of the frame driver (frame/driver.py): a
    GBuffer, and the window framebuffer of the final and animated passes. With a trace
    (static_trace=(face, x, y), window_trace=(x, y)) every draw that reaches the traced
    texel or pixel adds (object, fragments) to ``records``."""

    def __init__(self, scene, gbuffer=None, window=None, static_trace=None, window_trace=None,
                 coverage_offset=None):
        self.scene, self.gbuffer, self.window = scene, gbuffer, window
        self.static_trace, self.window_trace, self.coverage_offset = static_trace, window_trace, coverage_offset
        self.target, self.records = None, []

    def static_target(self, size):
        self.gbuffer = GBuffer(size)

    def face_target(self, face):
        g = self.gbuffer
        self.target = gl.Framebuffer(g.size, g.size, colors=[g.color.storage[face], g.normal.storage[face],
                                                              g.position.storage[face]], depth=g.depth[face])
        self.target.clear(color=FACE_CLEAR_COLOR, depth=FACE_CLEAR_DEPTH)

    def window_target(self, size):
        self.window = gl.Framebuffer(size, size, colors=[gl.RGBA8], depth=None)

    def draw(self, call):
        draw = call.draw
        if call.face is not None:
            fb, t = self.target, self.static_trace
            t = tuple(t[1:]) if t is not None and t[0] == call.face else None
        else:
            fb, t = self.window, self.window_trace
        primitives = None
        if call.face is not None and call.indices is not None:
            # only the triangles that may reach this face (speed only: frame/cull.py)
            primitives = face_primitives(self.scene, draw, call.vertices, call.indices, call.instances,
                                         call.uniforms["vp"])
            if primitives is not None and len(primitives) == 0:     # none: the draw writes nothing
                if t is not None:
                    self.records.append((draw.object, []))
                return
        u = SCENE_PROGRAMS[draw.program].interface.pack_uniforms(call.uniforms)
        rows = _issue(fb, draw, call.vertices, call.indices, u, _textures(self.scene, draw.textures, self.gbuffer),
                      call.instances, t, self.coverage_offset, primitives, call.instance_rows)
        if t is not None:
            self.records.append((draw.object, rows))


# --- final pass ------------------------------------------------------------------------------

def final_pass(scene, gbuffer: GBuffer, frame: int, yaw: float, pitch: float, size: int,
               terms: int = SF.ALL_TERMS, trace=None) -> tuple[gl.Framebuffer, list]:
    """The lighting pass into a size x size RGBA8 framebuffer (no depth buffer).
    Returns (framebuffer, records): with trace=(x, y), [("final", fragments)]."""
    device = RasterDevice(scene, gbuffer, window_trace=trace)
    run_frame(scene, device, Shot(frame, yaw, pitch, size), terms, passes_run=("final",))
    return device.window, device.records


# --- animated pass ---------------------------------------------------------------------------

def animated_pass(scene, fb: gl.Framebuffer, gbuffer: GBuffer, frame: int, yaw: float,
                  pitch: float, objects=ANIMATED_OBJECTS, trace=None, clip_offset=None,
                  coverage_offset=None) -> list:
    """Seaweed, then bubbles, then rays, each back to front, blended over ``fb`` (docs/scene.md).
    Returns the records: with trace=(x, y), (object, fragments) per draw issued.
    clip_offset: see clip_shift; coverage_offset: see _issue."""
    device = RasterDevice(scene, gbuffer, fb, window_trace=trace, coverage_offset=coverage_offset)
    with gl.overlapped():   # a draw's tiles run on the threads while the next is set up
        run_frame(scene, device, Shot(frame, yaw, pitch, fb.width), objects=objects, passes_run=("animated",),
                  clip_offset=clip_offset)
    return device.records


# --- the draw table as data (the asset bundle's "draws", docs/assets.md) -------------------

def state_dict(state: gl.State) -> dict:
    """The GL state of a draw with GL's enum names (every field, defaults included)."""
    name = gl.enum_name
    return {"depth_test": state.depth_test, "depth_func": name(state.depth_func, "depth_func"),
            "depth_mask": state.depth_mask, "cull_face": state.cull_face, "cull_mode": name(state.cull_mode, "face"),
            "blend": state.blend, "blend_src": name(state.blend_src, "blend_factor"),
            "blend_dst": name(state.blend_dst, "blend_factor"),
            "blend_equation": name(state.blend_equation, "blend_equation"),
            "front_face": name(state.front_face, "winding"),
            "provoking_vertex": name(state.provoking_vertex, "provoking_vertex"),
            "program_point_size": state.program_point_size, "point_size": state.point_size,
            "point_sprite_coord_origin": name(state.point_sprite_coord_origin, "point_sprite_coord_origin")}


def draw_table(cfg) -> list[dict]:
    """DRAWS as JSON-able rows, in submission order, with the instance counts of `cfg`."""
    rows = []
    for d in DRAWS:
        rows.append({"pass": d.pass_name, "object": d.object, "program": d.program,
                     "mode": gl.enum_name(d.mode, "mode"), "vertices": d.vertices, "indices": d.indices,
                     "instances": instance_count(d, cfg),
                     "instances_from": d.instances if isinstance(d.instances, str) else None,
                     "instance_vertices": d.instance_vertices,
                     "state": state_dict(d.state), "textures": list(d.textures),
                     "per_face": d.pass_name == "static"})
    return rows


def program_table() -> dict:
    """Per program: its GLSL files and its declared interface (names, types, qualifiers)."""
    from refrender.raster.interface import QUALIFIER_GLSL

    def variables(vs, varying=False):
        return [{"name": v.name, "type": v.type, "count": v.count, **(
            {"qualifier": QUALIFIER_GLSL[v.qualifier]} if varying else {})} for v in vs]
    out = {}
    for name, p in SCENE_PROGRAMS.items():
        i = p.interface
        out[name] = {"glsl": {stage: list(files) for stage, files in p.glsl.items()},
                     "attributes": variables(i.attributes), "instance_attributes": variables(i.instance_attributes),
                     "uniforms": variables(i.uniforms),
                     "samplers": variables(i.samplers), "vertex_out": variables(i.vertex_out, True),
                     "geometry_out": variables(i.geometry_out, True), "outputs": variables(i.outputs),
                     "geometry_max_vertices": i.geometry_max_vertices}
    return out
