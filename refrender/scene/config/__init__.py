"""The scene's config file: parse, validate and format it (docs/original.md section 2).

The format is the original's: one ``keyword=value`` a line, checked against the
keyword table in refrender.scene.config.keywords. refrender's choices where the original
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
- The file is UTF-8 (a leading byte-order mark is skipped); lines end in LF, CRLF
  or CR (old Mac files), mixed as they come. Other control characters (vertical
  tab, form feed, NEL, U+2028 ...), which some tools show as line breaks, are an
  error wherever they are, comments included: no setting is ever dropped silently.
- Values are quoted in messages escaped and cut (refrender.errors.shown).

One value's parsing and checking is refrender.scene.config.values.
``Config`` is a frozen dataclass built from the table, one attribute per keyword;
``format_config`` writes the canonical text, ``Config.digest()`` hashes it.
Building one checks every value, the cross-keyword rules and the combined limits
(refrender.scene.config.limits), whether from a file, ``Config(...)`` or ``replace``;
``origins`` remembers which line set each keyword, for the messages.
"""

from __future__ import annotations

import codecs
import dataclasses
import difflib
import hashlib
import math
import re
from pathlib import Path

from refrender.errors import UserError, cut, escaped, shown
from refrender.inputfiles import CAPS, InputError, read_bytes
from refrender.scene.config.values import check_value, format_value, limits_phrase, parse_value
from refrender.scene.config.keywords import KEYWORDS, Keyword
from refrender.scene.config.limits import check_config, combined_markdown

DEFAULT_PATH = Path(__file__).resolve().parents[2] / "data" / "default.cfg"
MAX_FILE_BYTES = CAPS["config"]  # 1 MiB; the shipped default, every keyword with a comment, is 6 kB

# keyword or alias -> its Keyword
BY_NAME: dict[str, Keyword] = {}
for _kw in KEYWORDS:
    for _name in (_kw.name, *_kw.aliases):
        BY_NAME[_name] = _kw

_TRAILING_COMMENT = re.compile(r"\s#")
_LINE_BREAK = re.compile(r"\r\n|\r|\n")
# Characters that are not text: C0 controls but TAB, DEL, C1 controls, line and paragraph separators.
_CONTROL = re.compile("[\x00-\x08\x0b-\x1f\x7f-\x9f\u2028\u2029]")

# ----------------------------------------------------------------- Config

def _post_init(self) -> None:
    where = self.source or "Config"
    for kw in KEYWORDS:
        object.__setattr__(self, kw.name, check_value(kw, getattr(self, kw.name), where))
    if self.origins is None:  # built in code: the values given are those that differ from the defaults
        given = {kw.name: (math.inf, where, f"in {where}") for kw in KEYWORDS if getattr(self, kw.name) != kw.default}
        object.__setattr__(self, "origins", given)
    check_config(self)


def replace_from(cfg, where: str, **changes) -> "Config":
    """A copy with some keywords changed (aliases allowed), validated like a file's values;
    ``where`` names the source of the change in messages ("Config.replace", "--size")."""
    named = {}
    origins = dict(cfg.origins)
    for name, value in changes.items():
        if name == "source":
            named["source"] = value
            continue
        kw = lookup_keyword(name, where)
        named[kw.name] = check_value(kw, value, where)
        origins[kw.name] = (math.inf, where, f"from {where}")  # set after every line of the file
    return dataclasses.replace(cfg, **named, origins=origins)


def _replace(self, **changes) -> "Config":
    """A copy with some keywords changed (aliases allowed), validated like a file's values."""
    return replace_from(self, "Config.replace", **changes)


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
    + [("source", object, dataclasses.field(default=None, compare=False)),
       ("origins", object, dataclasses.field(default=None, compare=False, repr=False))],
    frozen=True,
    namespace={"__post_init__": _post_init, "replace": _replace, "digest": _digest, "items": _items},
)
Config.__module__ = __name__  # make_dataclass's module= is Python 3.12+
Config.__doc__ = """The scene's settings: one attribute per keyword (original spellings).

``source`` is the file it was read from (None when built in code); ``origins``
maps each keyword a file line or an option set to (rank, "FILE:LINE", "on line N"),
for messages. Neither takes part in equality or the digest.
"""


# ----------------------------------------------------------------- files

def lookup_keyword(name: str, where: str) -> Keyword:
    """The Keyword for a name or alias; UserError suggesting the closest one otherwise."""
    if name in BY_NAME:
        return BY_NAME[name]
    by_lower = {n.lower(): n for n in BY_NAME}
    close = [by_lower[name.lower()]] if name.lower() in by_lower else \
        difflib.get_close_matches(name, list(BY_NAME), n=1, cutoff=0.6) if len(name) < 100 else []
    hint = f" (did you mean '{close[0]}'?)" if close else " ('refrender config show' lists every keyword)"
    raise UserError(f"{where}: unknown keyword {shown(name)}{hint}")


