"""How small a wrong port does the gpu profile still catch: a script, not a test.

    python tools/sensitivity.py [--sizes 48,80,256] [--families NAME,...] [--work DIR]
                                [--correct RUN ...] > sensitivity.json

For each family of deliberately wrong port below (an edit of the shipped GLSL port, most
with a magnitude), at each size, frame 10, pitch -15: `refrender port shaders` once, a copy
of it edited, `refrender port run --shaders` on this machine's GL, run.json's
GL_SUBPIXEL_BITS set to 4 (GL 4.3's minimum: the loosest the gpu profile ever judges), then
`refrender compare --profile gpu --report`. Each family's ladder is walked from the smallest
magnitude up and stops at the first one caught (exit status 1). The unedited port is run and
judged the same way first, at every size: the wrong ports' baseline.

--correct RUN ...: run folders of correct ports, judged as they stand (their own
GL_SUBPIXEL_BITS); with the unedited port's runs they give the judge's false-alarm margin:
per stage the largest |bias| (the mean of port - refrender over the tight values, the
largest of the channels) and the largest failed_partial / partial_budget.

Prints one JSON object (progress on stderr): per family and size every magnitude tried,
its verdict, the smallest caught, and per failing stage why it failed (tight failures,
the partial budget, the bias test), from the compare report's JSON `stages[*]`.

Run it with the checkout's refrender first on the path, e.g.
    PYTHONPATH=. .venv/bin/python tools/sensitivity.py --correct runs/*/ > sensitivity.json
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

FRAME, YAW, PITCH = 10, 0.0, -15.0
SUBPIXEL_BITS = 4               # GL 4.3's minimum GL_SUBPIXEL_BITS (what SwiftShader reports)
PERCENT = (0.01, 0.02, 0.05, 0.10, 0.20)

# The GLSL the edits below rely on (checked to occur exactly once in its file of `port shaders`).
FOG = "clamp(distance / fogDistance, 0.0, 1.0)"
AMBIENT = "c = albedo * ambient;"
DIFFUSE = "c = c + albedo * lightColor * ndl;"
CAUSTIC_K = "float k = causticsTriplanar(p.xyz, n) * causticStrength;"
CAUSTIC_IF = "if ((terms & CAUSTICS) != 0 && ndl > 0.0) {"
CAUSTIC_ADD = "c = c + albedo * lightColor * k;"
SAND = "vec4 sand = texture(sandTex, vUV);"
NORMAL = "fragNormal = vec4(vNormal * 0.5 + 0.5, w);"
MAIN = "void main() {"
BUBBLE_CENTRE = "            gCentre = vCentre[0];\n"
BUBBLE_OUT = "    fragColor = c;\n"


def _scale(m: float) -> str:
    """1 + m as a GLSL float literal."""
    return repr(1.0 + m)


@dataclass(frozen=True)
class Family:
    what: str
    edits: object                       # m -> [(file, old, new)]: each old occurs exactly once
    ladder: tuple = (None,)             # magnitudes, smallest first; (None,) = no magnitude
    label: object = None                # m -> text for the table
    reverse_rays: bool = False          # the per-frame ray buffer drawn in reverse (not GLSL)


def _percent(m):
    return f"{100 * m:g}%"


def scaled(what, file, old, new, ladder=PERCENT) -> Family:
    """A family that scales one quantity by 1 + m: `new` is `old` with {s} for the factor."""
    return Family(what, lambda m: [(file, old, new.format(s=_scale(m)))], ladder, _percent)


FAMILIES = {
    "fog-strength": scaled("fog.glsl: the fog factor distance / fogDistance scaled by 1 + m (final and animated passes)",
                           "fog.glsl", FOG, "clamp(distance / fogDistance * {s}, 0.0, 1.0)"),
    "ambient": scaled("final.frag: the ambient term albedo * ambient scaled by 1 + m",
                      "final.frag", AMBIENT, "c = albedo * (ambient * {s});"),
    "light-colour": scaled("final.frag: lightColor scaled by 1 + m in the diffuse term only (not in the caustics)",
                           "final.frag", DIFFUSE, "c = c + albedo * (lightColor * {s}) * ndl;"),
    "caustics-strength": scaled("final.frag: causticStrength scaled by 1 + m", "final.frag", CAUSTIC_K,
                                "float k = causticsTriplanar(p.xyz, n) * (causticStrength * {s});",
                                (0.05, 0.10, 0.20, 0.50)),
    "sand-texel-offset": Family(
        "sand.frag: the sand texture (not the green patches) looked up at vUV + m / textureSize(sandTex, 0) "
        "along s and t (m texels; the size is the config's texSize, 256)",
        lambda m: [("sand.frag", SAND, f"vec4 sand = texture(sandTex, vUV + vec2({m!r}) / vec2(textureSize(sandTex, 0)));")],
        (0.125, 0.25, 0.5, 1.0, 2.0), lambda m: f"{m:g} texel"),
    "renormalised-normals": Family(
        "gbuffer.glsl: the G-buffer normal renormalised on sand and rocks (the sea's zero normal left alone), "
        "as tests/port/test_wrong_ports.py",
        lambda m: [("gbuffer.glsl", NORMAL,
                    "fragNormal = vec4((w > 0.0 ? normalize(vNormal) : vNormal) * 0.5 + 0.5, w);")]),
    "rays-reversed": Family(
        "the rays drawn near to far: the per-frame ray buffer (CPU side, Animation.at sorts it far to near) "
        "reversed before the port uploads it; the GLSL is unedited",
        lambda m: [], reverse_rays=True),
    "bubble-fog-fragment": Family(
        "bubble.geom/.frag: the bubbles' fog distance from the fragment's own world position (the quad corner "
        "vCentre + mv * (cx, cy, 0, 0) * vSize, interpolated) instead of the centre; the discard test keeps the centre",
        lambda m: [("bubble.geom", MAIN, "smooth out vec3 gFragment;  // wrong port: the fragment's world position\n"
                    + MAIN),
                   ("bubble.geom", BUBBLE_CENTRE,
                    BUBBLE_CENTRE + "            gFragment = vCentre[0] + (mv * vec4(cx * vSize[0], cy * vSize[0], "
                    "0.0, 0.0)).xyz;\n"),
                   ("bubble.frag", MAIN, "smooth in vec3 gFragment;\n" + MAIN),
                   ("bubble.frag", BUBBLE_OUT,
                    "    fragColor = vec4(fog(texture(objectTex, gUV).rgb, length(gFragment), fogDistance), c.a);\n")]),
    "old-caustics": Family(
        "final.frag: the old caustics rule, c + lightColor * k without the albedo and on every face "
        "(no ndl > 0 condition)",
        lambda m: [("final.frag", CAUSTIC_IF, "if ((terms & CAUSTICS) != 0) {"),
                   ("final.frag", CAUSTIC_ADD, "c = c + lightColor * k;")]),
}

# A driver for `port run` with the per-frame rays reversed (rays-reversed): the same CLI, with
# Animation.at wrapped in this process only (refrender's side of compare runs in another).
REVERSED_RAYS_DRIVER = r"""
import dataclasses, sys
import numpy as np
from refrender.scene.frame import animation
_at = animation.Animation.at
def at(self, frame):
    s = _at(self, frame)
    return dataclasses.replace(s, rays=np.ascontiguousarray(s.rays[::-1]))
