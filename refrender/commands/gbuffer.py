"""``refrender gbuffer``: the cube-map G-buffer as unfolded cube-cross images and exact arrays."""

from __future__ import annotations

import argparse
from pathlib import Path

from refrender.commands._common import add_output_folder, add_scene_options, scene_config
from refrender.errors import shown_path
from refrender.progress import Progress

HELP = "write the cube-map G-buffer (images and exact arrays)"

DESCRIPTION = """\
Render the static scene (sea, sand, rocks) into the cube-map G-buffer and write
each attachment as an unfolded cube cross (color.png, normal.png, position.png,
depth.png: the original's figure of the position, colour and normal textures)
and all of them exactly as gbuffer.npz: arrays (6, N, N, ...) in GL face order
+X, -X, +Y, -Y, +Z, -Z, row 0 = t 0, as a GPU port reads them back. gbuffer.json
records how to reproduce them (the full config, size, refrender version, source
digest).
In the crosses one pixel is one texel, each face is in texture layout (s to the
right, t downward) and labelled with its GL name (faces of 48 px or more), and
neighbouring faces share their edges. depth.png shows the DEPTH24 values as grey
from the nearest object (black) to the farthest (white, and the sea beyond): the
range is gbuffer.json's depth_preview_range.
"""


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("gbuffer", help=HELP, description=DESCRIPTION,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    add_output_folder(p, "it holds nothing but G-buffer files")
    add_scene_options(p, camera=False)
    p.set_defaults(run=run, notice_pass="static")   # the compile notice counts the static programs (cli.py)


# what export_gbuffer writes: the command may replace a folder that holds only these
GBUFFER_FILES = ("color.png", "normal.png", "position.png", "depth.png", "gbuffer.npz", "gbuffer.json")


def run(args) -> int:
    from refrender.provenance import provenance
    from refrender.scene.gbuffer_export import export_gbuffer
    from refrender.scene.config.limits import check_scene
    from refrender.scene.output import OutputFolder
    from refrender.scene.render import Scene

    cfg = scene_config(args)
    folder = OutputFolder(args.output, owns=GBUFFER_FILES.__contains__, what="G-buffer files")
    check_scene(cfg)
    with Progress(2, "gbuffer", enabled=False if args.quiet else None) as bar:
        scene = Scene(cfg)
        bar.advance(note="assets")
        g = scene.gbuffer()
        bar.advance(note="G-buffer")
    info = provenance(cfg, size=g.size, command=f"refrender gbuffer --size {g.size}")
    with folder as tmp:
        names = [p.name for p in export_gbuffer(g, tmp, info)]
    for name in names:
        print(shown_path(Path(args.output) / name))
    return 0
