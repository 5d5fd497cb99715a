"""Options shared by render, animate and gbuffer: the config, the size, the camera, the time."""

from __future__ import annotations

import math

from refrender.errors import UserError
from refrender.scene.config import BY_NAME, load_config, replace_from
from refrender.scene.frame.camera import PITCH_MAX, YAW_MAX  # noqa: F401  (the camera's limits)

MAX_SIZE = BY_NAME["winSize"].hi  # --size overrides winSize, so it has winSize's limit


def add_scene_options(parser, camera=True) -> None:
    parser.add_argument("--config", metavar="FILE", help="scene config file (default: the shipped default; "
                        "see 'refrender config show')")
    parser.add_argument("--size", type=int, metavar="N", help="image and cube-face size in pixels, 1 to "
                        f"{MAX_SIZE}, overriding the config's winSize")
    if camera:
        parser.add_argument("--yaw", type=float, default=0.0, metavar="DEG",
                            help=f"turn the view left by DEG degrees about the vertical axis, -{YAW_MAX:g} to "
                                 f"{YAW_MAX:g} (default 0)")
        parser.add_argument("--pitch", type=float, default=0.0, metavar="DEG",
                            help=f"tilt the view up by DEG degrees, -{PITCH_MAX:g} (straight down) to "
                                 f"{PITCH_MAX:g} (straight up); values beyond are refused, not clamped (default 0)")
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress bar")


def add_output_folder(parser, replaced_if: str) -> None:
    """-o DIR, a folder written as a whole (refrender.scene.output.OutputFolder)."""
    parser.add_argument("-o", "--output", required=True, metavar="DIR",
                        help="folder to write (created if missing; an existing one is replaced as a whole, and "
                             f"only if {replaced_if})")


def add_frame_options(parser) -> None:
    """--frame K or --time T (one of them): which animation frame; frame_from_args reads them."""
    when = parser.add_mutually_exclusive_group()
    when.add_argument("--frame", type=int, metavar="K", help="animation frame (default 0)")
    when.add_argument("--time", type=float, metavar="T",
                      help="simulated seconds; shows the nearest frame (frame = T / timeStep)")


def frame_from_args(args, cfg) -> int:
    """The frame --frame or --time asks for (default 0), checked against the config's limit."""
    from refrender.scene.config.limits import check_frame
    from refrender.scene.frame.animation import frame_at_time

    if args.frame is not None:
        if args.frame < 0:
            raise UserError(f"--frame {args.frame}: expected a frame number >= 0")
        check_frame(cfg, args.frame, f"--frame {args.frame}")
        return args.frame
    if args.time is not None:
        if not math.isfinite(args.time) or args.time < 0:
            raise UserError(f"--time {args.time}: expected a finite number of seconds >= 0")
        frame = frame_at_time(cfg, args.time)
        check_frame(cfg, frame, f"--time {args.time:g} (frame {frame:,})")
        return frame
    return 0


def check_camera(args) -> None:
    for name, limit in (("yaw", YAW_MAX), ("pitch", PITCH_MAX)):
        value = getattr(args, name, 0.0)
        if not (math.isfinite(value) and -limit <= value <= limit):
            raise UserError(f"--{name} {value:g}: expected a number of degrees from -{limit:g} to {limit:g}")


def scene_config(args):
    """The config with --size applied, the camera options checked; bad values raise UserError.
    The generators' checks (refrender.scene.config.limits.check_scene) are the caller's to run, once
    the output is known to be writable."""
    check_camera(args)
    if args.size is not None and not 1 <= args.size <= MAX_SIZE:
        raise UserError(f"--size {args.size}: expected 1 to {MAX_SIZE} pixels "
                        f"({BY_NAME['winSize'].why})")
    cfg = load_config(args.config)
    if args.size is not None:
        cfg = replace_from(cfg, "--size", winSize=args.size)
    return cfg


def size_option(args) -> str:
    """How the size was given, for messages."""
    return f"--size {args.size}" if args.size is not None else "winSize"


SIM_CHUNK = 5000  # frames simulated between two progress steps


def simulate_to(scene, frame: int, quiet: bool) -> None:
    """Step the scene's simulation to ``frame`` ahead of rendering, with a progress bar when
    that is long work (it is what a render of frame k does first, in the same steps)."""
    from refrender.progress import Progress

    if frame < 2 * SIM_CHUNK:
        return
    marks = range(SIM_CHUNK, frame + 1, SIM_CHUNK)
    with Progress(len(marks), "simulate", enabled=False if quiet else None) as bar:
        for k in marks:
            scene.animation.state_at(k)
            bar.advance(note=f"frame {k:,}")
