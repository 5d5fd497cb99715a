"""``refrender assets``: write every generated texture and buffer.

The generation lives in refrender.scene.generate.assets; this module wires it to the
command line. The folder gets one PNG per texture for people and the bundle
``assets.npz`` + ``assets.json`` for GPU ports (layout: docs/assets.md).
"""

from __future__ import annotations

import argparse

from refrender.errors import shown_path
from refrender.scene.generate.assets import build_assets, export_assets
from refrender.scene.config import load_config
from refrender.scene.config.limits import check_scene
from refrender.scene.output import OutputFolder

HELP = "write every generated texture and buffer (PNGs and an npz + JSON bundle)"

DESCRIPTION = """\
Builds the scene's procedural assets (sand and rock meshes, rock offsets, seaweed
bundles, bubble generators, particle start states, and the sand, green, rock,
seaweed, bubble, ray and caustics textures) from the config and writes them:
NAME.png for each texture (upright; 3D textures as a mosaic of slices) and one
bundle, assets.npz + assets.json, that holds every array exactly as the renderer
uploads it, with its dtype, shape, GL format, sampler state and sha256.
The folder is written as a whole: into a temporary sibling, renamed into place
when complete (an existing folder is replaced only if it holds nothing but
PNGs and a bundle), so a failure or an interrupt leaves nothing behind.
"""

EPILOG = """\
examples:
  refrender assets -o assets/                      # the default scene
  refrender assets -o big/ --config scene.cfg      # another config
"""


BUNDLE_FILES = ("assets.npz", "assets.json")


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser(
        "assets", help=HELP, description=DESCRIPTION, epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("-o", "--output", metavar="DIR", required=True,
                        help="output folder (created if missing; an existing one is replaced as a whole, and "
                             "only if it holds nothing but a bundle's files)")
    parser.add_argument("--config", metavar="FILE", default=None, help="scene config file (default: the shipped one)")
    parser.set_defaults(run=run)


def bundle_file(name: str) -> bool:
    """A file that export_assets writes: the bundle or a texture's PNG."""
    return name in BUNDLE_FILES or name.endswith(".png")


def run(args) -> int:
    cfg = load_config(args.config)
    folder = OutputFolder(args.output, owns=bundle_file, what="asset bundle files", marker="assets.json")
    check_scene(cfg)
    assets = build_assets(cfg)
    with folder as tmp:
        paths = export_assets(assets, tmp)
    print(f"wrote {len(paths)} files to {shown_path(args.output)}")
    return 0
