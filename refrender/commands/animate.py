"""``refrender animate``: a sequence of frames as GIF, APNG, WebP or a folder of PNGs (issue 4)."""

from __future__ import annotations

import argparse
import math

from refrender.commands._common import add_scene_options, scene_config
from refrender.errors import UserError
from refrender.progress import Progress

HELP = "render an animation (GIF, APNG, WebP or a folder of PNGs)"

DESCRIPTION = """\
Render frames 0..N-1 (or from --start) of the skybox and write them as one
animated file, chosen by the output's extension: .gif, .png or .apng (APNG),
.webp (lossless), or a folder (no extension) of frame_00000.png ... The static
G-buffer is rendered once; each frame redraws the lighting pass and the moving
objects. Simulated time is frame * timeStep, whatever --fps says: --fps only sets
the playback speed of the file.
"""

EPILOG = """\
examples:
  refrender animate --frames 48 --fps 24 -o swim.gif
  refrender animate --frames 100 --size 200 -o frames/      # one PNG per frame
  refrender animate --frames 24 --yaw 45 --pitch 20 -o up.webp
"""

MAX_FRAMES = 100000


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("animate", help=HELP, description=DESCRIPTION, epilog=EPILOG,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("-o", "--output", required=True, metavar="OUT",
                   help="file (.gif, .png, .apng, .webp) or folder to write")
    p.add_argument("--frames", type=int, default=48, metavar="N", help="number of frames (default 48)")
    p.add_argument("--start", type=int, default=0, metavar="K", help="first frame (default 0)")
    p.add_argument("--fps", type=float, default=25.0, metavar="F", help="playback frames per second (default 25)")
    add_scene_options(p)
    p.set_defaults(run=run)


def run(args) -> int:
    from refrender.scene.output import animation_target, save_animation
    from refrender.scene.render import Scene

    if not 1 <= args.frames <= MAX_FRAMES:
        raise UserError(f"--frames {args.frames}: expected 1 to {MAX_FRAMES}")
    if args.start < 0:
        raise UserError(f"--start {args.start}: expected a frame number >= 0")
    if not (math.isfinite(args.fps) and 0.1 <= args.fps <= 1000):
        raise UserError(f"--fps {args.fps}: expected 0.1 to 1000 frames per second")
    cfg = scene_config(args)
    path, fmt = animation_target(args.output)
    frames = []
    with Progress(args.frames + 1, "animate", enabled=False if args.quiet else None) as bar:
        scene = Scene(cfg)
        scene.gbuffer()
        bar.advance(note="G-buffer")
        for k in range(args.start, args.start + args.frames):
            frames.append(scene.render(frame=k, yaw=args.yaw, pitch=args.pitch))
            bar.advance(note=f"frame {k}")
    save_animation(path, fmt, frames, args.fps)
    print(f"{path}: {len(frames)} frames ({fmt.lower()}), {frames[0].shape[1]}x{frames[0].shape[0]}")
    return 0