animation.Animation.at = at
from refrender.cli import main
raise SystemExit(main(sys.argv[1:]))
"""


class ToolError(Exception):
    """One line for the user; exit status 2."""


def log(msg: str) -> None:
    print(f"[{time.strftime('%H:%M:%S')}] {msg}", file=sys.stderr, flush=True)


def refrender(*args, driver: str | None = None) -> subprocess.CompletedProcess:
    cmd = [sys.executable, *(["-c", driver] if driver else ["-m", "refrender"]), *map(str, args)]
    return subprocess.run(cmd, capture_output=True, text=True)


def checked(proc: subprocess.CompletedProcess, what: str) -> subprocess.CompletedProcess:
    if proc.returncode != 0:
        tail = (proc.stderr.strip() or proc.stdout.strip()).splitlines()[-1:] or ["(no output)"]
        raise ToolError(f"{what}: exit status {proc.returncode}: {tail[0]}")
    return proc


def apply_edits(base: Path, out: Path, edits) -> None:
    """A copy of the GLSL folder `base` with every (file, old, new) applied; each old must
    occur exactly once in its file (as edited so far)."""
    if out.exists():
        shutil.rmtree(out)
    shutil.copytree(base, out)
    for file, old, new in edits:
        text = (out / file).read_text(encoding="utf-8")
        if text.count(old) != 1:
            raise ToolError(f"{base / file}: expected {old!r} exactly once, found it {text.count(old)} times "
                            "(the shipped GLSL changed: update tools/sensitivity.py's edits)")
        (out / file).write_text(text.replace(old, new), encoding="utf-8")


def set_subpixel_bits(run: Path, bits: int) -> None:
    path = run / "run.json"
    meta = json.loads(path.read_text(encoding="utf-8"))
    meta["gl"]["GL_SUBPIXEL_BITS"] = bits
    meta["port"] = f"{meta.get('port', '')}; run.json's GL_SUBPIXEL_BITS set to {bits} by tools/sensitivity.py"
    path.write_text(json.dumps(meta, indent=1) + "\n", encoding="utf-8")


def port_run(glsl: Path, out: Path, size: int, reverse_rays: bool = False) -> None:
    args = ["port", "run", "-q", "-o", out, "--size", size, "--frame", FRAME, "--yaw", f"{YAW:g}",
            "--pitch", f"{PITCH:g}", "--shaders", glsl]
    checked(refrender(*args, driver=REVERSED_RAYS_DRIVER if reverse_rays else None), f"port run {out}")
    set_subpixel_bits(out, SUBPIXEL_BITS)


def why_failed(stage: dict, max_failing: int) -> list[str]:
    """The reasons judge.judge gives a stage's failure."""
    tight = stage["failed"] - stage["failed_partial"]
    out = []
    if tight > max_failing:
        out.append("tight")
    if stage["failed_partial"] > stage["partial_budget"]:
        out.append("partial-budget")
    if stage.get("bias", {}).get("passed", True) is False:
        out.append("bias")
    return out


