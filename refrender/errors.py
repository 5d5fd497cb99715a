"""Errors that are the user's mistake: the CLI prints them in one line and exits 2."""


class UserError(Exception):
    """A problem with the user's input (a config file, an option, a path).

    The message must say where (file, line, keyword) and what was expected;
    the CLI prints it without a traceback and exits with status 2.
    """
