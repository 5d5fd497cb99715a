"""``refrender serve``: look around the skybox in a browser, as the original's window did."""

from __future__ import annotations

import argparse
import sys

from refrender.errors import UserError
from refrender.web.app import CACHE_MIB

HELP = "a local web app: drag to look around, play the animation, click a pixel for its history"

DESCRIPTION = """\
Serve a page on this machine where the skybox animates and the mouse turns the
camera, as in the original program: drag to change yaw and pitch, play or pause,
pick a frame with the slider, show the frame, any G-buffer attachment, any lighting
term, any animated object, or the targets after any GL event, and click a pixel
to read its history (what 'refrender explain' prints). The G-buffer is rendered
once per size and cached (the least recently used sizes dropped beyond --cache-mib),
so turning the view re-runs only the final and animated passes.

Binds to 127.0.0.1 unless --host says otherwise, and answers only requests that
name it (Host: 127.0.0.1:PORT or localhost:PORT; another name gets 421). At most
32 connections at once; a request's headers must arrive within 10 s, and a
connection idle for 10 s is closed (docs/explain.md, "Security and limits").
"""

EPILOG = """\
examples:
  refrender serve                      # then open http://127.0.0.1:8000/
  refrender serve --port 9000 --config my.cfg
  refrender serve --cache-mib 1024             # keep more sizes, and serve up to 2528 px
"""


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("serve", help=HELP, description=DESCRIPTION, epilog=EPILOG,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--host", default="127.0.0.1", help="address to bind (default 127.0.0.1, this machine only; "
                   "another address makes the page reachable from the network)")
    p.add_argument("--port", type=int, default=8000, metavar="N", help="TCP port, 0 for any free one (default 8000)")
    p.add_argument("--config", metavar="FILE", help="scene config file (default: the shipped default)")
    p.add_argument("--max-size", type=int, metavar="N", help="largest image size a request may ask for "
                   "(default: winSize's limit, or less where that size's G-buffer exceeds --cache-mib)")
    p.add_argument("--cache-mib", type=int, default=CACHE_MIB, metavar="N",
                   help=f"memory for cached G-buffers, in MiB (default {CACHE_MIB}: sizes up to about 1260 px)")
    p.set_defaults(run=run)


def run(args) -> int:
    from refrender.scene.config import load_config
    from refrender.scene.config.limits import check_scene
    from refrender.web.app import MAX_SIZE, App
    from refrender.web.server import is_loopback, serve

    if not 0 <= args.port <= 65535:
        raise UserError(f"--port {args.port}: expected 0 to 65535")
    max_size = MAX_SIZE if args.max_size is None else args.max_size
    if not 1 <= max_size <= MAX_SIZE:
        raise UserError(f"--max-size {max_size}: expected 1 to {MAX_SIZE}")
    if not 1 <= args.cache_mib <= 1 << 20:
        raise UserError(f"--cache-mib {args.cache_mib}: expected 1 to {1 << 20} MiB")
    cfg = load_config(args.config)
    check_scene(cfg)
    if not is_loopback(args.host):
        print(f"refrender serve: binding to {args.host}: the page is reachable from other machines", file=sys.stderr)
    try:
        app = App(cfg, max_size, cache_bytes=args.cache_mib << 20)
        serve(app, args.host, args.port)
    except OSError as exc:
        raise UserError(f"--host {args.host} --port {args.port}: cannot listen ({exc.strerror or exc})") from None
    return 0
