"""CLI subcommands. Each module defines ``add_parser(subparsers)`` and ``run(args) -> int``.

``refrender.cli`` lists the modules in ``COMMANDS``; a module that is missing or
fails to import is reported, not hidden.
"""
