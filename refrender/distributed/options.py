"""The --dask and --chunk options of the commands that can run on Dask (no Dask import here)."""

from __future__ import annotations

from refrender.errors import UserError

MAX_CHUNK_OPTION = 1000


def add_dask_options(parser, chunk: bool = True) -> None:
    parser.add_argument("--dask", metavar="local:N|tcp://HOST:PORT",
                        help="render on Dask distributed: N worker processes on this machine, or the "
                             "workers of the scheduler at that address (needs the dask extra: "
                             "pip install 'refrender[dask]'); the output is byte-identical")
    if chunk:
        parser.add_argument("--chunk", type=int, metavar="N",
                            help=f"with --dask: frames per task, 1 to {MAX_CHUNK_OPTION} (default: from "
                                 "the frame count, size and workers)")


def check_dask_options(args) -> None:
    """UserError for a bad --dask or --chunk (and --dask without Dask installed)."""
    from refrender.distributed.executor import check_spec

    check_spec(args.dask)
    chunk = getattr(args, "chunk", None)
    if chunk is not None:
        if not args.dask:
            raise UserError(f"--chunk {chunk}: only with --dask")
        if not 1 <= chunk <= MAX_CHUNK_OPTION:
            raise UserError(f"--chunk {chunk}: expected 1 to {MAX_CHUNK_OPTION} frames per task")
