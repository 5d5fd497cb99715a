"""`refrender compare`: a port's run folder against refrender, stage by stage.

    run = read_run(folder)                                   # refrender.port.layout
    outcome = compare_run(run, load_profile("gpu"))
    outcome.passed, outcome.results, outcome.summary()       # summary(): the JSON beside the report

refrender renders the same stages from run.json's config, size, frame and camera (its
images are deterministic, so this is what the stored goldens hold where they match);
with a profile's raster rule it also renders the variants of refrender.port.variants.
"""

from __future__ import annotations

import shlex
from dataclasses import dataclass, field

from refrender.port import intervals, layout, variants
from refrender.port.judge import judge
from refrender.port.run import reference_stages, scene_for
from refrender.scene.frame.driver import Shot

SUMMARY_FORMAT, SUMMARY_VERSION = "refrender-compare", 1


@dataclass
class Outcome:
    run: object
    profile: object
    results: list
    reference: dict
    snap_shift_px: float | None
    commands: dict = field(default_factory=dict)
    snap_distance_px: float | None = None   # delta: how far a port's snapped vertex may lie from refrender's

    @property
    def passed(self) -> bool:
        return all(r.passed for r in self.results)

    def failing(self) -> list[str]:
        return [r.stage.name for r in self.results if not r.passed]

    def summary(self) -> dict:
        from refrender.provenance import provenance

        run = self.run
        return {"format": SUMMARY_FORMAT, "version": SUMMARY_VERSION, "verdict": "pass" if self.passed else "fail",
                "failing_stages": self.failing(), "profile": self.profile.describe(),
                "snap_shift_px": self.snap_shift_px, "snap_distance_px": self.snap_distance_px,
                "run": {"folder": str(run.folder), "size": run.size, "frame": run.frame,
                        "camera": {"yaw": run.yaw, "pitch": run.pitch}, "gl": run.meta["gl"],
                        "port": run.meta.get("port"), "command": run.meta.get("command"),
                        "provenance": run.meta.get("provenance")},
                "refrender": provenance(run.cfg, size=run.size, frame=run.frame, yaw=run.yaw, pitch=run.pitch),
                "commands": self.commands,
                "stages": [{"name": r.stage.name, "file": layout.stage_file(r.stage), "format": r.stage.fmt, "passed": r.passed,
                            **r.figures} for r in self.results]}


def compare_run(run, profile, select=None, advance=None) -> Outcome:
    """Render refrender's side of every selected stage (and the raster variants the profile
    asks for) and judge each stage of `run` against it."""
    select = select or [layout.STAGES[name] for name in run.arrays]
    scene = scene_for(run.cfg)
    shot = Shot(run.frame, run.yaw, run.pitch, run.size)
    ref = reference_stages(scene, shot, select, advance=advance)
    bits = run.meta["gl"].get("GL_SUBPIXEL_BITS")
    cands = variants.candidates(scene, shot, select, profile, bits, advance,
                                port_arrays=run.arrays)
    shift = profile.snap_shift(bits) if profile.raster else None
    reach = variants.reach(shift, profile.grid) if shift else 0.0
    far = variants.farthest(profile, bits) if shift else 0.0
    results = [judge(stage, ref[stage.name], run.arrays[stage.name], profile, cands.get(stage.name, ()), reach, far)
               for stage in select]
    delta = variants.snap_distance(profile, bits) if shift else None
    return Outcome(run, profile, results, ref, shift, snap_distance_px=delta)


def reproduce_commands(run, profile_spec: str, report: str | None, stage_patterns=None) -> dict:
    """The commands that make this comparison again: the port run (run.json's own command,
    when it has one) and refrender compare."""
    compare = ["refrender", "compare", str(run.folder), "--profile", profile_spec]
    if stage_patterns:
        compare += ["--stages", ",".join(stage_patterns)]
    if report:
        compare += ["--report", report]
    return {"port": run.meta.get("command"), "compare": shlex.join(compare)}


def stage_work(select, profile, port_subpixel_bits=None, port_gbuffer=True) -> int:
    """How many progress steps compare_run makes (for refrender.progress.Progress): one per
    pass that refrender renders (variants.candidates says which)."""
    faces = any(s.is_face for s in select)
    images = sum(1 for s in select if not s.is_face)
    animated = sum(1 for s in select if s.objects)
    steps = 1 + images                                     # refrender's own stages
    if not profile.raster:
        return steps
    bits = port_subpixel_bits
    renders = len(variants.sample_points(profile.snap_shift(bits), variants.snap_distance(profile, bits),
                                         profile.grid)) + 2    # sample points, grown and shrunk coverage
    steps += renders * (int(faces) + (1 + images if images else 0))
    steps += int(faces)                                    # sand and rocks apart (depth ties)
    if images:
        objects = len({obj for s in select for obj in s.objects})
        # the stand-ins (4 per stage); the blended layers' renders (per object, intervals.object_layers)
        steps += 4 * animated + (intervals.RENDERS + renders - 2) * objects if profile.texel_radius else 0
        steps += (1 + images) * (4 + int(port_gbuffer))    # texel borders, the port's G-buffer
    return steps