def stage_figures(stage: dict) -> dict:
    bias = stage.get("bias") or {}
    mean = bias.get("mean")
    return {"failed": stage["failed"], "failed_tight": stage["failed"] - stage["failed_partial"],
            "failed_partial": stage["failed_partial"], "partial": stage.get("partial"),
            "partial_budget": stage["partial_budget"],
            "bias_mean": {c: round(v, 4) for c, v in mean.items()} if mean else None,
            "bias_values": bias.get("values")}


def compare(run: Path, report: Path) -> dict:
    """`refrender compare RUN --profile gpu --report`: the exit status and the report's JSON."""
    summary_path = report.with_suffix(".json")
    summary_path.unlink(missing_ok=True)
    proc = refrender("compare", run, "--profile", "gpu", "--report", report, "-q")
    # a crash also exits 1 (a traceback): only a verdict line with a fresh report is a verdict
    verdict = proc.stdout.strip().splitlines()[-1:] or [""]
    if proc.returncode not in (0, 1) or not verdict[0].startswith(("PASS:", "FAIL:")) or not summary_path.is_file():
        tail = (proc.stderr.strip() or proc.stdout.strip()).splitlines()[-1:] or ["(no output)"]
        raise ToolError(f"compare {run}: exit status {proc.returncode} without a verdict: {tail[0]}")
    summary = json.loads(summary_path.read_text(encoding="utf-8"))
    if summary["verdict"] != ("pass" if proc.returncode == 0 else "fail"):
        raise ToolError(f"compare {run}: exit status {proc.returncode} but the report says {summary['verdict']!r}")
    max_failing = summary["profile"]["max_failing"]
    failing = [{"stage": s["name"], "why": why_failed(s, max_failing), **stage_figures(s)}
               for s in summary["stages"] if not s["passed"]]
    return {"exit": proc.returncode, "summary": summary, "failing": failing}


def differing_stages(run: Path, baseline: Path) -> list[str]:
    """The stage files of `run` whose bytes differ from the unedited port's run (the same run
    gives the same bytes, so these are what the edit changed)."""
    meta = json.loads((baseline / "run.json").read_text(encoding="utf-8"))
    from refrender.port import layout

    names = meta.get("stages") or [s.name for s in layout.stages()]
    files = [layout.stage_file(layout.STAGES[n]) for n in names]
    return [n for n, f in zip(names, files) if (run / f).read_bytes() != (baseline / f).read_bytes()]


