"""The scene's config file: parse, validate and format it (SCENE.md section 2).

The format is the original's: one ``keyword=value`` a line, checked against the
keyword table in refrender.scene.keywords. refrender's choices where SCENE.md
leaves one open (docs/config.md says the same to users):

- Leading and trailing whitespace of a line is ignored; a line that is blank or
  whose first non-blank character is ``#`` is a comment.
- Trailing comments are allowed: whitespace followed by ``#`` ends the value
  (``winSize=800  # px``). A ``#`` glued to the value is part of it, so
  ``winSize=800#px`` is an error, not a silent 800.
- No whitespace on either side of ``=``; keywords are case-sensitive (the
  original's spellings); an alias (``sHeigh``) means its keyword.
- A keyword given twice (or a keyword and its alias) is an error naming both
  lines: "last wins" would hide a typo'd copy-paste.
- uint: decimal digits only. float: a decimal number (``1``, ``-0.5``, ``.5``,
  ``1e-3``), finite in float32 because the pipeline computes in float32 like
  GLSL; -0 reads as 0. vec3: three floats separated by commas (spaces around
  a comma allowed).
- The file is UTF-8 (a leading byte-order mark is skipped); lines end in LF or CRLF.

``Config`` is a frozen dataclass built from the table, one attribute per keyword;
``format_config`` writes the canonical text, ``Config.digest()`` hashes it.
"""

from __future__ import annotations

import codecs
import dataclasses
import difflib
import hashlib
import numbers
import re
from pathlib import Path

import numpy as np

from refrender.errors import UserError
from refrender.scene.keywords import KEYWORDS, Keyword

DEFAULT_PATH = Path(__file__).resolve().parents[1] / "data" / "default.cfg"

# Largest finite float32: values beyond it would become inf in the pipeline.
FLOAT32_MAX = 3.4028234663852886e38
FLOAT32_MIN_NORMAL = 1.1754943508222875e-38

# keyword or alias -> its Keyword
BY_NAME: dict[str, Keyword] = {}
for _kw in KEYWORDS:
    for _name in (_kw.name, *_kw.aliases):
        BY_NAME[_name] = _kw

_UINT = re.compile(r"[0-9]+")
_FLOAT = re.compile(r"[+-]?([0-9]+(\.[0-9]*)?|\.[0-9]+)([eE][+-]?[0-9]+)?")
_TRAILING_COMMENT = re.compile(r"\s#")

EXPECTED = {
    "uint": "an unsigned integer (decimal digits only)",
    "float": "a finite decimal number such as 0.5, -2 or 1e-3",
    "vec3": "three numbers separated by commas, such as 0.3,1,0.2",
}


# ----------------------------------------------------------------- values

def limits_phrase(kw: Keyword) -> str:
    """The keyword's limits in words ("1 to 4096", "more than 0.0"), or "" if none."""
    show = (lambda v: str(int(v))) if kw.type == "uint" else (lambda v: repr(float(v)))
    low = None if kw.lo is None else ("more than " if kw.lo_open else "at least ") + show(kw.lo)
    high = None if kw.hi is None else "at most " + show(kw.hi)
    if low and high:
        if not kw.lo_open:
            return f"{show(kw.lo)} to {show(kw.hi)}"
        return f"{low} and {high}"
    if kw.direction:
        return "non-zero length"
    return low or high or ""


def _check_limits(kw: Keyword, number: float, where: str, shown: str) -> None:
    too_low = kw.lo is not None and (number <= kw.lo if kw.lo_open else number < kw.lo)
    too_high = kw.hi is not None and number > kw.hi
    if too_low or too_high:
        why = f" ({kw.why})" if kw.why else ""
        raise UserError(f"{where}: {kw.name}: {shown} is out of range, expected {limits_phrase(kw)}{why}")


def _parse_float(kw: Keyword, text: str, where: str, context: str = "") -> float:
    """One float; context (" in '0,x,0'") places a vec3 component in its value."""
    got = repr(text) + context
    if not _FLOAT.fullmatch(text):
        if text.lower().lstrip("+-") in ("nan", "inf", "infinity"):
            raise UserError(f"{where}: {kw.name}: expected a finite number, got {got} "
                            "(NaN and infinity are not allowed)")
        raise UserError(f"{where}: {kw.name}: expected {EXPECTED['float']}, got {got}")
    value = float(text) + 0.0  # -0 reads as 0: equal configs must have equal digests
    if not abs(value) <= FLOAT32_MAX:
        raise UserError(f"{where}: {kw.name}: {text}{context} is too large, expected a magnitude of at "
                        f"most {FLOAT32_MAX!r} (the pipeline computes in float32)")
    _check_limits(kw, value, where, text + context)
    return value


def _check_direction(kw: Keyword, vector: tuple, where: str) -> None:
    """A direction must have a length that float32 can normalise (not zero, no overflow)."""
    length2 = sum(v * v for v in vector)
    if not FLOAT32_MIN_NORMAL <= length2 <= FLOAT32_MAX:
        raise UserError(f"{where}: {kw.name}: {format_value(kw, vector)} cannot be normalised in float32, "
                        "expected a direction of non-zero length (about 1e-19 to 1e19)")


