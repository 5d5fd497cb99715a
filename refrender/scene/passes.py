"""The skybox's passes on refrender.raster (SCENE.md sections 4 and 5).

    gbuffer_pass   sea, sand and rocks into the six faces of the cube-map G-buffer
                   (albedo RGBA8, normal RGBA8, position RGBA32F, depth DEPTH24, LEQUAL)
    final_pass     one full-screen quad: ComputeVector, G-buffer lookups, lighting,
                   caustics, water surface, fog
    animated_pass  seaweed, bubbles, sun rays, blended (SRC_ALPHA, ONE_MINUS_SRC_ALPHA)

Each returns numpy arrays (through raster.Framebuffer / raster.Texture), so every
pass can be looked at, tested and diffed against a GPU port on its own.
"""

from __future__ import annotations

import numpy as np

from refrender import raster as gl
from refrender.scene import shaders_animated as SA
from refrender.scene import shaders_final as SF
from refrender.scene import shaders_static as SS
from refrender.scene.camera import cube_face_view, model_view, perspective, view_from_model_view
from refrender.scene.glsl import pack_mat4

# --- programs (built once; numba specialises the pipeline for each) ------------------------

_STATIC_INTERP = (gl.SMOOTH,) * SS.N_VARYINGS
SEA_PROGRAM = gl.Program(SS.terrain_vertex, SS.sea_fragment, n_vs_out=SS.N_VARYINGS,
                         interpolation=_STATIC_INTERP, n_outputs=3)
SAND_PROGRAM = gl.Program(SS.terrain_vertex, SS.sand_fragment, n_vs_out=SS.N_VARYINGS,
                          interpolation=_STATIC_INTERP, n_outputs=3)
ROCK_PROGRAM = gl.Program(SS.rock_vertex, SS.rock_fragment, n_vs_out=SS.N_VARYINGS,
                          interpolation=_STATIC_INTERP, n_outputs=3)
FINAL_PROGRAM = gl.Program(SF.final_vertex, SF.final_fragment, n_vs_out=0, n_outputs=1)
SEAWEED_PROGRAM = gl.Program(SA.seaweed_vertex, SA.seaweed_fragment, n_vs_out=5, n_outputs=1)
BUBBLE_PROGRAM = gl.Program(SA.bubble_vertex, SA.bubble_fragment, geometry=SA.bubble_geometry,
                            n_vs_out=4, n_gs_out=5, gs_max_vertices=4,
                            interpolation=(gl.SMOOTH, gl.SMOOTH, gl.FLAT, gl.FLAT, gl.FLAT),
                            n_outputs=1)
RAY_PROGRAM = gl.Program(SA.ray_vertex, SA.ray_fragment, geometry=SA.ray_geometry,
                         n_vs_out=1, n_gs_out=6, gs_max_vertices=4, n_outputs=1)

GBUFFER_STATE = gl.State(depth_test=True, depth_func=gl.LEQUAL)
FINAL_STATE = gl.State()
BLEND_STATE = gl.State(blend=True, blend_src=gl.SRC_ALPHA, blend_dst=gl.ONE_MINUS_SRC_ALPHA)


def _face_uniforms(face: int, sea) -> np.ndarray:
    u = np.zeros(SS.N_UNIFORMS, np.float32)
    u[SS.U_VP:SS.U_VP + 16] = pack_mat4(perspective() @ cube_face_view(face))
    u[SS.U_SEA:SS.U_SEA + 3] = sea
    return u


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


def gbuffer_pass(scene, size: int, trace=None) -> GBuffer:
    """Render sea, sand and rocks into the six faces (glFramebufferTexture2D per face).

    trace=(face, x, y) records every fragment that reached that texel, per draw, in
    ``g.history`` (a list of (draw, fragments), raster's pixel-trace records)."""
    g = GBuffer(size)
    g.history = []
    a = scene.assets.buffers
    tex = scene.textures
    textures = (tex["sand"].handle(), tex["green"].handle(), tex["rock"].handle(),
                tex["rock_offsets"].handle())
    sea = scene.cfg.seaColor
    sea_cube = SS.sea_cube()
    for face in range(6):
        fb = gl.Framebuffer(size, size, colors=[g.color.storage[face], g.normal.storage[face],
                                                g.position.storage[face]], depth=g.depth[face])
        fb.clear(color=(0.0, 0.0, 0.0, 0.0), depth=1.0)
        u = _face_uniforms(face, sea)
        t = tuple(trace[1:]) if trace is not None and trace[0] == face else None
        records = [("sea", gl.draw_arrays(fb, GBUFFER_STATE, SEA_PROGRAM, gl.TRIANGLES, 0, len(sea_cube),
                                          attribs=sea_cube, uniforms=u, textures=textures, trace=t)),
                   ("sand", gl.draw_elements(fb, GBUFFER_STATE, SAND_PROGRAM, gl.TRIANGLES, a["sand_indices"],
                                             attribs=a["sand_vertices"], uniforms=u, textures=textures,
                                             trace=t))]
        if scene.cfg.rocksNum > 0:  # (the offsets texture keeps 1 texel when rocksNum is 0)
            records.append(("rocks", gl.draw_elements(
                fb, GBUFFER_STATE, ROCK_PROGRAM, gl.TRIANGLES, a["rock_indices"], attribs=a["rock_vertices"],
                uniforms=u, textures=textures, instance_count=scene.cfg.rocksNum, trace=t)))
        if t is not None:
            g.history = records
    return g


def light_direction(cfg) -> np.ndarray:
    """normalize(lightDir), toward the sun (float64; uniforms round it to float32)."""
    light = np.asarray(cfg.lightDir, np.float64)
    return light / np.sqrt(light @ light)


