"""``refrender sweep``: every combination of configs, sizes, frames and cameras a sweep file names."""

from __future__ import annotations

import argparse
import sys

from refrender.distributed.options import add_dask_options, check_dask_options

HELP = "render every config x size x frame x camera of a sweep file (TOML), resumably"

DESCRIPTION = """\
Read a sweep file (TOML: configs, sizes, frames, cameras and the stages to write;
docs/distributed.md, "Sweep files") and render every combination, an item, into
DIR/<item>/: a run folder of the exchange layout (run.json and one file per stage,
as 'refrender compare' reads them). DIR/index.json lists every item with its
status, parameters and the sha256 of each stage.

Everything is checked before any rendering: the file, every config, every frame,
the item count and the pixels of all items together. A rerun reuses each item
whose folder holds the same provenance (refrender version and sources, library
versions, config, size, frame, camera, stages) and files that still hash to what it
recorded; the others are rendered again. A failed item is reported with its error
and the others go on; the exit status is then 1. Each item's folder is written
whole or not at all, so an interrupted sweep resumes where it stopped, even one
interrupted before it wrote its index: a folder of item folders is taken as a
sweep's. What a killed run leaves in DIR (hidden .ITEM.PID-HOST.RANDOM.tmp folders)
the next run removes, once that process is gone.
"""

EPILOG = """\
examples:
  refrender sweep sweep.toml -o sweep/
  refrender sweep sweep.toml -o sweep/ --dask local:8
  refrender sweep sweep.toml -o sweep/ --dask tcp://scheduler:8786
  refrender compare sweep/default-s64-f00024-y0-p0/     # one item, as a port's run
"""


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("sweep", help=HELP, description=DESCRIPTION, epilog=EPILOG,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("spec", metavar="SPEC.toml", help="the sweep file")
    p.add_argument("-o", "--output", required=True, metavar="DIR", help="the sweep's folder (made if missing)")
    add_dask_options(p, chunk=False)
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.set_defaults(run=run)


def run(args) -> int:
    from pathlib import Path

    from refrender.distributed.executor import open_executor
    from refrender.distributed.sweep import check_sweep_folder, run_sweep, write_index
    from refrender.distributed.sweep_spec import load_spec
    from refrender.errors import shown_path
    from refrender.progress import Progress

    items = load_spec(args.spec)
    out = Path(args.output)
    check_sweep_folder(out)
    check_dask_options(args)
    with Progress(len(items), "sweep", enabled=False if args.quiet else None) as bar:
        with open_executor(args.dask) as executor:
            bar.note(f"{executor.where} ready")
            entries = run_sweep(items, out, executor, advance=lambda note="": bar.advance(note=note))
    index = write_index(out, Path(args.spec), entries)
    failed = [e for e in entries if e["status"] == "failed"]
    for entry in failed:
        print(f"refrender: item {entry['id']} failed: {entry['error']}", file=sys.stderr)
    counts = {s: sum(e["status"] == s for e in entries) for s in ("rendered", "reused", "failed")}
    print(f"{shown_path(index)}: {len(entries)} items: {counts['rendered']} rendered, {counts['reused']} reused, "
          f"{counts['failed']} failed")
    return 1 if failed else 0
