"""The ``refrender`` command line: one subcommand per module in refrender.commands."""

from __future__ import annotations

import argparse
import importlib
import sys

from refrender import __version__
from refrender.errors import UserError

# (subcommand module, in the order --help lists them)
COMMANDS = ["render", "animate", "gbuffer", "assets", "config", "port", "compare"]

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
  refrender assets -o assets/              # every generated texture and buffer
  refrender config show                    # the effective settings, as a config file
  refrender port run -o run/ --size 48     # the shipped GLSL port on this machine's OpenGL
  refrender compare run/ --report r.html   # a port's output against refrender, stage by stage

Run 'refrender COMMAND --help' for the options of one command.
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


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "command", None):
        parser.print_help()
        return 0
    try:
        return int(args.run(args) or 0)
    except UserError as exc:
        print(f"refrender: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("refrender: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
