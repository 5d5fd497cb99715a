"""``refrender render``: one frame of the underwater skybox as a PNG."""

from __future__ import annotations

import argparse

from refrender.commands._common import (add_frame_options, add_scene_options, frame_from_args,
                                        scene_config, simulate_to)
from refrender.errors import shown_path
from refrender.progress import Progress
from refrender.scene.config.limits import MAX_FRAME

HELP = "render one frame of the skybox to a PNG"

DESCRIPTION = f"""\
Render one frame of the underwater skybox: the static scene into the cube-map
G-buffer, the lighting pass (caustics, water surface, fog), then the animated
sun rays, bubbles and seaweed blended on top. The image is deterministic: the
same config, size, frame and camera give the same bytes on every run. The PNG
holds one text chunk, "refrender": JSON of the full config, size, frame, camera,
refrender version and source digest (how to reproduce it). The PNG is RGB, what
a window shows: the framebuffer's alpha is not opacity.
Reaching frame k simulates frames 0..k-1, so k has a limit that depends on the
config (at most {MAX_FRAME:,}; the error says it). The output folder is checked
before anything is rendered.
The first run compiles the pipeline, and says so: under a minute to two on two cores
(with the machine's load), where helper processes, one per further core, compile
shares of the nine programs (REFRENDER_COMPILE_HELPER=0 keeps it to this one;
'refrender warm' compiles it ahead; measured figures: docs/performance.md); later
runs load it from the cache (~/.cache/refrender, or $REFRENDER_CACHE_DIR).
"""

EPILOG = """\
examples:
  refrender render                               # default scene -> underwater.png
  refrender render --size 256 -o small.png
  refrender render --frame 120 --yaw 30 --pitch -10
  refrender render --time 4.8 --config my.cfg    # time in simulated seconds
"""


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("render", help=HELP, description=DESCRIPTION, epilog=EPILOG,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("-o", "--output", default="underwater.png", metavar="PATH",
                   help="PNG file to write (default: underwater.png)")
    add_frame_options(p)
    add_scene_options(p)
    p.set_defaults(run=run)


def run(args) -> int:
    from refrender.precompile import compile_pool
    from refrender.provenance import provenance
    from refrender.scene.config.limits import check_scene
    from refrender.scene.output import check_image_path, save_png, window_image
    from refrender.scene.render import Scene

    cfg = scene_config(args)
    out = check_image_path(args.output)
    frame = frame_from_args(args, cfg)
    # the compile pool starts first: check_scene's generators compile meanwhile, here
    with compile_pool(cfg, args.yaw, args.pitch) as pool:
        check_scene(cfg)
        with Progress(3, "render", enabled=False if args.quiet else None) as bar:
            scene = Scene(cfg)
            bar.advance(note="assets")
            pool.own_share(scene)    # this process's share of the programs, then the helpers'
            pool.wait()
            scene.gbuffer()
            bar.advance(note="G-buffer")
            simulate_to(scene, frame, args.quiet)
            image = scene.render(frame=frame, yaw=args.yaw, pitch=args.pitch)
            bar.advance(note="frame")
    info = provenance(cfg, size=cfg.winSize, frame=frame, yaw=args.yaw, pitch=args.pitch,
                      command=f"refrender render --size {cfg.winSize} --frame {frame} --yaw {args.yaw:g} "
                              f"--pitch {args.pitch:g}")
    save_png(out, window_image(image), info)  # RGB: what a window shows
    print(f"{shown_path(out)}: {image.shape[1]}x{image.shape[0]}, frame {frame}, yaw {args.yaw:g}, pitch {args.pitch:g}")
    return 0
