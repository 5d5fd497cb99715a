"""The reference GLSL 4.30 port of the scene: the same draws as refrender.scene.frame.passes,
issued to a real OpenGL 4.3 context (moderngl, the `gl` extra).

It is data-driven, as a port in any language would be: the meshes, textures and the draw
table (passes.DRAWS: program, mesh, mode, instances, GL state, textures per draw) come
from the asset bundle's contents; the GLSL comes from refrender/scene/shaders (each
program composed by programs.SceneProgram.glsl_source); the uniforms are the values the
original computes on the CPU (camera, light, time), packed by each program's declared
Interface; the particle buffers of a frame come from the CPU simulation
(refrender.scene.frame.animation), as in the original, which updates them on the CPU.

    port = ScenePort(assets)
    g = port.static_pass(48)                 # {"color", "normal", "position", "depth"}: (6, n, n, ...)
    img = port.frame(g, frame=10, yaw=0, pitch=-15)   # (n, n, 4) uint8, row 0 = window y 0

Everything read back has refrender's layout (row 0 = window y 0, cube faces in GL order),
so refrender's arrays and the port's compare directly.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from refrender import raster as gl
from refrender.errors import UserError
from refrender.scene.frame import passes
from refrender.scene.frame.animation import Animation
from refrender.scene.frame.driver import FRAME_BUFFER, Shot, run_frame
from refrender.scene.shaders import final as SF
from refrender.scene.shaders.programs import SCENE_PROGRAMS, STAGES, glsl_files, read_glsl

_MODES = {gl.TRIANGLES: 0x0004, gl.POINTS: 0x0000}


class ShaderCompileError(UserError):
    """A GLSL stage that the driver refused, with its log mapped to file and line."""


def _compile_error(program, stage, source, log, where):
    """'FILE:LINE: error: ...' for each error line of the driver's log (Mesa writes
    '0:LINE(COLUMN): error: ...', NVIDIA '0(LINE) : error C...'); lines of the composed
    source map back to its files, named as `where(file)` gives them."""
    starts = [(i, line[8:]) for i, line in enumerate(source.splitlines(), 1) if line.startswith("// ---- ")]

    def locate(n):
        for first, name in reversed(starts):
            if n > first:
                return f"{where(name)}:{n - first}"
        return f"(declarations generated from the program's Interface):{n}"
    out = []
    for m in re.finditer(r"^\s*\d+[:(](\d+)[^:]*: *((?:error|ERROR).*)$", log, re.M):
        out.append(f"{locate(int(m.group(1)))}: {m.group(2).strip()}")
    detail = "; ".join(out) or log.strip().splitlines()[-1]
    return ShaderCompileError(f"program {program.name!r}, {stage} shader does not compile on this GL: {detail}")


def uniform_bytes(interface, values: dict) -> dict:
    """name -> bytes for glUniform*: mat4 column-major float32, int as int32, the rest float32."""
    out = {}
    for u in interface.uniforms:
        value = values[u.name]
        if u.type == "mat4":
            data = np.asarray(value, np.float32).reshape(-1, 4, 4).transpose(0, 2, 1)
        elif u.type == "int":
            data = np.asarray(value, np.int32)
        else:
            data = np.asarray(value, np.float32)
        if u.count is None and data.size == 0:
            data = np.zeros(u.floats, np.float32)    # GLSL has no zero-length arrays
        out[u.name] = np.ascontiguousarray(data).tobytes()
    return out


class ScenePort:
    """The scene's three passes on a GL 4.3 context (module doc)."""

    def __init__(self, assets, twin=None, shaders=None):
        """shaders: a folder of GLSL files read instead of the shipped ones (same names;
        `refrender port shaders -o DIR` writes a copy to edit); None: the shipped port."""
        from refrender.port.twin import GLTwin

        self.twin = twin if twin is not None else GLTwin()
        self.shaders = None if shaders is None else Path(shaders)
        self.assets = assets
        self.cfg = assets.config
        self.animation = Animation(self.cfg, assets)
        self.textures = {name: self._upload(t) for name, t in assets.textures.items()}
        self._programs = {}
        self._vertex_arrays = {}

    # the CPU side of the original, as refrender computes it (passes.py reads these)
    def time(self, frame: int) -> float:
        return frame * self.cfg.timeStep

    def _upload(self, asset):
        tex = self.twin.texture(asset.target, asset.data, internal_format=asset.internal_format)
        tex.set_parameters(min_filter=asset.min_filter, mag_filter=asset.mag_filter, wrap_s=asset.wrap_s,
                           wrap_t=asset.wrap_t, wrap_r=asset.wrap_r, border_color=asset.border_color)
        return tex

    def program(self, name: str):
        """The compiled twin of SCENE_PROGRAMS[name] (clear error with file and line on failure)."""
        if name not in self._programs:
            import moderngl

            p = SCENE_PROGRAMS[name]
            sizes = {"generators": max(len(self.assets.buffers["bubble_generators"]), 1)}
            sources = {stage: p.glsl_source(stage, sizes, self._read) for stage in STAGES if stage in p.glsl}
            try:
                self._programs[name] = self.twin.ctx.program(
                    vertex_shader=sources["vertex"], fragment_shader=sources["fragment"],
                    geometry_shader=sources.get("geometry"))
            except moderngl.Error as exc:
                for stage, source in sources.items():       # which stage: compile each alone
                    try:
                        self.twin.ctx.program(**_single_stage(stage, source))
                    except moderngl.Error as stage_exc:
                        if "Compiler failed" in str(stage_exc):
                            raise _compile_error(p, stage, source, str(stage_exc), self._where) from None
                raise ShaderCompileError(f"program {name!r} does not link on this GL: "
                                         f"{str(exc).strip().splitlines()[-1]}") from None
        return self._programs[name]

    def _read(self, name: str) -> str:
        if self.shaders is None:
            return read_glsl(name)
        path = self.shaders / name
        try:
            return path.read_text(encoding="utf-8")
        except FileNotFoundError:
            raise UserError(f"{path}: no such GLSL file (the port needs {', '.join(glsl_files())})") from None
        except (OSError, UnicodeDecodeError) as exc:
            raise UserError(f"{path}: cannot read it as UTF-8 text ({exc})") from None

    def _where(self, name: str) -> str:
        return f"refrender/scene/shaders/{name}" if self.shaders is None else str(self.shaders / name)

    def _vertex_array(self, program_name, key, rows, indices, instance_rows=None):
        """A VAO with the rows bound by the program's declared attributes (location i = attribute
        i, in its columns), and the instance rows by its per-instance attributes (the next
        locations, glVertexAttribDivisor 1: moderngl's '/i'), kept for reuse while the buffers
        are the same objects."""
        from refrender.port.twin import PreparedVertexArray

        cache_key = (program_name, key, id(rows), None if indices is None else id(indices),
                     None if instance_rows is None else id(instance_rows))
        if cache_key not in self._vertex_arrays:
            prog = self.program(program_name)
            iface = SCENE_PROGRAMS[program_name].interface
            rows = np.ascontiguousarray(rows, np.float32)
            fmt = " ".join(f"{a.floats}f" for a in iface.attributes)
            pad = rows.shape[1] - iface.n_attribute_floats
            if pad:
                fmt += f" {4 * pad}x"
            vbo = self.twin.ctx.buffer(rows.tobytes())
            ibo = None if indices is None else self.twin.ctx.buffer(np.asarray(indices, np.uint32).tobytes())
            content = [(vbo, fmt, *[a.name for a in iface.attributes])]
            inst = None
            if instance_rows is not None:
                instance_rows = np.ascontiguousarray(instance_rows, np.float32)
                inst = self.twin.ctx.buffer(instance_rows.tobytes())
                content.append((inst, " ".join(f"{a.floats}f" for a in iface.instance_attributes) + "/i",
                                *[a.name for a in iface.instance_attributes]))
            vao = self.twin.ctx.vertex_array(prog, content, index_buffer=ibo, index_element_size=4, skip_errors=True)
            self._vertex_arrays[cache_key] = (PreparedVertexArray(vao, [b for b in (vbo, ibo, inst) if b]), rows,
                                              indices, instance_rows)
        return self._vertex_arrays[cache_key][0]

    def issue(self, fb, call, textures, key):
        """One DrawCall (refrender/scene/frame/driver.py) on the twin: its vertex array (cached
        under ``key``), its uniform block, its textures (GLDevice.draw)."""
        draw = call.draw
        prog = self.program(draw.program)
        vao = self._vertex_array(draw.program, key, call.vertices, call.indices, call.instance_rows)
        ubytes = uniform_bytes(SCENE_PROGRAMS[draw.program].interface, call.uniforms)
        self.twin.draw_arrays(fb, draw.state, prog, _MODES[draw.mode], 0, call.count, attribs=vao,
                              uniforms=ubytes, textures=textures, instance_count=call.instances)

    def bound_textures(self, names, gbuffer=None):
        """A draw row's textures: uploaded bundle textures, or ``gbuffer:<attachment>`` cube maps."""
        return tuple(gbuffer[n.split(":")[1]] if n.startswith("gbuffer:") else self.textures[n] for n in names)

    # --- the passes: the frame driver on the GL device ----------------------------------
    def static_pass(self, size: int, read_back: bool = True) -> dict:
        """The G-buffer: three cube maps rendered face by face (glFramebufferTexture2D), each
        face with its own DEPTH24 buffer. Returns the read-back arrays and keeps the cube
        maps (NEAREST, CLAMP_TO_EDGE) in the result's "textures" for the final pass.
        read_back=False returns only "textures" (tools/bench_scene.py times the draws)."""
        device = run_frame(self, GLDevice(self, 0), Shot(size=int(size)), passes_run=("static",))
        if not read_back:
            return {"textures": device.cubes}
        faces = {k: np.stack([fb.read_color(i) for fb in device.faces]) for i, k in enumerate(GBUFFER_COLORS)}
        faces["depth"] = np.stack([fb.depth for fb in device.faces])
        faces["textures"] = device.cubes
        return faces

    def final_pass(self, gbuffer: dict, frame: int, yaw: float, pitch: float, size: int,
                   terms: int = SF.ALL_TERMS):
        """The lighting pass into a new RGBA8 framebuffer; returns the twin framebuffer."""
        device = GLDevice(self, frame, gbuffer["textures"])
        return run_frame(self, device, Shot(frame, yaw, pitch, int(size)), terms, passes_run=("final",)).window

    def animated_pass(self, fb, gbuffer: dict, frame: int, yaw: float, pitch: float,
                      objects=passes.ANIMATED_OBJECTS):
        """The animated objects blended over fb (the final pass's framebuffer, whose width is the window's size)."""
        device = GLDevice(self, frame, gbuffer["textures"], fb)
        return run_frame(self, device, Shot(frame, yaw, pitch, fb.width), objects=objects,
                         passes_run=("animated",)).window

    def frame(self, gbuffer: dict, frame: int = 0, yaw: float = 0.0, pitch: float = 0.0, size=None,
              terms: int = SF.ALL_TERMS, objects=passes.ANIMATED_OBJECTS) -> np.ndarray:
        """One frame (final pass, then the animated objects) as RGBA8, row 0 = window y 0."""
        size = int(size or gbuffer["depth"].shape[1])
        fb = self.final_pass(gbuffer, frame, yaw, pitch, size, terms)
        if objects:
            self.animated_pass(fb, gbuffer, frame, yaw, pitch, objects)
        return fb.read_color(0)

    def release(self, key):
        """Free the vertex arrays cached under ``key`` (a frame's particle buffers, after their draw)."""
        for cache_key in [k for k in self._vertex_arrays if k[1] == key]:
            prepared = self._vertex_arrays.pop(cache_key)[0]
            prepared.vao.release()
            for b in prepared.buffers:
                b.release()