def stage_biases(stages) -> dict:
    """{stage: the largest |mean(port - refrender)| of its channels}, for the stages the bias
    test measured."""
    return {s["name"]: round(max(abs(v) for v in s["bias"]["mean"].values()), 4)
            for s in stages if (s.get("bias") or {}).get("mean")}


def largest_bias(stages) -> dict | None:
    bias = stage_biases(stages)
    top = max(bias.items(), key=lambda kv: kv[1], default=None)
    return top and {"stage": top[0], "value": top[1]}


def margin(result: dict) -> dict:
    """A correct port's false-alarm margin from its compare report."""
    stages = result["summary"]["stages"]
    worst = None
    for s in stages:
        if s["partial_budget"]:
            ratio = s["failed_partial"] / s["partial_budget"]
            if worst is None or ratio > worst["ratio"]:
                worst = {"stage": s["name"], "failed_partial": s["failed_partial"],
                         "partial_budget": s["partial_budget"], "ratio": round(ratio, 4)}
    return {"verdict": "pass" if result["exit"] == 0 else "fail", "failing": result["failing"],
            "max_abs_bias": largest_bias(stages), "max_abs_bias_per_stage": stage_biases(stages),
            "max_partial_ratio": worst}


def overall_margin(margins: dict) -> dict:
    """Over every correct run: per stage the largest |bias| (and its run), and the largest
    failed_partial / partial_budget."""
    per_stage = {}
    worst = None
    for run, m in margins.items():
        for stage, value in m["max_abs_bias_per_stage"].items():
            if stage not in per_stage or value > per_stage[stage]["value"]:
                per_stage[stage] = {"value": value, "run": run}
        r = m["max_partial_ratio"]
        if r and (worst is None or r["ratio"] > worst["ratio"]):
            worst = {**r, "run": run}
    return {"max_abs_bias_per_stage": per_stage,
            "max_abs_bias": max(({"stage": k, **v} for k, v in per_stage.items()), key=lambda d: d["value"],
                                default=None),
            "max_partial_ratio": worst,
            "false_alarms": sorted(run for run, m in margins.items() if m["verdict"] != "pass")}


def measured_refrender() -> dict:
    """Which refrender the subprocesses import (the same path as this process): its folder,
    git commit and modified files, so that the figures name the judge they measured."""
    import refrender as package

    root = Path(package.__file__).resolve().parent.parent

    def git(*args):
        proc = subprocess.run(["git", "-C", str(root), *args], capture_output=True, text=True)
        return proc.stdout if proc.returncode == 0 else None

    # porcelain lines are "XY PATH": X may be a space, so the output is not stripped
    status = git("status", "--porcelain", "--untracked-files=no", "--", "refrender")
    commit = git("rev-parse", "HEAD")
    return {"path": str(root), "commit": commit and commit.strip(),
            "modified": None if status is None else [line[3:] for line in status.splitlines() if line]}


@dataclass
class Session:
    work: Path
    glsl: Path = None
    baselines: dict = field(default_factory=dict)     # size -> the unedited port's run

    def baseline(self, size: int) -> Path:
        if size not in self.baselines:
            run = self.work / f"correct-{size}"
            log(f"unedited port, {size} px: port run")
            port_run(self.glsl, run, size)
            self.baselines[size] = run
        return self.baselines[size]

    def case(self, name: str, family: Family, m, size: int) -> dict:
        tag = f"{name}-{size}" + ("" if m is None else f"-{m:g}")
        glsl = self.work / "glsl" / tag
        apply_edits(self.glsl, glsl, family.edits(m))
        run = self.work / "runs" / tag
        t = time.monotonic()
        port_run(glsl, run, size, family.reverse_rays)
        changed = differing_stages(run, self.baseline(size))
        result = compare(run, self.work / "reports" / f"{tag}.html")
        caught = result["exit"] == 1
        label = "-" if m is None else family.label(m)
        log(f"{name} {label} at {size} px: {'caught' if caught else 'passed'} "
            f"({len(result['failing'])} stages failing, {len(changed)} changed, {time.monotonic() - t:.0f} s)")
        shutil.rmtree(glsl)
        figures = {st["name"]: st for st in result["summary"]["stages"]}
        return {"magnitude": m, "label": label, "verdict": "caught" if caught else "passed",
                "max_abs_bias": largest_bias(result["summary"]["stages"]),
                "stages_changed": {n: {"max_abs_diff": figures[n]["max_abs_diff"],
                                       "values_not_exact": figures[n]["values"] - figures[n]["counts"]["exact"]}
                                   for n in changed},
                "failing": result["failing"]}


