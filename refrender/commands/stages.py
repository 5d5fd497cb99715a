"""``refrender stages -o DIR``: every pass and buffer of one frame as a captioned stage book."""

from __future__ import annotations

import argparse
from pathlib import Path

from refrender.commands._common import (add_frame_options, add_output_folder, add_scene_options, frame_from_args,
                                        scene_config, simulate_to)
from refrender.errors import shown_path
from refrender.progress import Progress

HELP = "write every pass and buffer of a frame as images, with an index.html that walks through them"

DESCRIPTION = """\
Write the stage book of one frame: the static pass's G-buffer (albedo, normal,
position, depth) as unfolded cube crosses with the faces labelled, the G-buffer
as it stood after each static draw, each lighting term of the final pass, each
animated object, the window after each animated draw, and the frame, in the order
the pipeline runs. index.html shows them with captions and the frame's events
(every GL command); it opens from disk. stages.json lists the images and the
settings, events.json the events.
"""


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("stages", help=HELP, description=DESCRIPTION,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    add_output_folder(p, "it is a previous stage book")
    add_frame_options(p)
    add_scene_options(p)
    p.set_defaults(run=run)


def run(args) -> int:
    from refrender.scene.config.limits import check_scene
    from refrender.scene.output import OutputFolder
    from refrender.scene.render import Scene
    from refrender.scene.stagebook import MARKER, NAME, stage_pages, write_stage_book

    cfg = scene_config(args)
    folder = OutputFolder(args.output, owns=NAME.fullmatch, what="stage book files", marker=MARKER)
    frame = frame_from_args(args, cfg)
    check_scene(cfg)
    from refrender.scene.frame.driver import Shot
    from refrender.scene.frame.passes import draws

    with Progress(4 + 6 * len(draws("static")), "stages", enabled=False if args.quiet else None) as bar:
        scene = Scene(cfg)
        simulate_to(scene, frame, args.quiet)
        bar.advance(note="assets")
        shot = Shot(frame, args.yaw, args.pitch, cfg.winSize)
        pages = stage_pages(scene, shot, lambda note: bar.advance(note=note))
        info = shot._asdict()
        with folder as tmp:
            write_stage_book(tmp, pages, info, scene.events(frame))
    print(shown_path(Path(args.output) / "index.html"))
    return 0