def parse_value(kw: Keyword, text: str, where: str):
    """Text of one value -> int, float or tuple of 3 floats; UserError if it is not valid."""
    shown = repr(text)
    if text == "":
        raise UserError(f"{where}: {kw.name}: empty value, expected {EXPECTED[kw.type]}")
    if kw.type == "uint":
        if not _UINT.fullmatch(text):
            raise UserError(f"{where}: {kw.name}: expected {EXPECTED['uint']}, got {shown}")
        value = int(text)
        _check_limits(kw, value, where, text)
        return value
    if kw.type == "float":
        return _parse_float(kw, text, where)
    parts = text.split(",")
    if len(parts) != 3 or any(p.strip() == "" for p in parts):
        raise UserError(f"{where}: {kw.name}: expected {EXPECTED['vec3']}, got {shown}")
    vector = tuple(_parse_float(kw, p.strip(), where, f" in {shown}") for p in parts)
    if kw.direction:
        _check_direction(kw, vector, where)
    return vector


def check_value(kw: Keyword, value, where: str):
    """A Python value given for kw (Config(...), cfg.replace) -> its normal form, or UserError."""
    def number(v, kind):
        # numbers.* so that numpy scalars (np.int64, np.float32) are accepted too
        ok = isinstance(v, numbers.Integral) if kind == "uint" else isinstance(v, numbers.Real)
        if isinstance(v, (bool, np.bool_)) or not ok:
            raise UserError(f"{where}: {kw.name}: expected {EXPECTED[kw.type]}, got {v!r}")
        if kind == "uint":
            if v < 0:
                raise UserError(f"{where}: {kw.name}: expected {EXPECTED['uint']}, got {v!r}")
            _check_limits(kw, int(v), where, repr(v))
            return int(v)
        try:
            text = repr(float(v))
        except OverflowError:  # an int beyond float range
            text = "inf"
        return _parse_float(kw, text, where)

    if kw.type != "vec3":
        return number(value, kw.type)
    if isinstance(value, np.ndarray) and value.shape == (3,):
        value = value.tolist()
    if not isinstance(value, (tuple, list)) or len(value) != 3:
        raise UserError(f"{where}: {kw.name}: expected {EXPECTED['vec3']}, got {value!r}")
    vector = tuple(number(v, "float") for v in value)
    if kw.direction:
        _check_direction(kw, vector, where)
    return vector


def format_value(kw: Keyword, value) -> str:
    """The canonical text of a value: repr() for floats, so it parses back exactly."""
    if kw.type == "uint":
        return str(value)
    if kw.type == "float":
        return repr(float(value))
    return ",".join(repr(float(v)) for v in value)


# ----------------------------------------------------------------- Config

def _post_init(self) -> None:
    for kw in KEYWORDS:
        object.__setattr__(self, kw.name, check_value(kw, getattr(self, kw.name), "Config"))


def _replace(self, **changes) -> "Config":
    """A copy with some keywords changed (aliases allowed), validated like a file's values."""
    named = {}
    for name, value in changes.items():
        if name == "source":
            named["source"] = value
            continue
        kw = lookup_keyword(name, "Config.replace")
        named[kw.name] = check_value(kw, value, "Config.replace")
    return dataclasses.replace(self, **named)


def _digest(self) -> str:
    """sha256 (hex) of the canonical text without comments: the golden images' provenance."""
    return hashlib.sha256(format_config(self, comments=False).encode("utf-8")).hexdigest()


def _items(self) -> list[tuple[str, object]]:
    """(keyword, value) in table order."""
    return [(kw.name, getattr(self, kw.name)) for kw in KEYWORDS]


_PY_TYPES = {"uint": int, "float": float, "vec3": tuple}

Config = dataclasses.make_dataclass(
    "Config",
    [(kw.name, _PY_TYPES[kw.type], dataclasses.field(default=kw.default)) for kw in KEYWORDS]
    + [("source", object, dataclasses.field(default=None, compare=False))],
    frozen=True,
    namespace={"__post_init__": _post_init, "replace": _replace, "digest": _digest, "items": _items},
)
Config.__module__ = __name__  # make_dataclass's module= is Python 3.12+
Config.__doc__ = """The scene's settings: one attribute per keyword (original spellings).

``source`` is the file it was read from (None when built in code); it takes no
part in equality or the digest.
"""


# ----------------------------------------------------------------- files

def lookup_keyword(name: str, where: str) -> Keyword:
    """The Keyword for a name or alias; UserError suggesting the closest one otherwise."""
    if name in BY_NAME:
        return BY_NAME[name]
    by_lower = {n.lower(): n for n in BY_NAME}
    close = [by_lower[name.lower()]] if name.lower() in by_lower else \
        difflib.get_close_matches(name, list(BY_NAME), n=1, cutoff=0.6)
    hint = f" (did you mean '{close[0]}'?)" if close else " ('refrender config show' lists every keyword)"
    raise UserError(f"{where}: unknown keyword {name!r}{hint}")


