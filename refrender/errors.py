"""Errors that are the user's mistake: the CLI prints them in one line and exits 2.

Messages quote what the user wrote through ``shown``, so that a control byte in a
config line or a file name never reaches the terminal raw and a 100,000-character
value does not become a 100 KB message.
"""

from __future__ import annotations

SHOWN_MAX = 60  # characters of a quoted value; longer ones are cut with an ellipsis
MESSAGE_MAX = 400  # characters of a whole message (refrender.cli cuts it there)


class UserError(Exception):
    """A problem with the user's input (a config file, an option, a path).

    The message must say where (file, line, keyword) and what was expected;
    the CLI prints it without a traceback and exits with status 2.
    """


class Terminated(BaseException):
    """SIGTERM arrived (refrender.cli turns it into this, as Python turns SIGINT into
    KeyboardInterrupt), so that every writer's clean-up runs before the exit (status 143)."""


def escaped(text: str) -> str:
    """text with every non-printable character (control bytes, line and paragraph
    separators, bidi overrides) written as a Python escape (\\x1b, \\u2028); printable
    text, non-ASCII letters included, is left as it is."""
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


def cut(text: str, limit: int = SHOWN_MAX) -> str:
    """text cut to about ``limit`` characters with an ellipsis that says how much was left out."""
    if len(text) <= limit:
        return text
    keep = max(limit - 20, 8)
    return f"{text[:keep]}... ({len(text)} characters)"


def shown(value, limit: int = SHOWN_MAX) -> str:
    """A user's value quoted for a message: repr-style quotes, escaped, cut when long."""
    text = value if isinstance(value, str) else str(value)
    return "'" + cut(escaped(text).replace("'", "\\'"), limit) + "'"


def shown_path(path) -> str:
    """A path for a message, unquoted (as before) but escaped and cut."""
    return cut(escaped(str(path)), 2 * SHOWN_MAX)


def one_line(message: str) -> str:
    """The final form of a message: escaped (so one line, no control bytes) and at most MESSAGE_MAX."""
    return cut(escaped(message), MESSAGE_MAX)
