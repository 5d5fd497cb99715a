"""Per-backend tolerance profiles for GPU ports.

The CPU reference is always compared exactly. A GPU port is compared with the CPU
goldens through named profiles kept in one reviewed file per backend, e.g.
tests/golden/expectations/gl43-mesa.toml, and passed to pytest with
``--golden-expectations=FILE``:

    default_profile = "edges"            # optional; without it: exact

    [profiles.edges]
    mode = "threshold"                   # exact | threshold | fuzzy
    channel = 1                          # per-channel |Δ| (or a list, one per channel)
    position_deviation = 1               # px, dEQP intThresholdPositionDeviationCompare
    max_failing_pixels = 20
    window = [16, 8]                     # at most 8 failing in any 16 x 16 window
    array_ulps = 2                       # float arrays within 2 ULPs
    array_int_max_abs = 4                # integer arrays (DEPTH24 values) within 4

    [profiles.soft]
    mode = "fuzzy"
    threshold = 0.03

    [[cases]]                            # first match wins, in file order
    match = "bubbles/*"                  # fnmatch pattern over "suite/case_id"
    profile = "edges"
    reason = "point-sprite rasterisation differs (issue #NN)"

Tolerances live here, not in test code, so that loosening one is a reviewed diff
with a reason: tolerances spread through test code only grow (matplotlib's
per-architecture tolerance dicts are the cautionary tale; WPT keeps fuzz in
per-implementation metadata for the same reason).
"""

from __future__ import annotations

import fnmatch
import tomllib
from dataclasses import fields
from pathlib import Path

from refrender.errors import UserError
from refrender.golden.compare import Exact, Fuzzy, Threshold

MODES = {"exact": Exact, "threshold": Threshold, "fuzzy": Fuzzy}


def _profile(path: Path, name: str, table: dict):
    where = f"{path}, [profiles.{name}]"
    mode = table.get("mode")
    if mode not in MODES:
        raise UserError(f"{where}: keyword 'mode' is {mode!r}, expected one of {', '.join(MODES)}")
    kind = MODES[mode]
    allowed = {f.name for f in fields(kind)}
    options = {key: value for key, value in table.items() if key != "mode"}
    for key in options:
        if key not in allowed:
            raise UserError(f"{where}: unknown keyword {key!r} for mode {mode}; expected "
                            f"{', '.join(sorted(allowed)) or 'none'}")
    for key in ("window", "channel"):
        if isinstance(options.get(key), list):
            options[key] = tuple(options[key])
    return kind(**options)


class Expectations:
    """Profiles and the case patterns that select them, from one TOML file."""

    def __init__(self, path):
        self.path = Path(path)
        try:
            data = tomllib.loads(self.path.read_text(encoding="utf-8"))
        except FileNotFoundError:
            raise UserError(f"--golden-expectations: {self.path} does not exist") from None
        except tomllib.TOMLDecodeError as exc:
            raise UserError(f"{self.path}: not valid TOML ({exc})") from None
        self.profiles = {name: _profile(self.path, name, table)
                         for name, table in data.get("profiles", {}).items()}
        self.profiles.setdefault("exact", Exact())
        self.default = self._named(data.get("default_profile", "exact"), "default_profile")
        self.cases = []
        for i, rule in enumerate(data.get("cases", [])):
            if "match" not in rule or "profile" not in rule:
                raise UserError(f"{self.path}, [[cases]] #{i + 1}: expected keywords 'match' and 'profile'")
            self.cases.append((rule["match"], self._named(rule["profile"], f"[[cases]] #{i + 1} profile"),
                               rule.get("reason", "")))

    def _named(self, name, keyword):
        if name not in self.profiles:
            raise UserError(f"{self.path}: {keyword} {name!r} is not a profile; expected one of "
                            f"{', '.join(sorted(self.profiles))}")
        return self.profiles[name]

    def profile_for(self, case: str):
        """The profile for a case: the first matching [[cases]] rule, else the default."""
        for pattern, profile, _reason in self.cases:
            if fnmatch.fnmatchcase(case, pattern):
                return profile
        return self.default
