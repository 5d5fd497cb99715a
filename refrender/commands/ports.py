"""``refrender port``: the shipped GLSL 4.30 port (run), its sources (shaders) and the
per-frame inputs any port needs (inputs). docs/porting.md is the guide."""

from __future__ import annotations

import argparse
import shlex

from refrender.commands._common import add_scene_options, scene_config
from refrender.errors import UserError
from refrender.port.webgl import ANGLE_BACKENDS, BROWSER_ENV, CHROMIUM, DEFAULT_TIMEOUT

BACKENDS = ("glsl", "webgl")

HELP = "run a shipped port (GLSL 4.30, or WebGL2 in headless Chromium); write its sources or per-frame inputs"

DESCRIPTION = """\
The scene ported to GLSL 4.30 (the reference port, shipped with refrender) and to
WebGL2 / GLSL ES 3.00 (run in headless Chromium), and what a port in any language
needs beside the asset bundle (docs/porting.md):

  run      render every stage with a shipped port (the GLSL 4.30 one on this machine's
           OpenGL 4.3, or --backend webgl) and write them in the exchange layout, for
           'refrender compare'
  shaders  write a port's shader files (to read, or to edit and run with 'run --shaders')
  inputs   write each frame's particle buffers and every uniform's value
"""

EPILOG = """\
examples:
  refrender port run -o run48/ --size 48 --frame 10 --pitch -15
  refrender port run -o web48/ --size 48 --frame 10 --pitch -15 --backend webgl --angle gl-egl
  refrender compare run48/
  refrender port shaders -o glsl/
  refrender port inputs -o inputs/ --frames 0:24
"""


RUN_DESCRIPTION = """\
Render every stage (each cube face's G-buffer attachments with depth, each
final-pass term, each animated object, the whole frame) with the shipped GLSL 4.30
port on this machine's OpenGL 4.3 context (EGL, headless first), and write them in
the exchange layout of docs/porting.md, with run.json naming the config, size,
frame, camera and GL_RENDERER / GL_VERSION. The folder is written whole or not at
all. Then: refrender compare DIR.

--backend webgl renders the same stages with the WebGL2 / GLSL ES 3.00 port in
headless Chromium (Playwright drives it; the page gets the asset bundle and the
frame's inputs from memory and reaches no network), on ANGLE's SwiftShader or on
ANGLE over this machine's OpenGL ES (--angle gl-egl: Mesa llvmpipe here).
"""

SHADERS_DESCRIPTION = """\
Write the GLSL files of the shipped port (DIR/NAME: edit them and run them with
'refrender port run --shaders DIR') and, in DIR/programs/, each program's stages
as the driver compiles them: '#version 430 core', the declarations generated from
the program's interface, the libraries, then the stage's own file.

--backend webgl writes the WebGL2 port's GLSL ES 3.00 files instead (what 'port run
--backend webgl --shaders DIR' reads); its declarations are made by port.js from
the bundle's program interfaces when the page compiles them.
"""

INPUTS_DESCRIPTION = """\
Write what a port needs per frame beside the asset bundle: frame_KKKKK.npz (the
particle buffers of refrender's CPU simulation: bubbles, rays, sway) and
frame_KKKKK.json (every uniform of every draw, as the float32 / int32 values
glUniform takes), plus inputs.json (config and provenance). Layout: docs/porting.md,
"Per-frame inputs".
"""


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("port", help=HELP, description=DESCRIPTION, epilog=EPILOG,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="port_command", metavar="ACTION", required=True)
    _add_run(sub)
    _add_shaders(sub)
    _add_inputs(sub)


