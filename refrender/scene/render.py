"""The scene: assets uploaded as textures, the G-buffer cached, frames rendered (docs/original.md).

    scene = Scene(cfg)                      # builds every asset and uploads it
    img = scene.render(frame=0, yaw=30)     # (size, size, 4) uint8, row 0 = top
    stages = scene.stages(frame=0)          # every pass's output as numpy arrays

The static G-buffer depends on nothing that moves, so it is rendered once per size
and reused for every frame and camera angle, as the original does.
"""

from __future__ import annotations

import numpy as np

from refrender import raster as gl
from refrender.scene.frame import passes
from refrender.scene.frame.animation import Animation
from refrender.scene.generate.assets import build_assets
from refrender.scene.shaders import final as SF



def upload_texture(asset) -> gl.Texture:
    """glTexImage + glTexParameter of one TextureAsset."""
    layers, height, width, _ = asset.data.shape
    tex = gl.Texture(asset.target, width, height,
                     depth=layers if asset.target in (gl.TEXTURE_3D, gl.TEXTURE_2D_ARRAY) else 1,
                     internal_format=asset.internal_format, data=asset.data)
    tex.set_parameters(min_filter=asset.min_filter, mag_filter=asset.mag_filter, wrap_s=asset.wrap_s,
                       wrap_t=asset.wrap_t, wrap_r=asset.wrap_r, border_color=asset.border_color)
    return tex


def to_image(color: np.ndarray) -> np.ndarray:
    """A framebuffer attachment (row 0 = bottom) as an image (row 0 = top)."""
    return np.ascontiguousarray(color[::-1])


class Scene:
    """The underwater skybox for one config."""

    def __init__(self, cfg, assets=None):
        self.cfg = cfg
        self.assets = assets if assets is not None else build_assets(cfg)
        self.textures = {name: upload_texture(a) for name, a in self.assets.textures.items()}
        self.animation = Animation(cfg, self.assets)
        self._gbuffers = {}

    def time(self, frame: int) -> float:
        """Simulated seconds at a frame: frame-indexed, never the wall clock."""
        return frame * self.cfg.timeStep

    def gbuffer(self, size: int | None = None) -> passes.GBuffer:
        size = int(size or self.cfg.winSize)
        if size not in self._gbuffers:
            self._gbuffers[size] = passes.gbuffer_pass(self, size)[0]
        return self._gbuffers[size]

    def render_framebuffer(self, frame=0, yaw=0.0, pitch=0.0, size=None, terms=SF.ALL_TERMS,
                           objects=passes.ANIMATED_OBJECTS) -> gl.Framebuffer:
        size = int(size or self.cfg.winSize)
        g = self.gbuffer(size)
        with gl.overlapped():   # the seaweed is set up while the final pass's tiles run
            fb, _ = passes.final_pass(self, g, frame, yaw, pitch, size, terms)
            if objects:
                passes.animated_pass(self, fb, g, frame, yaw, pitch, objects)
        return fb

    def render(self, frame=0, yaw=0.0, pitch=0.0, size=None, terms=SF.ALL_TERMS,
               objects=passes.ANIMATED_OBJECTS) -> np.ndarray:
        """One frame as an RGBA8 image, row 0 = top."""
        fb = self.render_framebuffer(frame, yaw, pitch, size, terms, objects)
        return to_image(fb.color[0])

    def pixel_history(self, x: int, y: int, frame=0, yaw=0.0, pitch=0.0, size=None) -> dict:
        """Everything that made window pixel (x, y) (y = 0 is the bottom row, image row
        size - 1 - y), step by step with inputs, results and rules: the view direction, the
        cube face and texel, every static fragment there, the G-buffer texel, every final-pass
        term, every animated fragment and blend, the output (docs/explain.md). UserError for
        a pixel outside the window."""
        from refrender.scene.history import pixel_history

        return pixel_history(self, x, y, frame, yaw, pitch, size)

    def events(self, frame=0) -> list[dict]:
        """Every GL command of a frame in submission order, RenderDoc-style (frame/events.py)."""
        from refrender.scene.frame.events import frame_events

        return frame_events(self, frame)

    def after_event(self, event: int, frame=0, yaw=0.0, pitch=0.0, size=None) -> dict:
        """The targets of event `event` as they stood after it (frame/events.py)."""
        from refrender.scene.frame.events import after_event

        return after_event(self, event, frame, yaw, pitch, size)

    def stages(self, frame=0, yaw=0.0, pitch=0.0, size=None) -> dict[str, np.ndarray]:
        """Every pass's output, for teaching views and stage-by-stage diffs against a GPU port.

        Keys: the stage names of refrender/scene/stages.py, in its order: gbuffer/color,
        /normal, /position, /depth (the six cube faces, GL layout), then window images
        (row 0 = top, RGBA8) of final/<term> (the final pass with some terms on),
        animated/<object> (one object over the final pass) and frame.
        """
        from refrender.scene.stages import STAGES

        arrays = self.gbuffer(size).arrays()
        return {s.name: arrays[s.attachment] if s.kind == "gbuffer" else
                self.render(frame, yaw, pitch, size, s.terms, objects=s.objects) for s in STAGES}
