"""The --dask and --chunk options of the commands that can run on Dask (no Dask import here)."""

from __future__ import annotations

from refrender.errors import UserError

MAX_CHUNK_OPTION = 1000
MAX_CHUNK_BYTES = 2 ** 30  # of RGBA frames in one task's result (a worker holds two)


def add_dask_options(parser, chunk: bool = True) -> None:
    parser.add_argument("--dask", metavar="local:N|tcp://HOST:PORT",
                        help="render on Dask distributed: N worker processes on this machine, or the "
                             "workers of the scheduler at that address (needs the dask extra: "
                             "pip install 'refrender[dask]'); the output is byte-identical")
    if chunk:
        parser.add_argument("--chunk", type=int, metavar="N",
                            help=f"with --dask: frames per task, 1 to {MAX_CHUNK_OPTION} (default: from "
                                 "the frame count, size and workers)")


def check_dask_options(args, size: int | None = None) -> None:
    """UserError for a bad --dask or --chunk (and --dask without Dask installed); with the frame
    size, a chunk's frames are bounded to MAX_CHUNK_BYTES."""
    from refrender.distributed.executor import check_spec

    check_spec(args.dask)
    chunk = getattr(args, "chunk", None)
    if chunk is None:
        return
    if not args.dask:
        raise UserError(f"--chunk {chunk}: only with --dask")
    if not 1 <= chunk <= MAX_CHUNK_OPTION:
        raise UserError(f"--chunk {chunk}: expected 1 to {MAX_CHUNK_OPTION} frames per task")
    if size is not None and chunk * 4 * size * size > MAX_CHUNK_BYTES:
        fit = max(1, MAX_CHUNK_BYTES // (4 * size * size))
        raise UserError(f"--chunk {chunk}: {chunk} frames of {size}x{size} are {chunk * 4 * size * size:,} bytes "
                        f"in one task's result, expected at most {MAX_CHUNK_BYTES:,}; give at most {fit}")
