"""``refrender gbuffer``: the cube-map G-buffer as unfolded cube-cross images and exact arrays (issue 4)."""

from __future__ import annotations

import argparse

from refrender.commands._common import add_scene_options, scene_config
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
In the crosses each face is in texture layout (s to the right, t downward) and
neighbouring faces share their edges.
"""


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("gbuffer", help=HELP, description=DESCRIPTION,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("-o", "--output", required=True, metavar="DIR", help="folder to write (created if missing)")
    add_scene_options(p, camera=False)
    p.set_defaults(run=run)


def run(args) -> int:
    from pathlib import Path

    from refrender.errors import UserError
    from refrender.provenance import provenance
    from refrender.scene.gbuffer_export import export_gbuffer
    from refrender.scene.render import Scene

    cfg = scene_config(args)
    out = Path(args.output)
    if out.exists() and not out.is_dir():
        raise UserError(f"{out}: exists and is not a folder")
    with Progress(2, "gbuffer", enabled=False if args.quiet else None) as bar:
        scene = Scene(cfg)
        bar.advance(note="assets")
        g = scene.gbuffer()
        bar.advance(note="G-buffer")
    out.mkdir(parents=True, exist_ok=True)
    for path in export_gbuffer(g, out, provenance(cfg, size=g.size,
                                                  command=f"refrender gbuffer --size {g.size}")):
        print(path)
    return 0