GBUFFER_COLORS = ("color", "normal", "position")   # the G-buffer's colour attachments, in order


class GLDevice:
    """A real GL (the port's twin, moderngl) as a device of the frame driver
    (refrender/scene/frame/driver.py): the G-buffer's three cube maps and a DEPTH24 buffer
    per face, and the window framebuffer. The scene's programs, uploaded textures and
    vertex arrays are the ScenePort's; a frame's particle buffers are released after their
    draw."""

    def __init__(self, port, frame: int, cubes=None, window=None):
        self.port, self.frame, self.cubes, self.window = port, frame, cubes, window
        self.faces, self.target = [], None

    def static_target(self, size):
        twin = self.port.twin
        self.cubes = {}
        for name, dtype in zip(GBUFFER_COLORS, (np.uint8, np.uint8, np.float32)):
            cube = twin.texture(gl.TEXTURE_CUBE_MAP, np.zeros((6, size, size, 4), dtype))
            cube.set_parameters(min_filter=gl.NEAREST, mag_filter=gl.NEAREST, wrap_s=gl.CLAMP_TO_EDGE,
                                wrap_t=gl.CLAMP_TO_EDGE)
            self.cubes[name] = cube
        self.size = size

    def face_target(self, face):
        self.target = self.port.twin.framebuffer(self.size, self.size,
                                                 colors=[(self.cubes[k], face) for k in GBUFFER_COLORS],
                                                 depth=gl.DEPTH_COMPONENT24)
        self.target.clear(color=passes.FACE_CLEAR_COLOR, depth=passes.FACE_CLEAR_DEPTH)
        self.faces.append(self.target)

    def window_target(self, size):
        self.window = self.port.twin.framebuffer(size, size, colors=[gl.RGBA8], depth=None)
        self.window.clear(color=(0.0, 0.0, 0.0, 0.0))

    def draw(self, call):
        draw = call.draw
        fb = self.target if call.face is not None else self.window
        frame_buffer = draw.vertices.startswith(FRAME_BUFFER) or bool(draw.instance_vertices)
        key = f"{draw.vertices}@{self.frame}" if frame_buffer else draw.vertices
        self.port.issue(fb, call, self.port.bound_textures(draw.textures, self.cubes), key)
        if frame_buffer:
            self.port.release(key)


_PASS_VERTEX = "#version 430 core\nvoid main() { gl_Position = vec4(0.0); }\n"
_PASS_FRAGMENT = "#version 430 core\nout vec4 o;\nvoid main() { o = vec4(0.0); }\n"


def _single_stage(stage, source):
    """Keywords for ctx.program that compile `source` as `stage` with trivial partners."""
    if stage == "vertex":
        return {"vertex_shader": source, "fragment_shader": _PASS_FRAGMENT}
    if stage == "fragment":
        return {"vertex_shader": _PASS_VERTEX, "fragment_shader": source}
    return {"vertex_shader": _PASS_VERTEX, "geometry_shader": source, "fragment_shader": _PASS_FRAGMENT}
