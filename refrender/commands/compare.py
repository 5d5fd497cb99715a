"""``refrender compare``: judge a port's run folder against refrender, stage by stage."""

from __future__ import annotations

import argparse

from refrender.distributed.options import add_dask_options

HELP = "compare a port's output (the exchange layout) with refrender, stage by stage"

DESCRIPTION = """\
Read a port's run folder (the exchange layout of docs/porting.md: run.json and one file
per stage), render the same stages with refrender from run.json's config, size, frame
and camera, and judge each stage under a tolerance profile:

  exact   bit-identical (the shipped port on Mesa llvmpipe meets it)
  gpu     the freedoms GL 4.3 and GLSL 4.30 leave a conformant GPU (docs/porting.md)

For each stage it prints the share of bit-identical values, the share within the
profile, the largest difference per channel and the first failing pixel or texel.
--report writes one self-contained HTML page (refrender, port, difference and mask
side by side, a flip toggle, a magnified crop of the first difference) and a JSON
summary beside it.

Exit status: 0 every stage within the profile, 1 some stage is not, 2 bad input (the
folder's layout, sizes or missing stages, named one by one).
"""

EPILOG = """\
examples:
  refrender compare run48/                              # the exact profile
  refrender compare run48/ --profile gpu --report report.html
  refrender compare run48/ --stages 'gbuffer/*'         # only the G-buffer
  refrender compare run48/ --profile my-profile.toml    # a profile of your own (same form)
  refrender compare runs/*/ --profile gpu --dask local:4  # many runs, one line each
"""


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("compare", help=HELP, description=DESCRIPTION, epilog=EPILOG,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("folder", metavar="DIR", nargs="+", help="the port's run folder (several: each is a "
                   "case, one line each, on --dask if given)")
    p.add_argument("--profile", default="exact", metavar="NAME|FILE",
                   help="exact (default), gpu, or a profile TOML file")
    p.add_argument("--report", metavar="OUT.html", help="write the HTML report there and OUT.json beside it")
    p.add_argument("--stages", metavar="PATTERNS", help="only the stages matching these comma-separated "
                   "patterns (default: those run.json lists, else every stage)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar, no table: the verdict line only")
    add_dask_options(p, chunk=False)
    p.set_defaults(run=run)


def _selection(args, folder):
    from refrender.port import layout

    if args.stages:
        return layout.select_stages(args.stages.split(","))
    meta, _ = layout.read_meta(folder)
    return layout.listed_stages(meta, f"{folder}/run.json") or layout.stages()


def _check_report(report) -> None:
    """UserError unless OUT.html and OUT.json can be written where --report says (checked
    before the long work, by creating and removing a file there)."""
    import os
    import tempfile
    from pathlib import Path

    from refrender.errors import UserError, shown_path

    if not report.endswith(".html"):
        raise UserError(f"--report {shown_path(report)}: expected a file name ending in .html")
    path = Path(report)
    parent = path.resolve().parent
    if not parent.is_dir():
        raise UserError(f"--report {shown_path(report)}: folder {shown_path(path.parent)} does not exist")
    for target in (path, path.with_suffix(".json")):
        if target.is_dir():
            raise UserError(f"--report {shown_path(report)}: {shown_path(target)} is a folder")
    try:
        fd, probe = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".probe", dir=parent)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise UserError(f"--report {shown_path(report)}: cannot write in {shown_path(parent)} "
                        f"({exc.strerror or exc})") from None


def _table(outcome) -> str:
    lines = [f"{'stage':<26} {'identical':>9} {'within':>8}  max |diff| per channel   first failure"]
    for r in outcome.results:
        f = r.figures
        diff = " ".join(f"{c}={v:.3g}" if isinstance(v, float) else f"{c}={v}" for c, v in f["max_abs_diff"].items())
        first = f["first_failure"]["where"] if f["first_failure"] else "-"
        lines.append(f"{r.stage.name:<26} {100 * f['identical_share']:8.3f}% {100 * f['within_share']:7.3f}%  "
                     f"{diff:<24} {first}")
    return "\n".join(lines)


def run(args) -> int:
    from refrender.errors import UserError, shown_path
    from refrender.inputfiles import for_terminal
    from refrender.port.compare import compare_run, reproduce_commands, stage_work
    from refrender.port.layout import read_run, stages
    from refrender.port.profiles import load_profile
    from refrender.progress import Progress

    profile = load_profile(args.profile)
    if args.report:
        _check_report(args.report)
    if len(args.folder) > 1 or args.dask:
        return _run_cases(args, profile)
    args.folder = args.folder[0]
    select = _selection(args, args.folder)
    run_folder = read_run(args.folder, select)
    work = stage_work(select, profile, run_folder.meta["gl"].get("GL_SUBPIXEL_BITS"),
                      all(s.name in run_folder.arrays for s in stages() if s.is_face))
    with Progress(work, "compare", enabled=False if args.quiet else None) as bar:
        outcome = compare_run(run_folder, profile, select, advance=lambda note="": bar.advance(note=note))
    outcome.commands = reproduce_commands(run_folder, args.profile, args.report,
                                          args.stages.split(",") if args.stages else None)
    if not args.quiet:
        print(_table(outcome))
    if args.report:
        from refrender.port.report import write_report

        try:
            html_path, json_path = write_report(args.report, outcome)
        except OSError as exc:  # the place became unwritable since _check_report
            raise UserError(f"--report {shown_path(args.report)}: cannot write it ({exc.strerror or exc})") from None
        print(f"report: {for_terminal(html_path)} (summary {for_terminal(json_path)})")
    n = len(outcome.results)
    if outcome.passed:
        print(f"PASS: {n} of {n} stages within profile '{for_terminal(profile.name)}' "
              f"({for_terminal(run_folder.meta['gl']['GL_RENDERER'])})")
        return 0
    bad = outcome.failing()
    print(f"FAIL: {len(bad)} of {n} stages outside profile '{for_terminal(profile.name)}': {', '.join(bad)}")
    return 1


def _run_cases(args, profile) -> int:
    """Several runs (or one on Dask), each a case on the executor (refrender.distributed.cases)."""
    from refrender.distributed.cases import compare_cases, print_cases
    from refrender.distributed.executor import open_executor
    from refrender.distributed.options import check_dask_options
    from refrender.errors import UserError
    from refrender.progress import Progress

    if args.report:
        raise UserError(f"--report {args.report}: with one run folder only (and without --dask)")
    check_dask_options(args)
    selections = [_selection(args, folder) for folder in args.folder]
    with Progress(len(args.folder) + 1, "compare", enabled=False if args.quiet else None) as bar:
        with open_executor(args.dask) as executor:
            bar.advance(note=f"{executor.where} ready")
            results = compare_cases(executor, args.folder, selections, profile,
                                    advance=lambda note="": bar.advance(note=note))
    return print_cases(results, profile, args.quiet)
