"""Options shared by render, animate and gbuffer: the config, the size, the camera, the time."""

from __future__ import annotations

import math

from refrender.errors import UserError
from refrender.scene.config import load_config

MAX_SIZE = 4096  # as winSize's limit in refrender/scene/keywords.py


def add_scene_options(parser, camera=True) -> None:
    parser.add_argument("--config", metavar="FILE", help="scene config file (default: the shipped default; "
                        "see 'refrender config show')")
    parser.add_argument("--size", type=int, metavar="N", help="image and cube-face size in pixels, "
                        "overriding the config's winSize")
    if camera:
        parser.add_argument("--yaw", type=float, default=0.0, metavar="DEG",
                            help="turn the view left by DEG degrees about the vertical axis (default 0)")
        parser.add_argument("--pitch", type=float, default=0.0, metavar="DEG",
                            help="tilt the view up by DEG degrees (negative looks down; default 0)")
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress bar")


def scene_config(args):
    """The config with --size applied; bad values raise UserError."""
    cfg = load_config(args.config)
    if args.size is not None:
        if not 1 <= args.size <= MAX_SIZE:
            raise UserError(f"--size {args.size}: expected 1 to {MAX_SIZE} pixels "
                            "(larger cube maps exceed one machine's memory and time)")
        cfg = cfg.replace(winSize=args.size)
    for name in ("yaw", "pitch"):
        value = getattr(args, name, 0.0)
        if not math.isfinite(value):
            raise UserError(f"--{name} {value}: expected a finite number of degrees")
    return cfg
