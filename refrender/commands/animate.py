"""``refrender animate``: a sequence of frames as GIF, APNG, WebP or a folder of PNGs."""

from __future__ import annotations

import argparse
import math

from refrender.commands._common import add_scene_options, scene_config, simulate_to, size_option
from refrender.distributed.options import add_dask_options, check_dask_options
from refrender.errors import UserError, shown_path
from refrender.progress import Progress
from refrender.scene.config.limits import ANIMATION_PIXELS, MAX_FRAME

HELP = "render an animation (GIF, APNG, WebP or a folder of PNGs)"

DESCRIPTION = f"""\
Render frames 0..N-1 (or from --start) of the skybox and write them as one
animated file, chosen by the output's extension: .gif, .png or .apng (APNG),
.webp (lossless), or a folder (a name without extension, or any name ending in
'/') of frame_00000.png ..., all RGB: what a window shows (the framebuffer's
alpha is not opacity). The static G-buffer is rendered once; each frame
redraws the lighting pass and the moving objects. Simulated time is
frame * timeStep, whatever --fps says: --fps only sets the playback speed.

Nothing is left half-written: a file is written under a temporary name and
renamed; a folder is written as a temporary sibling and renamed when every frame
is in it, replacing an existing folder as a whole (one that holds only
frame_*.png files; any other folder is refused). What a killed run leaves (a
hidden .OUT.PID-HOST.RANDOM.tmp) the next run into OUT removes, once that process
is gone. An animated file holds every
frame until it is written, so frames x size^2 is at most {ANIMATION_PIXELS:,}
pixels; a folder has no such limit. The last frame is at most {MAX_FRAME:,}
(less for large particle counts: the error says how far).
The first run compiles the pipeline, as for 'refrender render' (helper processes, one
per further core, compile shares of the nine programs; REFRENDER_COMPILE_HELPER=0 keeps
it to this one; 'refrender warm' compiles it ahead).
"""

EPILOG = """\
examples:
  refrender animate --frames 48 --fps 24 -o swim.gif
  refrender animate --frames 100 --size 200 -o frames/      # one PNG per frame
  refrender animate --frames 24 --yaw 45 --pitch 20 -o up.webp
  refrender animate --frames 2000 --size 1024 -o long/ --dask local:8
  refrender animate --frames 2000 --size 2048 -o long/ --dask tcp://scheduler:8786
"""

MAX_FRAMES = 100000


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("animate", help=HELP, description=DESCRIPTION, epilog=EPILOG,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("-o", "--output", required=True, metavar="OUT",
                   help="file (.gif, .png, .apng, .webp) or folder to write")
    p.add_argument("--frames", type=int, default=48, metavar="N", help=f"number of frames, 1 to {MAX_FRAMES} "
                   "(default 48)")
    p.add_argument("--start", type=int, default=0, metavar="K", help="first frame (default 0)")
    p.add_argument("--fps", type=float, default=25.0, metavar="F", help="playback frames per second, 0.1 to "
                   "1000 (default 25)")
    add_scene_options(p)
    add_dask_options(p)
    p.set_defaults(run=run)


def check_args(args, cfg, fmt) -> None:
    from refrender.scene.config.limits import check_animation, check_frame

    if not 1 <= args.frames <= MAX_FRAMES:
        raise UserError(f"--frames {args.frames}: expected 1 to {MAX_FRAMES}")
    if args.start < 0:
        raise UserError(f"--start {args.start}: expected a frame number >= 0")
    if not (math.isfinite(args.fps) and 0.1 <= args.fps <= 1000):
        raise UserError(f"--fps {args.fps}: expected 0.1 to 1000 frames per second")
    last = args.start + args.frames - 1
    check_frame(cfg, last, f"--start {args.start} --frames {args.frames} (last frame {last:,})")
    if fmt != "FOLDER":
        check_animation(cfg, args.frames, size_option(args))
    check_dask_options(args, cfg.winSize)


def run(args) -> int:
    from refrender.precompile import compile_pool
    from refrender.scene.config.limits import check_scene
    from refrender.scene.output import FRAME_NAME, OutputFolder, animation_target

    cfg = scene_config(args)
    path, fmt = animation_target(args.output)
    check_args(args, cfg, fmt)
    folder = OutputFolder(path, owns=FRAME_NAME.fullmatch, what="frame_*.png files") if fmt == "FOLDER" else None
    # the compile pool starts first: check_scene's generators compile meanwhile, here
    with compile_pool(cfg, args.yaw, args.pitch, start=not args.dask) as pool:
        check_scene(cfg)
        with Progress(args.frames, "animate", enabled=False if args.quiet else None) as bar:
            if folder is not None:
                with folder as tmp:
                    size = _render(args, cfg, bar, pool, lambda i, image: _save_frame(tmp, i, image), png=True)
            else:
                images = []
                size = _render(args, cfg, bar, pool, lambda i, image: images.append(_rgb(image)))
                _save_file(path, fmt, images, args.fps)
    print(f"{shown_path(path)}: {args.frames} frames ({fmt.lower()}), {size}x{size}")
    return 0


def _render(args, cfg, bar, pool, keep, png=False) -> int:
    """Render every frame, handing each to keep(index, image) as soon as it is made (with
    --dask and png, the image comes as PNG bytes, encoded by the worker)."""
    from refrender.scene.render import Scene

    if args.dask:
        from refrender.distributed.frames import render_on

        return render_on(args.dask, args, cfg, bar, keep, png)

    scene = Scene(cfg)
    pool.own_share(scene)    # this process's share of the programs, then the helpers'
    pool.wait()
    scene.gbuffer()
    bar.note("G-buffer")
    simulate_to(scene, args.start, args.quiet)
    for i, k in enumerate(range(args.start, args.start + args.frames)):
        keep(i, scene.render(frame=k, yaw=args.yaw, pitch=args.pitch))
        bar.advance(note=f"frame {k}")
    return cfg.winSize


def _rgb(image):
    """A frame as the animated file takes it (RGB, 3 bytes a pixel: the RGBA array is not kept)."""
    from PIL import Image

    from refrender.scene.output import window_image

    return Image.fromarray(window_image(image))


def _save_frame(folder, index: int, image) -> None:
    from refrender.scene.output import save_bytes, save_png, window_image

    path = folder / f"frame_{index:05d}.png"
    save_bytes(path, image) if isinstance(image, bytes) else save_png(path, window_image(image))


def _save_file(path, fmt, images, fps) -> None:
    from refrender.scene.output import save_animation

    save_animation(path, fmt, images, fps)
