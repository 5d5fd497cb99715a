"""The scene's golden suite as data: which cases tests/golden holds and how each is rendered.

One ``GoldenCase`` per golden: the G-buffer's attachments (cube crosses, and the position
and depth arrays), each final-pass term alone, each animated object over the final pass,
and whole frames at two cameras and two frames. ``render_case(scene, case)`` gives what
``golden.check`` takes (image and arrays); ``case_params(cfg, case)`` the params the
manifest records, enough to reproduce the case by hand:

    Scene(Config(**params["config"])).render(size=..., frame=..., yaw=..., pitch=..., terms=...)

tests/scene/test_scene_golden.py checks every case of ``suite_cases(48)``, in this process
or, with ``--golden-dask SPEC``, rendered as tasks on the executor
(refrender.distributed.goldens): the same function renders a case either way.
"""

from __future__ import annotations

from dataclasses import dataclass

from refrender.golden.store import make_case_id
from refrender.scene.frame.draws import ANIMATED_OBJECTS, draws
from refrender.scene.shaders import final as SF
from refrender.scene.stages import of_kind

GBUFFER_VIEWS = ("color", "normal", "position-depth")
# Each final-pass term alone, as its stage final/<term> (refrender/scene/stages.py) draws it,
# at TERM_CAMERA (yaw, pitch) or its own: the surface needs an upward view. final/all is in
# every frame case.
TERM_CAMERA = (0.0, -15.0)
TERM_CAMERAS = {"surface": (0.0, 40.0)}
# (object, camera): each animated object over the final pass, from the camera of its draw row
# (refrender/scene/frame/draws.py), a view in which it shows; an object off by default (its row's
# enabled_by) is drawn with the extended config instead (EXTENDED_ANIMATED).
ANIMATED = tuple((d.object, d.camera) for d in draws("animated") if d.enabled_by is None)
EXTENDED_ANIMATED = tuple((d.object, d.camera) for d in draws("animated") if d.enabled_by is not None)
FRAME_NUMBERS = (0, 30)
FRAME_CAMERAS = ((0.0, -15.0), (120.0, 30.0))
TERMS_FRAME = 10  # the frame of the final-term and animated-object cases


@dataclass(frozen=True)
class GoldenCase:
    """One golden: suite "gbuffer", "final", "animated" or "frame"; name is the G-buffer view,
    the term or the object (None for frames); config: "default" (the shipped config) or
    "extended" (examples/extended.cfg in a clone: the original's future work, EXTENDED_CONFIG),
    whose ids begin with "extended-"."""

    suite: str
    name: str | None
    size: int
    frame: int = 0
    yaw: float = 0.0
    pitch: float = 0.0
    terms: int = SF.ALL_TERMS
    config: str = "default"

    @property
    def id(self) -> str:
        """The manifest's case id, e.g. final/lit__frame-10__yaw-0__pitch--15__size-48, or
        extended-frame/frame-0__yaw-0__pitch--15__size-48."""
        suite = self.suite if self.config == "default" else f"{self.config}-{self.suite}"
        if self.suite == "gbuffer":
            return make_case_id(suite, self.name, size=self.size)
        return make_case_id(suite, self.name, frame=self.frame, yaw=int(self.yaw), pitch=int(self.pitch),
                            size=self.size)

    @property
    def objects(self) -> tuple:
        """The animated objects drawn over the final pass."""
        if self.suite == "frame":
            return ANIMATED_OBJECTS
        return (self.name,) if self.suite == "animated" else ()


EXTENDED_CONFIG = "examples/extended.cfg"   # the extended cases' config, relative to a clone's root


def extended_cases(size: int) -> list[GoldenCase]:
    """The cases of the extended config (currents, a reef, spire rocks, marine snow:
    docs/original.md section 7): its G-buffer's positions and depths, each object that is off
    by default over the final pass, and whole frames at the frame cases' cameras and frames.
    The default config's cases (suite_cases) stay the original's."""
    return [GoldenCase("gbuffer", "position-depth", size, config="extended"),
            *(GoldenCase("animated", obj, size, TERMS_FRAME, yaw, pitch, config="extended")
              for obj, (yaw, pitch) in EXTENDED_ANIMATED),
            *_frame_cases(size, "extended")]


def _frame_cases(size: int, config: str) -> list[GoldenCase]:
    """Whole frames at FRAME_CAMERAS and FRAME_NUMBERS."""
    return [GoldenCase("frame", None, size, frame, yaw, pitch, config=config)
            for yaw, pitch in FRAME_CAMERAS for frame in FRAME_NUMBERS]


def suite_cases(size: int) -> list[GoldenCase]:
    """Every case of the scene's golden suite at one size, in the suite's order."""
    cases = [GoldenCase("gbuffer", view, size) for view in GBUFFER_VIEWS]
    cases += [GoldenCase("final", s.item, size, TERMS_FRAME, *TERM_CAMERAS.get(s.item, TERM_CAMERA), s.terms)
              for s in of_kind("final") if s.item != "all"]
    cases += [GoldenCase("animated", obj, size, TERMS_FRAME, yaw, pitch) for obj, (yaw, pitch) in ANIMATED]
    cases += _frame_cases(size, "default")
    return cases


def render_case(scene, case: GoldenCase) -> dict:
    """{"image": RGBA8 row 0 = top, or None; "arrays": {name: array}} of one case, rendered by
    a Scene whose config has winSize == case.size."""
    from refrender.scene.output import cube_cross

    if scene.cfg.winSize != case.size:
        raise ValueError(f"golden case {case.id}: the Scene renders {scene.cfg.winSize} px, the case {case.size}")
    if case.suite == "gbuffer":
        a = scene.gbuffer().arrays()
        if case.name == "position-depth":
            return {"image": None, "arrays": {"position": a["position"], "depth": a["depth"]}}
        return {"image": cube_cross(a[case.name]), "arrays": {}}
    image = scene.render(frame=case.frame, yaw=case.yaw, pitch=case.pitch, terms=case.terms, objects=case.objects)
    return {"image": image, "arrays": {}}


def case_params(cfg, case: GoldenCase) -> dict:
    """The manifest's params of a case: the full effective config and every render parameter."""
    from refrender.provenance import config_dict

    params = {"size": case.size, "config": config_dict(cfg), "config_digest": cfg.digest()}
    if case.suite == "gbuffer":
        return params
    params.update(frame=case.frame, yaw=case.yaw, pitch=case.pitch)
    if case.suite == "final":
        params["terms"] = case.terms
    elif case.suite == "animated":
        params["objects"] = case.name
    return params
