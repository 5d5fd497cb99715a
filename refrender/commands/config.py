"""``refrender config``: check a config file, or print the effective settings (docs/original.md section 2).

The parsing and every message live in refrender.scene.config; this module only
wires them to the command line. A bad file raises UserError, which
refrender.cli prints (no traceback) before exiting with status 2.
"""

from __future__ import annotations

import argparse
import sys

from refrender.errors import UserError, one_line, shown_path
from refrender.scene.config import format_config, keywords_markdown, load_config

HELP = "check a scene config file or print the effective settings"

DESCRIPTION = """\
Scene config files hold one keyword=value a line (no spaces around '='); lines
starting with '#' are comments, and whitespace followed by '#' starts a trailing
comment; lines end in LF, CRLF or CR. Absent keywords take their defaults;
unknown keywords, malformed lines, values of the wrong type or out of range,
duplicates, control characters and non-UTF-8 bytes are errors naming the file,
the line and the keyword (exit status 2). So is a config that asks more of a
render than the combined limits allow (bGenNum * bubblesPerGen bubbles, ...), and
one that the generators refuse (rocks that do not fit, heights beyond float32):
'config check' runs every check that a render runs.
"""

EPILOG = """\
examples:
  refrender config check scene.cfg         # prints 'scene.cfg: ok' or the first error
  refrender config show                    # the shipped default, every keyword explained
  refrender config show scene.cfg > full.cfg   # scene.cfg with the defaults filled in
  refrender config keywords                # the keyword reference table (Markdown)
"""


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser(
        "config", help=HELP, description=DESCRIPTION, epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    actions = parser.add_subparsers(dest="action", metavar="ACTION")

    check = actions.add_parser(
        "check", help="validate config files",
        description="Validate each FILE as a render would (values, combined limits, the generators' "
                    "checks): print 'FILE: ok', or the first error in it (file:line: keyword: what was "
                    "expected) and exit with status 2.",
    )
    check.add_argument("files", nargs="+", metavar="FILE", help="config file to check")
    check.set_defaults(action_run=_check)

    show = actions.add_parser(
        "show", help="print the effective settings as a config file",
        description="Print every keyword with its value from FILE (the shipped default if "
                    "FILE is omitted), defaults filled in, each preceded by a comment "
                    "saying what it means. The output is itself a valid config file.",
    )
    show.add_argument("file", nargs="?", metavar="FILE", help="config file (default: the shipped default)")
    show.add_argument("--no-comments", action="store_true",
                      help="print only the keyword=value lines (the text Config.digest() hashes)")
    show.add_argument("--digest", action="store_true",
                      help="print only the settings' sha256 digest (golden-image provenance)")
    show.set_defaults(action_run=_show)

    keywords = actions.add_parser(
        "keywords", help="print the keyword reference (Markdown tables)",
        description="Print every keyword with its type, default, limits and meaning as "
                    "Markdown tables (the tables in docs/config.md).",
    )
    keywords.set_defaults(action_run=_keywords)

    parser.set_defaults(run=run, config_parser=parser)


def run(args) -> int:
    if getattr(args, "action_run", None) is None:
        args.config_parser.print_help()
        return 0
    return args.action_run(args)


def _check(args) -> int:
    from refrender.scene.config.limits import check_scene

    failed = 0
    for path in args.files:
        try:
            check_scene(load_config(path))
        except UserError as exc:
            if len(args.files) == 1:
                raise
            print(f"refrender: error: {one_line(str(exc))}", file=sys.stderr)
            failed += 1
        else:
            print(f"{shown_path(path)}: ok")
    return 2 if failed else 0


def _show(args) -> int:
    cfg = load_config(args.file)
    if args.digest:
        print(cfg.digest())
    else:
        sys.stdout.write(format_config(cfg, comments=not args.no_comments))
    return 0


def _keywords(args) -> int:
    sys.stdout.write(keywords_markdown())
    return 0
