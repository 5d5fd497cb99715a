"""The one regenerate switch, and the guard that keeps it away from CI.

``REFRENDER_UPDATE_GOLDENS=missing|failed|all`` or ``--update-goldens[=MODE]``
(the option wins). Goldens are written on a developer's machine and reviewed,
never by CI: every way of writing them (the switch, ``accept``, ``remove``) is
refused while $CI says this is CI. CI services set CI=true; CI=false, 0, no, off
or an empty value mean "not CI", as common CI-detection libraries read them.
"""

from __future__ import annotations

import os

from refrender.errors import UserError
from refrender.golden.commands import ENV_VAR

UPDATE_MODES = ("missing", "failed", "all")
CI_OFF = ("", "0", "false", "no", "off")


def running_under_ci(environ=os.environ) -> bool:
    """True when $CI is set to anything but empty, 0, false, no or off (any case)."""
    return environ.get("CI", "").strip().lower() not in CI_OFF


def refuse_under_ci(what: str, environ=os.environ) -> None:
    if running_under_ci(environ):
        raise UserError(f"{what} refused: the environment variable CI is set (CI={environ['CI']!r}); "
                        "goldens are written on a developer machine and reviewed, never by CI "
                        "(CI=false or CI=0 counts as not CI)")


def resolve_update_mode(environ=os.environ, option: str | None = None) -> str | None:
    """The update mode from --update-goldens (wins) or $REFRENDER_UPDATE_GOLDENS; refused under CI."""
    if option is not None:
        mode, source = option, "--update-goldens"
    else:
        mode, source = environ.get(ENV_VAR) or None, ENV_VAR
    if mode is None:
        return None
    if mode not in UPDATE_MODES:
        raise UserError(f"{source}: got {mode!r}, expected one of {', '.join(UPDATE_MODES)}")
    refuse_under_ci(f"{source}={mode}", environ)
    return mode