def parse_args(argv):
    p = argparse.ArgumentParser(prog="tools/sensitivity.py", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--sizes", default="48,80,256", metavar="N,...", help="image sizes in pixels (default 48,80,256)")
    p.add_argument("--families", default=",".join(FAMILIES), metavar="NAME,...",
                   help=f"the wrong ports to measure (default all): {', '.join(FAMILIES)}")
    p.add_argument("--work", metavar="DIR", help="keep the runs and compare reports there (default: a temporary "
                   "folder, removed at the end)")
    p.add_argument("--correct", nargs="*", default=[], metavar="RUN", help="correct ports' run folders, for the margin")
    args = p.parse_args(argv)
    try:
        sizes = [int(s) for s in args.sizes.split(",")]
        if not all(1 <= s <= 4096 for s in sizes):
            raise ValueError
        args.sizes = sizes
    except ValueError:
        raise ToolError(f"--sizes {args.sizes}: expected comma-separated pixel sizes, e.g. 48,80,256") from None
    args.families = args.families.split(",")
    unknown = [f for f in args.families if f not in FAMILIES]
    if unknown:
        raise ToolError(f"--families: unknown {', '.join(unknown)}; expected some of {', '.join(FAMILIES)}")
    missing = [r for r in args.correct if not (Path(r) / "run.json").is_file()]
    if missing:
        raise ToolError(f"--correct: {', '.join(missing)}: not a run folder (no run.json)")
    return args


def measure(args, work: Path) -> dict:
    session = Session(work)
    session.glsl = work / "glsl" / "shipped"
    session.glsl.parent.mkdir(parents=True, exist_ok=True)
    (work / "runs").mkdir(exist_ok=True)
    (work / "reports").mkdir(exist_ok=True)
    checked(refrender("port", "shaders", "-o", session.glsl), "port shaders")
    for name in args.families:          # every edit checked before anything runs
        for m in FAMILIES[name].ladder:
            apply_edits(session.glsl, work / "glsl" / "check", FAMILIES[name].edits(m))
    shutil.rmtree(work / "glsl" / "check", ignore_errors=True)

    margins = {}
    for size in args.sizes:
        run = session.baseline(size)
        log(f"unedited port, {size} px: compare")
        margins[f"unedited-port-{size}"] = margin(compare(run, work / "reports" / f"correct-{size}.html"))
    families = {}
    for name in args.families:
        family = FAMILIES[name]
        sizes = {}
        for size in args.sizes:
            tried = []
            for m in family.ladder:
                tried.append(session.case(name, family, m, size))
                if tried[-1]["verdict"] == "caught":
                    break
            caught = next((t for t in tried if t["verdict"] == "caught"), None)
            sizes[str(size)] = {"tried": tried, "smallest_caught": caught and caught["label"],
                                "smallest_caught_magnitude": caught and caught["magnitude"]}
        families[name] = {"what": family.what, "ladder": [None if m is None else family.label(m) for m in family.ladder],
                          "sizes": sizes}
    for folder in args.correct:
        name = Path(folder).resolve().name
        log(f"correct port {name}: compare")
        margins[name] = margin(compare(Path(folder), work / "reports" / f"margin-{name}.html"))
    return {"format": "refrender-sensitivity", "version": 1, "profile": "gpu", "refrender": measured_refrender(),
            "view": {"frame": FRAME, "yaw": YAW, "pitch": PITCH}, "subpixel_bits": SUBPIXEL_BITS,
            "families": families, "correct_ports": margins, "margin": overall_margin(margins)}


def main(argv=None) -> int:
    try:
        args = parse_args(argv)
        if args.work:
            work = Path(args.work)
            work.mkdir(parents=True, exist_ok=True)
            out = measure(args, work)
        else:
            with tempfile.TemporaryDirectory(prefix="sensitivity-") as tmp:
                out = measure(args, Path(tmp))
    except ToolError as exc:
        print(f"sensitivity: error: {exc}", file=sys.stderr)
        return 2
    json.dump(out, sys.stdout, indent=1)
    print()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