def final_uniforms(scene, frame: int, yaw: float, pitch: float, size: int, terms: int) -> np.ndarray:
    cfg = scene.cfg
    u = np.zeros(SF.N_UNIFORMS, np.float32)
    u[SF.U_MV:SF.U_MV + 16] = pack_mat4(model_view(yaw, pitch))
    u[SF.U_SIZE:SF.U_SIZE + 2] = size
    u[SF.U_LIGHT_DIR:SF.U_LIGHT_DIR + 3] = light_direction(cfg)
    u[SF.U_LIGHT_COLOR:SF.U_LIGHT_COLOR + 3] = cfg.lightColor
    u[SF.U_SEA:SF.U_SEA + 3] = cfg.seaColor
    u[SF.U_AMBIENT] = cfg.ambient
    u[SF.U_STRETCH] = cfg.stretch
    u[SF.U_TIME] = np.float32(scene.time(frame)) * np.float32(cfg.causticSpeed)
    u[SF.U_FOG] = cfg.srFog
    u[SF.U_WATER] = cfg.wLvlHeight
    u[SF.U_SURFACE_LIMIT] = cfg.surfaceLimit
    u[SF.U_CAUSTICS] = cfg.causticStrength
    u[SF.U_SURFACE_COLOR:SF.U_SURFACE_COLOR + 3] = cfg.surfaceColor
    u[SF.U_SURFACE_STRETCH] = cfg.surfaceStretch
    u[SF.U_FLAGS] = terms
    return u


def final_pass(scene, gbuffer: GBuffer, frame: int, yaw: float, pitch: float, size: int,
               terms: int = SF.ALL_TERMS, trace=None) -> gl.Framebuffer:
    """The lighting pass into a size x size RGBA8 framebuffer (no depth buffer).
    trace=(x, y): the fragments of that pixel go to ``fb.history``."""
    fb = gl.Framebuffer(size, size, colors=[gl.RGBA8], depth=None)
    textures = (gbuffer.color.handle(), gbuffer.normal.handle(), gbuffer.position.handle(),
                scene.textures["caustics"].handle())
    u = final_uniforms(scene, frame, yaw, pitch, size, terms)
    fb.history = [("final", gl.draw_arrays(fb, FINAL_STATE, FINAL_PROGRAM, gl.TRIANGLES, 0, 6,
                                           attribs=SF.FULL_SCREEN_QUAD, uniforms=u, textures=textures,
                                           trace=trace))]
    return fb


ANIMATED_OBJECTS = ("seaweed", "bubbles", "rays")


def animated_uniforms(scene, frame: int, yaw: float, pitch: float) -> np.ndarray:
    cfg = scene.cfg
    gens = scene.assets.buffers["bubble_generators"]
    u = np.zeros(SA.N_FIXED_UNIFORMS + 3 * len(gens), np.float32)
    mv = model_view(yaw, pitch)
    view = view_from_model_view(mv)
    proj = perspective()
    u[SA.U_VP:SA.U_VP + 16] = pack_mat4(proj @ view)
    u[SA.U_V:SA.U_V + 16] = pack_mat4(view)
    u[SA.U_P:SA.U_P + 16] = pack_mat4(proj)
    u[SA.U_MV:SA.U_MV + 16] = pack_mat4(mv)
    u[SA.U_SEA:SA.U_SEA + 3] = cfg.seaColor
    light = light_direction(cfg) * cfg.rayLength
    u[SA.U_LIGHT:SA.U_LIGHT + 4] = view.astype(np.float64) @ np.array([*light, 0.0])
    u[SA.U_GENERATORS:] = gens.reshape(-1)
    return u


def animated_pass(scene, fb: gl.Framebuffer, gbuffer: GBuffer, frame: int, yaw: float,
                  pitch: float, objects=ANIMATED_OBJECTS, trace=None) -> gl.Framebuffer:
    """Seaweed, then bubbles, then rays, each back to front, blended over ``fb`` (docs/scene.md).
    trace=(x, y): each draw's fragments of that pixel are appended to ``fb.history``."""
    if not hasattr(fb, "history"):
        fb.history = []
    cfg = scene.cfg
    state = scene.animation.at(frame)
    u = animated_uniforms(scene, frame, yaw, pitch)
    gpos = gbuffer.position.handle()
    tex = scene.textures
    a = scene.assets.buffers
    if "seaweed" in objects and len(scene.seaweed_indices):
        u[SA.U_FOG] = cfg.swFogPos
        u[SA.U_SWAY:SA.U_SWAY + 2] = state.sway
        fb.history.append(("seaweed", gl.draw_elements(
            fb, BLEND_STATE, SEAWEED_PROGRAM, gl.TRIANGLES, scene.seaweed_indices,
            attribs=a["seaweed_vertices"], uniforms=u, textures=(tex["seaweed"].handle(), gpos),
            trace=trace)))
    if "bubbles" in objects and len(state.bubbles) and cfg.bGenNum > 0:
        u[SA.U_FOG] = cfg.srFog
        fb.history.append(("bubbles", gl.draw_arrays(
            fb, BLEND_STATE, BUBBLE_PROGRAM, gl.POINTS, 0, len(state.bubbles), attribs=state.bubbles,
            uniforms=u, textures=(tex["bubble"].handle(), gpos), instance_count=cfg.bGenNum,
            trace=trace)))
    if "rays" in objects and len(state.rays):
        fb.history.append(("rays", gl.draw_arrays(
            fb, BLEND_STATE, RAY_PROGRAM, gl.POINTS, 0, len(state.rays), attribs=state.rays,
            uniforms=u, textures=(tex["ray"].handle(), gpos), trace=trace)))
    return fb
