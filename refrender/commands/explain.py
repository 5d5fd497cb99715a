"""``refrender explain X Y``: the history of one pixel, step by step (docs/explain.md)."""

from __future__ import annotations

import argparse
import json
import sys

from refrender.commands._common import (add_frame_options, add_scene_options, frame_from_args, scene_config,
                                        simulate_to)
from refrender.progress import Progress

HELP = "explain one pixel: every step of the deferred shading that made its colour"

DESCRIPTION = """\
Print the complete history of window pixel (X, Y) (y = 0 is the bottom row, so
image row N - 1 - Y): the view direction the final pass computes there, the cube
face it picks and why, the G-buffer texel it reads, every static fragment that
covered that texel with its depth test, the lighting terms with their values, every
animated fragment with its discard reason or its blend, and the stored colour.
Each step names the rule it applies (a GL 4.3 section or a scene equation).
"""

EPILOG = """\
examples:
  refrender explain 24 10 --size 48
  refrender explain 200 150 --frame 60 --yaw 30 --pitch -10
  refrender explain 24 10 --size 48 --json | python3 -m json.tool
"""


def pixel(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected an integer pixel coordinate") from None


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("explain", help=HELP, description=DESCRIPTION, epilog=EPILOG,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("x", type=pixel, metavar="X", help="window column, 0 (left) to size - 1")
    p.add_argument("y", type=pixel, metavar="Y", help="window row, 0 (bottom) to size - 1")
    add_frame_options(p)
    add_scene_options(p)
    p.add_argument("--json", action="store_true", help="print the history as JSON instead of a trace")
    p.set_defaults(run=run)


def run(args) -> int:
    from refrender.scene.config.limits import check_scene
    from refrender.scene.history import check_pixel
    from refrender.scene.history.text import history_text
    from refrender.scene.render import Scene

    cfg = scene_config(args)
    check_pixel(args.x, args.y, cfg.winSize)
    frame = frame_from_args(args, cfg)
    check_scene(cfg)
    with Progress(2, "explain", enabled=False if args.quiet else None) as bar:
        scene = Scene(cfg)
        bar.advance(note="assets")
        simulate_to(scene, frame, args.quiet)
        history = scene.pixel_history(args.x, args.y, frame=frame, yaw=args.yaw, pitch=args.pitch)
        bar.advance(note="history")
    if args.json:
        json.dump(history, sys.stdout, indent=1)
        sys.stdout.write("\n")
    else:
        sys.stdout.write(history_text(history))
    return 0
