"""The ``refrender`` command line: one subcommand per module in refrender.commands."""

from __future__ import annotations

import argparse
import importlib
import os
import signal
import sys

from refrender import __version__
from refrender.compile_notice import compile_notice
from refrender.errors import Terminated, UserError, one_line
from refrender.signals import handled

# (subcommand module, in the order --help lists them; each registers its own command name:
# `refrender port` is commands/ports.py, so that no module of the CLI is named like the WebGL
# port's refrender/port/webgl/port.js, which readers of imports by file name tie to it)
COMMANDS = ["render", "animate", "gbuffer", "explain", "stages", "serve", "assets", "config", "ports", "compare",
            "sweep", "cache", "warm"]

DESCRIPTION = """\
refrender renders an animated underwater skybox (sand, rocks, seaweed, bubbles,
sun rays, caustics, fog, a water surface) on a CPU emulation of the OpenGL 4.3
pipeline. Its images are deterministic to the bit: golden references for tests
and for GPU ports of the same scene.
"""

EPILOG = """\
examples:
  refrender render                         # default scene -> underwater.png
  refrender render --size 256 --yaw 30 -o view.png
  refrender animate --frames 48 --fps 24 -o swim.gif
  refrender gbuffer -o gbuffer/            # the cube-map G-buffer, as images and arrays
  refrender explain 24 10 --size 48        # one pixel's history, every step with its rule
  refrender stages -o stages/ --size 256   # every pass and buffer as images, with index.html
  refrender serve                          # look around in a browser, click a pixel
  refrender assets -o assets/              # every generated texture and buffer
  refrender config show                    # the effective settings, as a config file
  refrender port run -o run/ --size 48     # the shipped GLSL port on this machine's OpenGL
  refrender compare run/ --report r.html   # a port's output against refrender, stage by stage
  refrender sweep sweep.toml -o sweep/     # configs x sizes x frames x cameras, resumable (--dask)
  refrender warm                           # compile the pipeline on every core (a CI job's first step)

Run 'refrender COMMAND --help' for the options of one command. Errors in the
input are one line on stderr and exit status 2; an interrupt exits with 130
(SIGINT) or 143 (SIGTERM), leaving no partial output. Progress shows on a
terminal; REFRENDER_PROGRESS=lines prints it as plain lines (for logs). The
first run on a machine compiles the pipeline (under a minute to two on two cores,
with the machine's load; it says so; docs/performance.md has the measured figures) and caches it under
~/.cache/refrender; 'refrender warm' does only that, on every core.
"""


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="refrender",
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"refrender {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        try:
            module = importlib.import_module(f"refrender.commands.{name}")
        except ModuleNotFoundError as exc:
            if exc.name != f"refrender.commands.{name}":
                raise
            continue
        module.add_parser(sub)
    return parser


def negative_values(argv: list[str]) -> list[str]:
    """'--pitch -10', '--pitch -inf', '--time -1e3': argparse takes a value that starts with '-'
    for an option unless it looks like '-10' or '-.5'; join every number to its option
    ('--pitch=-1e3') so that the option's own check reports it."""
    out = []
    for i, token in enumerate(argv):
        if out and out[-1].startswith("--") and "=" not in out[-1] and token.startswith("-") and _number(token):
            out[-1] = f"{out[-1]}={token}"
        else:
            out.append(token)
    return out


def _number(token: str) -> bool:
    try:
        float(token)
    except ValueError:
        return False
    return True


def _interrupted(exc: BaseException, arrived) -> int | None:
    """130 / 143 when exc is (or was caused by) SIGINT / SIGTERM, else None."""
    seen = exc
    while seen is not None:
        if isinstance(seen, KeyboardInterrupt):
            return 130
        if isinstance(seen, Terminated):
            return 143
        seen = seen.__cause__ or seen.__context__
    if arrived.signum is not None:  # e.g. numba's SystemError in place of the KeyboardInterrupt
        return 130 if arrived.signum == signal.SIGINT else 143
    return None


def scene_programs(pass_name: str | None = None) -> int:
    """The scene's programs (of one pass), for the compile notice: read from the draw table
    when numba first compiles, so that a command that compiles nothing imports no scene."""
    from refrender.scene.frame.draws import DRAWS

    return len({d.program for d in DRAWS if pass_name in (None, d.pass_name)})


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(negative_values(sys.argv[1:] if argv is None else list(argv)))
    if not getattr(args, "command", None):
        parser.print_help()
        return 0
    notice_pass = getattr(args, "notice_pass", None)     # a command that draws one pass only
    notice = compile_notice(programs=lambda: scene_programs(notice_pass), enabled=not getattr(args, "quiet", False))
    with handled() as arrived, notice:
        try:
            return int(args.run(args) or 0)
        except UserError as exc:
            print(f"refrender: error: {one_line(str(exc))}", file=sys.stderr)
            return 2
        except BrokenPipeError:  # `refrender config show | head`: the reader left; say nothing
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            return 128 + signal.SIGPIPE
        except BaseException as exc:
            code = _interrupted(exc, arrived)
            if code is None:
                raise
            print("refrender: interrupted" if code == 130 else "refrender: terminated (SIGTERM)",
                  file=sys.stderr)
            return code


if __name__ == "__main__":
    sys.exit(main())