def _line_of(data: bytes, offset: int) -> tuple[int, int]:
    """(line, column of offset in bytes, from 1) with LF, CRLF and CR all ending a line."""
    head = data[:offset]
    breaks = list(re.finditer(rb"\r\n|\r|\n", head))
    start = breaks[-1].end() if breaks else 0
    return len(breaks) + 1, offset - start + 1


def _decode(data: bytes, filename: str) -> str:
    skip = len(codecs.BOM_UTF8) if data.startswith(codecs.BOM_UTF8) else 0
    try:
        return data[skip:].decode("utf-8")
    except UnicodeDecodeError as exc:
        offset = skip + exc.start
        line, column = _line_of(data, offset)
        raise UserError(f"{filename}:{line}: byte 0x{data[offset]:02x} at offset {offset} (column {column}) "
                        "is not UTF-8; save the file as UTF-8") from None


def _check_text(line: str, where: str) -> None:
    """Refuse characters that are not text (module doc), comments included."""
    bad = _CONTROL.search(line)
    if bad:
        code = ord(bad.group())
        raise UserError(f"{where}: character U+{code:04X} at column {bad.start() + 1} is a control character; "
                        "a config file holds text, its lines ending in LF, CRLF or CR")


def _setting(number: int, line: str, filename: str):
    """(where, name, value text) of one line, or None for a blank line or a comment."""
    where = f"{filename}:{number}"
    _check_text(line, where)
    setting = line.strip()
    if not setting or setting.startswith("#"):
        return None
    comment = _TRAILING_COMMENT.search(setting)
    if comment:
        setting = setting[:comment.start()].rstrip()
    if "=" not in setting:
        raise UserError(f"{where}: {shown(setting)}: expected keyword=value, found no '='")
    name, value = setting.split("=", 1)
    if name != name.rstrip() or value != value.lstrip():
        raise UserError(f"{where}: {shown(setting)}: no spaces around '=' "
                        f"(write {cut(escaped(name.strip()))}={cut(escaped(value.strip()))})")
    if not name:
        raise UserError(f"{where}: {shown(setting)}: expected keyword=value, found no keyword before '='")
    return where, name, value


def read_settings(text: str | bytes, filename: str) -> tuple[dict, dict]:
    """({keyword: value}, {keyword: (line, "FILE:LINE", "on line N")}) of a config text;
    absent keywords are left out."""
    if isinstance(text, bytes):
        text = _decode(text, filename)
    text = text.removeprefix("\ufeff")
    values: dict[str, object] = {}
    origins: dict[str, tuple] = {}
    names: dict[str, str] = {}
    for number, line in enumerate(_LINE_BREAK.split(text), start=1):
        found = _setting(number, line, filename)
        if found is None:
            continue
        where, name, value = found
        kw = lookup_keyword(name, where)
        if kw.name in origins:
            line_before, name_before = origins[kw.name][0], names[kw.name]
            same = "" if name_before == name else f" (as {name_before!r}; {kw.aliases[0]!r} is an alias of {kw.name!r})"
            raise UserError(f"{where}: {name}: duplicate keyword, already set on line {line_before}{same}; "
                            "give each keyword once")
        origins[kw.name] = (number, where, f"on line {number}")
        names[kw.name] = name
        values[kw.name] = parse_value(kw, value, where)
    return values, origins


def parse_settings(text: str | bytes, filename: str) -> dict[str, object]:
    """The settings a config text gives, {keyword: value}; absent keywords are left out."""
    return read_settings(text, filename)[0]


def parse_config(text: str | bytes, filename: str = "<string>") -> Config:
    """A Config from config text (str, or bytes that must be UTF-8); defaults fill the rest."""
    values, origins = read_settings(text, filename)
    return Config(**values, origins=origins)


def load_config(path: str | Path | None = None) -> Config:
    """Read a config file (None: the shipped default, refrender/data/default.cfg)."""
    path = DEFAULT_PATH if path is None else path
    name = escaped(str(path))
    try:
        data = read_bytes(path, "a config file", MAX_FILE_BYTES)  # a regular file: a FIFO or /dev/zero is refused unread
    except InputError as exc:
        worded = {"missing": "no such config file", "folder": "is a directory, expected a config file",
                  "too large": f"more than {MAX_FILE_BYTES:,} bytes, expected a config file (one short "
                               "keyword=value line a setting)"}
        raise UserError(f"{name}: {worded.get(exc.code, exc.reason)}") from None
    values, origins = read_settings(data, name)
    return Config(**values, source=name, origins=origins)


# ----------------------------------------------------------------- canonical text

HEADER = """\
# refrender scene config (docs/original.md section 2): one keyword=value a line, no spaces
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
    """The keyword tables of docs/config.md, generated from the keyword table, and the
    combined limits (refrender.scene.config.limits)."""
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
    out.append("### Combined limits\n\n" + combined_markdown())
    return "".join(out).rstrip("\n") + "\n"
