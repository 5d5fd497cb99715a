"""The frame's draw table and each pass's uniform values (docs/scene.md, "Frame structure").

Every draw of a frame is a row of DRAWS (pass, object, program, mesh, mode, instances,
GL state, textures, fog keyword), in submission order; the frame driver
(frame/driver.py) walks it on every device, the raster passes (frame/passes.py) among
them, and the asset bundle exports the same table, so a GPU port can be data-driven
(docs/assets.md, "Draws"). The uniform values are computed here once for every device:
the static programs' per cube face, the final pass's, the animated programs'.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from refrender import raster as gl
from refrender.scene.frame.camera import cube_face_view, model_view, perspective, view_from_model_view
from refrender.scene.shaders import final as SF
from refrender.scene.shaders.programs import BLEND_STATE, FINAL_STATE, GBUFFER_STATE, SPRITE_STATE


@dataclass(frozen=True)
class Draw:
    """One draw call of a frame. `vertices` / `indices` name a buffer of the asset bundle
    (or, for 'frame:...', of the frame's animation state); `instances` is 1 or the config
    keyword that gives the count; `textures` name bundle textures or G-buffer attachments
    ('gbuffer:color' ...), in the program's sampler order; `fog` the config keyword of the
    animated programs' uniform fogDistance; `camera` (yaw, pitch), for an animated object, a
    view in which it shows: its golden case animated/<object> (refrender/scene/golden_cases.py);
    `enabled_by`, for an object off by default (the original's future work), the config keyword
    whose value 0 turns it off: its golden case is drawn with the extended config;
    `instance_vertices`, a buffer of per-instance attribute rows (glVertexAttribDivisor 1,
    GL 4.3 §10.3.4: row i feeds instance i), or None."""
    pass_name: str
    object: str
    program: str
    mode: int
    vertices: str
    indices: str | None
    instances: object
    state: gl.State
    textures: tuple
    fog: str | None = None
    camera: tuple | None = None
    enabled_by: str | None = None
    instance_vertices: str | None = None


STATIC_TEXTURES = ("sand", "green", "rock", "rock_offsets")
DRAWS = (
    Draw("static", "sea", "sea", gl.TRIANGLES, "sea_vertices", "sea_indices", 1, GBUFFER_STATE, STATIC_TEXTURES),
    Draw("static", "sand", "sand", gl.TRIANGLES, "sand_vertices", "sand_indices", 1, GBUFFER_STATE,
         STATIC_TEXTURES),
    Draw("static", "rocks", "rock", gl.TRIANGLES, "rock_vertices", "rock_indices", "rocksNum", GBUFFER_STATE,
         STATIC_TEXTURES),
    Draw("final", "final", "final", gl.TRIANGLES, "full_screen_quad", None, 1, FINAL_STATE,
         ("gbuffer:color", "gbuffer:normal", "gbuffer:position", "caustics")),
    Draw("animated", "seaweed", "seaweed", gl.TRIANGLES, "seaweed_vertices", "seaweed_indices", 1,
         BLEND_STATE, ("seaweed", "gbuffer:position"), fog="swFogPos", camera=(0.0, -20.0)),
    Draw("animated", "bubbles", "bubble", gl.POINTS, "frame:bubbles", None, "bGenNum", BLEND_STATE,
         ("bubble", "gbuffer:position"), fog="srFog", camera=(0.0, -10.0)),
    Draw("animated", "rays", "ray", gl.POINTS, "frame:rays", None, 1, BLEND_STATE, ("ray", "gbuffer:position"),
         fog="srFog", camera=(0.0, 40.0)),
    Draw("animated", "fish", "fish", gl.TRIANGLES, "fish_quad", None, "fishCount", BLEND_STATE,
         ("fish", "gbuffer:position"), fog="srFog", camera=(0.0, -5.0), enabled_by="fishCount",
         instance_vertices="frame:fish"),
    Draw("animated", "snow", "snow", gl.POINTS, "frame:snow", None, 1, SPRITE_STATE, ("snow", "gbuffer:position"),
         fog="srFog", camera=(0.0, -10.0), enabled_by="snowCount"),
)


def draws(pass_name: str) -> list[Draw]:
    return [d for d in DRAWS if d.pass_name == pass_name]


def instance_count(draw: Draw, cfg) -> int:
    return draw.instances if isinstance(draw.instances, int) else getattr(cfg, draw.instances)


# --- uniforms ------------------------------------------------------------------------------

def clip_shift(clip_offset) -> np.ndarray:
    """The matrix that moves clip-space geometry by (dx, dy) window pixels of a size-N
    viewport: x_clip += dx * 2/N * w (clip_offset = (dx * 2/N, dy * 2/N)). Identity for None.
    Only refrender.port.variants uses it, to render the reference with its geometry
    displaced by a sub-pixel distance (docs/porting.md, "The envelope")."""
    m = np.eye(4)
    if clip_offset is not None:
        m[0, 3], m[1, 3] = clip_offset
    return m


def face_uniforms(face: int, cfg, clip_offset=None) -> dict:
    """The static programs' uniforms for one cube face: vp = f32(P @ V_face) (float64 product)."""
    vp = perspective() @ cube_face_view(face)
    return {"vp": vp if clip_offset is None else clip_shift(clip_offset) @ vp, "seaColor": cfg.seaColor}


def light_direction(cfg) -> np.ndarray:
    """normalize(lightDir), toward the sun, in float64 (uniforms round it to float32)."""
    light = np.asarray(cfg.lightDir, np.float64)
    return light / np.sqrt(light @ light)


def caustics_time(scene, frame: int) -> np.float32:
    """T = f32(frame * timeStep) * f32(causticSpeed): the product of the two float32 values."""
    return np.float32(scene.time(frame)) * np.float32(scene.cfg.causticSpeed)


def final_uniform_values(scene, frame: int, yaw: float, pitch: float, size: int, terms: int) -> dict:
    cfg = scene.cfg
    return {"mv": model_view(yaw, pitch), "size": (size, size), "lightDir": light_direction(cfg),
            "lightColor": cfg.lightColor, "seaColor": cfg.seaColor, "ambient": cfg.ambient,
            "stretch": cfg.stretch, "time": caustics_time(scene, frame), "fogDistance": cfg.srFog,
            "waterLevel": cfg.wLvlHeight, "surfaceLimit": cfg.surfaceLimit,
            "causticStrength": cfg.causticStrength, "surfaceColor": cfg.surfaceColor,
            "surfaceStretch": cfg.surfaceStretch, "terms": terms}


def final_uniforms(scene, frame: int, yaw: float, pitch: float, size: int, terms: int) -> np.ndarray:
    return SF.INTERFACE.pack_uniforms(final_uniform_values(scene, frame, yaw, pitch, size, terms))


ANIMATED_OBJECTS = tuple(d.object for d in DRAWS if d.pass_name == "animated")   # seaweed ... fish, snow


def animated_uniform_values(scene, frame_state, yaw: float, pitch: float, fog_distance: float, size: int,
                            clip_offset=None) -> dict:
    """vp, view, projection, mv in float64, each rounded once; light = view @ (normalize(lightDir)
    * rayLength, 0) in float64; pointScale = snowSize * P[1][1] * size / 2 in float64 (a flake's
    diameter in pixels at w = 1, for a size x size window). clip_offset: see clip_shift (it
    moves vp and projection)."""
    cfg = scene.cfg
    mv = model_view(yaw, pitch)
    view = view_from_model_view(mv)
    proj = perspective() if clip_offset is None else clip_shift(clip_offset) @ perspective()
    light = light_direction(cfg) * cfg.rayLength
    return {"vp": proj @ view, "view": view, "projection": proj, "mv": mv, "seaColor": cfg.seaColor,
            "fogDistance": fog_distance, "sway": frame_state.sway, "light": view @ np.array([*light, 0.0]),
            "pointScale": float(cfg.snowSize) * perspective()[1, 1] * int(size) / 2.0,
            "generators": scene.assets.buffers["bubble_generators"]}


def fog_distance(cfg, draw: Draw):
    """The fog distance an animated draw is drawn with (its uniform fogDistance): the config's
    value of the draw row's fog keyword, as the config holds it."""
    return getattr(cfg, draw.fog)