def _decode(data: bytes, filename: str) -> str:
    skip = len(codecs.BOM_UTF8) if data.startswith(codecs.BOM_UTF8) else 0
    try:
        return data[skip:].decode("utf-8")
    except UnicodeDecodeError as exc:
        offset = skip + exc.start
        line = data.count(b"\n", 0, offset) + 1
        column = offset - (data.rfind(b"\n", 0, offset) + 1) + 1
        raise UserError(f"{filename}:{line}: byte 0x{data[offset]:02x} at offset {offset} (column {column}) "
                        "is not UTF-8; save the file as UTF-8") from None


def parse_settings(text: str | bytes, filename: str) -> dict[str, object]:
    """The settings a config text gives, {keyword: value}; absent keywords are left out."""
    if isinstance(text, bytes):
        text = _decode(text, filename)
    text = text.removeprefix("\ufeff")
    values: dict[str, object] = {}
    first_seen: dict[str, tuple[int, str]] = {}
    for number, line in enumerate(text.split("\n"), start=1):
        setting = line.strip()
        if not setting or setting.startswith("#"):
            continue
        comment = _TRAILING_COMMENT.search(setting)
        if comment:
            setting = setting[:comment.start()].rstrip()
        where = f"{filename}:{number}"
        if "=" not in setting:
            raise UserError(f"{where}: {setting!r}: expected keyword=value, found no '='")
        name, value = setting.split("=", 1)
        if name != name.rstrip() or value != value.lstrip():
            raise UserError(f"{where}: {setting!r}: no spaces around '=' "
                            f"(write {name.strip()}={value.strip()})")
        if not name:
            raise UserError(f"{where}: {setting!r}: expected keyword=value, found no keyword before '='")
        kw = lookup_keyword(name, where)
        if kw.name in first_seen:
            line_before, name_before = first_seen[kw.name]
            same = "" if name_before == name else f" (as {name_before!r}; {kw.aliases[0]!r} is an alias of {kw.name!r})"
            raise UserError(f"{where}: {name}: duplicate keyword, already set on line {line_before}{same}; "
                            "give each keyword once")
        first_seen[kw.name] = (number, name)
        values[kw.name] = parse_value(kw, value, where)
    return values


def parse_config(text: str | bytes, filename: str = "<string>") -> Config:
    """A Config from config text (str, or bytes that must be UTF-8); defaults fill the rest."""
    return Config(**parse_settings(text, filename))


def load_config(path: str | Path | None = None) -> Config:
    """Read a config file (None: the shipped default, refrender/data/default.cfg)."""
    path = DEFAULT_PATH if path is None else path
    name = str(path)
    if Path(path).is_dir():
        raise UserError(f"{name}: is a directory, expected a config file")
    try:
        data = Path(path).read_bytes()
    except FileNotFoundError:
        raise UserError(f"{name}: no such config file") from None
    except OSError as exc:
        raise UserError(f"{name}: cannot read the config file ({exc.strerror})") from None
    return Config(**parse_settings(data, name), source=name)


# ----------------------------------------------------------------- canonical text

HEADER = """\
# refrender scene config (SCENE.md section 2): one keyword=value a line, no spaces
# around '='; '#' starts a comment. Every keyword is listed, defaults filled in;
# docs/config.md describes the types, limits and meanings.
"""


def describe(kw: Keyword) -> str:
    """One line about a keyword: its meaning, type, limits and alias."""
    notes = [kw.type]
    limits = limits_phrase(kw)
    if limits:
        notes.append(limits)
    if kw.aliases:
        notes.append("alias " + ", ".join(kw.aliases))
    return f"{kw.doc} [{'; '.join(notes)}]"


def format_config(cfg: Config, comments: bool = True) -> str:
    """The canonical config text: every keyword in table order, original spelling.

    With comments, each setting is preceded by a '# meaning [type; limits]' line;
    the text parses back to a Config equal to cfg.
    """
    lines = [HEADER] if comments else []
    for kw in KEYWORDS:
        if comments:
            lines.append(f"\n# {describe(kw)}\n")
        lines.append(f"{kw.name}={format_value(kw, getattr(cfg, kw.name))}\n")
    return "".join(lines)


def keywords_markdown() -> str:
    """The keyword tables of docs/config.md, generated from the keyword table."""
    out = []
    for own, title in ((False, "The original's keywords"), (True, "refrender's own keywords")):
        out.append(f"### {title}\n\n| keyword | type | default | limits | meaning |\n|---|---|---|---|---|\n")
        for kw in KEYWORDS:
            if kw.own != own:
                continue
            name = f"`{kw.name}`" + "".join(f" (alias `{a}`)" for a in kw.aliases)
            limits = limits_phrase(kw) or "any finite"
            meaning = kw.doc + (f". Limit: {kw.why}" if kw.why else "")
            out.append(f"| {name} | {kw.type} | `{format_value(kw, kw.default)}` | {limits} | {meaning} |\n")
        out.append("\n")
    return "".join(out).rstrip("\n") + "\n"