def _add_run(sub):
    p = sub.add_parser("run", help="run the shipped GLSL port and write the exchange layout",
                       description=RUN_DESCRIPTION,
                       epilog="examples:\n  refrender port run -o run48/ --size 48 --frame 10 --pitch -15\n"
                              "  refrender port run -o web48/ --size 48 --frame 10 --pitch -15 --backend webgl "
                              "--angle gl-egl\n",
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("-o", "--output", required=True, metavar="DIR", help="run folder to write (replaced if it "
                   "holds an earlier run)")
    p.add_argument("--frame", type=int, default=0, metavar="K", help="animation frame (default 0)")
    p.add_argument("--shaders", metavar="DIR", help="read the GLSL files from DIR instead of the shipped ones "
                   "(same names: 'refrender port shaders -o DIR' writes a copy to edit)")
    p.add_argument("--stages", metavar="PATTERNS", help="only the stages matching these comma-separated "
                   "patterns (e.g. 'gbuffer/*'; default: every stage)")
    web = p.add_argument_group("the WebGL2 port (--backend webgl)")
    web.add_argument("--backend", choices=BACKENDS, default="glsl",
                     help="glsl: the GLSL 4.30 reference port on this machine's OpenGL 4.3 (default); webgl: the "
                          "WebGL2 / GLSL ES 3.00 port in headless Chromium (--shaders then names ES 3.00 files)")
    web.add_argument("--angle", choices=ANGLE_BACKENDS,
                     help="the GL under Chromium's WebGL2: swiftshader (Chromium's CPU Vulkan, the default) or "
                          "gl-egl (ANGLE on this machine's OpenGL ES through EGL: Mesa llvmpipe here)")
    web.add_argument("--browser", metavar="PATH", help=f"the Chromium to run (default ${BROWSER_ENV}, else "
                     f"{' or '.join(CHROMIUM)})")
    web.add_argument("--timeout", type=float, metavar="S",
                     help=f"give up when the page has not finished after S seconds (default {DEFAULT_TIMEOUT:g})")
    add_scene_options(p)
    p.set_defaults(run=run_port)


def _add_shaders(sub):
    p = sub.add_parser("shaders", help="write the port's GLSL files and each program's composed sources",
                       description=SHADERS_DESCRIPTION, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("-o", "--output", required=True, metavar="DIR", help="folder to write")
    p.add_argument("--backend", choices=BACKENDS, default="glsl",
                   help="glsl: the GLSL 4.30 port's files (default); webgl: the WebGL2 port's GLSL ES 3.00 files "
                        "(what 'port run --backend webgl --shaders DIR' reads)")
    p.add_argument("--config", metavar="FILE", help="scene config (it sets the length of the bubble "
                   "generators' uniform array)")
    p.set_defaults(run=run_shaders)


def _add_inputs(sub):
    p = sub.add_parser("inputs", help="write each frame's particle buffers and uniform values",
                       description=INPUTS_DESCRIPTION,
                       epilog="example:\n  refrender port inputs -o inputs/ --frames 0:24 --size 48\n",
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("-o", "--output", required=True, metavar="DIR", help="folder to write")
    p.add_argument("--frames", default="0", metavar="A:B", help="frames A to B-1 (as Python's range), or one "
                   "frame K (default 0)")
    add_scene_options(p)
    p.set_defaults(run=run_inputs)


def parse_frames(text: str) -> range:
    try:
        if ":" in text:
            a, b = (int(v) for v in text.split(":"))
        else:
            a = int(text)
            b = a + 1
    except ValueError:
        raise UserError(f"--frames {text}: expected K or A:B (frames A to B-1), integers") from None
    if a < 0 or b <= a:
        raise UserError(f"--frames {text}: expected 0 <= A < B")
    if b - a > 100000:
        raise UserError(f"--frames {text}: at most 100000 frames at once")
    return range(a, b)


def gl_port(assets, shaders=None):
    """A ScenePort on this machine's GL, or UserError saying what is missing."""
    import importlib.util

    if importlib.util.find_spec("moderngl") is None:
        raise UserError("the GLSL port needs moderngl, which is not installed: pip install 'refrender[gl]'")
    from refrender.port.scene import ScenePort
    from refrender.port.twin import GLTwin, GLUnavailable

    try:
        twin = GLTwin()
    except GLUnavailable as exc:
        raise UserError(f"{exc}; the port needs an OpenGL 4.3 (or later) driver reachable through EGL, e.g. "
                        "Mesa's llvmpipe (Debian: apt-get install libegl1 libgl1-mesa-dri)") from None
    return ScenePort(assets, twin, shaders)


def _run_command(args, cfg) -> str:
    words = ["refrender", "port", "run", "-o", args.output, "--size", str(cfg.winSize), "--frame", str(args.frame),
             "--yaw", f"{args.yaw:g}", "--pitch", f"{args.pitch:g}"]
    if args.backend != "glsl":
        words += ["--backend", args.backend, "--angle", args.angle or "swiftshader"]
    for flag, value in (("--config", args.config), ("--shaders", args.shaders), ("--stages", args.stages),
                        ("--browser", args.browser)):
        if value:
            words += [flag, value]
    return shlex.join(words)


def _run_webgl(args, cfg, select, bar):
    """(arrays, run.json) of the WebGL2 port in headless Chromium."""
    from refrender.port.run import run_meta
    from refrender.port.webgl.driver import webgl_stages

    timeout = DEFAULT_TIMEOUT if args.timeout is None else args.timeout
    if not timeout > 0:
        raise UserError(f"--timeout {args.timeout:g}: expected a number of seconds > 0")
    arrays, twin, notes = webgl_stages(cfg, cfg.winSize, args.frame, args.yaw, args.pitch, select,
                                       args.angle or "swiftshader", args.browser, args.shaders, timeout,
                                       advance=lambda note="": bar.advance(note=note))
    name = "refrender WebGL2 port" + (f" with the GLSL ES files of {args.shaders}" if args.shaders else "")
    meta = run_meta(cfg, cfg.winSize, args.frame, args.yaw, args.pitch, twin, name, _run_command(args, cfg),
                    [s.name for s in select] if args.stages else None)
    meta["provenance"]["webgl"] = notes
    return arrays, meta, twin


def run_port(args) -> int:
    from refrender.port import layout
    from refrender.port.run import port_stages, run_meta
    from refrender.scene.frame.driver import Shot
    from refrender.progress import Progress
    from refrender.scene.generate.assets import build_assets
    from refrender.scene.shaders.programs import SCENE_PROGRAMS

    cfg = scene_config(args)
    if args.frame < 0:
        raise UserError(f"--frame {args.frame}: expected a frame number >= 0")
    select = layout.select_stages(args.stages.split(",") if args.stages else None)
    if args.shaders:
        from pathlib import Path

        if not Path(args.shaders).is_dir():
            raise UserError(f"--shaders {args.shaders}: no such folder")
    if args.backend != "webgl":
        for flag, value in (("--angle", args.angle), ("--browser", args.browser), ("--timeout", args.timeout)):
            if value is not None:
                raise UserError(f"{flag} is an option of the WebGL2 port: add --backend webgl")
    layout.check_output(args.output, "run.json")
    if args.backend == "webgl":
        with Progress(3, "port run", enabled=False if args.quiet else None) as bar:
            arrays, meta, twin = _run_webgl(args, cfg, select, bar)
        layout.write_run(args.output, meta, arrays)
        print(f"{args.output}: {len(arrays)} stages, {cfg.winSize} px, frame {args.frame}, yaw {args.yaw:g}, "
              f"pitch {args.pitch:g}, on {twin.renderer} ({twin.version})")
        return 0
    port = gl_port(build_assets(cfg), args.shaders)
    for name in SCENE_PROGRAMS:          # compile everything first: a broken shader fails fast
        port.program(name)
    size = cfg.winSize
    steps = 1 + sum(1 for s in select if not s.is_face)
    with Progress(steps, "port run", enabled=False if args.quiet else None) as bar:
        arrays = port_stages(port, Shot(args.frame, args.yaw, args.pitch, size), select,
                             advance=lambda note="": bar.advance(note=note))
    name = "refrender GLSL 4.30 reference port" + (f" with the GLSL files of {args.shaders}" if args.shaders else "")
    meta = run_meta(cfg, size, args.frame, args.yaw, args.pitch, port.twin, name, _run_command(args, cfg),
                    [s.name for s in select] if args.stages else None)
    layout.write_run(args.output, meta, arrays)
    print(f"{args.output}: {len(arrays)} stages, {size} px, frame {args.frame}, yaw {args.yaw:g}, "
          f"pitch {args.pitch:g}, on {port.twin.renderer} ({port.twin.version})")
    return 0


def run_shaders(args) -> int:
    from refrender.port import layout
    from refrender.scene.config import load_config
    from refrender.scene.shaders.programs import SCENE_PROGRAMS, glsl_files, read_glsl

    if args.backend == "webgl":
        return _write_webgl_shaders(args)
    cfg = load_config(args.config)
    sizes = {"generators": max(int(cfg.bGenNum), 1)}
    suffix = {"vertex": "vert", "geometry": "geom", "fragment": "frag"}
    with layout.atomic_folder(args.output, "programs") as tmp:
        for name in glsl_files():
            (tmp / name).write_text(read_glsl(name), encoding="utf-8")
        (tmp / "programs").mkdir()
        for name, program in SCENE_PROGRAMS.items():
            for stage in program.glsl:
                (tmp / "programs" / f"{name}.{suffix[stage]}").write_text(program.glsl_source(stage, sizes) + "\n",
                                                                          encoding="utf-8")
    print(f"{args.output}: {len(glsl_files())} GLSL files; programs/: {len(SCENE_PROGRAMS)} programs composed")
    return 0


def _write_webgl_shaders(args) -> int:
    from refrender.port import layout
    from refrender.port.webgl.driver import shipped_shaders

    texts = shipped_shaders()
    with layout.atomic_folder(args.output, "fog.glsl") as tmp:
        for name, text in sorted(texts.items()):
            (tmp / name).write_text(text, encoding="utf-8")
    print(f"{args.output}: {len(texts)} GLSL ES 3.00 files of the WebGL2 port (declarations come from the "
          "bundle's program interfaces, port.js)")
    return 0


def run_inputs(args) -> int:
    from refrender.port import layout
    from refrender.port.inputs import write_inputs
    from refrender.progress import Progress

    cfg = scene_config(args)
    frames = parse_frames(args.frames)
    layout.check_output(args.output, "inputs.json")
    with Progress(len(frames), "port inputs", enabled=False if args.quiet else None) as bar:
        write_inputs(args.output, cfg, frames, args.yaw, args.pitch, advance=lambda note="": bar.advance(note=note))
    print(f"{args.output}: frames {frames.start} to {frames.stop - 1}, {cfg.winSize} px, yaw {args.yaw:g}, "
          f"pitch {args.pitch:g}")
    return 0
