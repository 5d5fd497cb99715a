"""The input boundary: every file refrender reads from outside is opened and parsed here.

A run folder that `refrender compare` judges comes from another machine or person; a
config, a sweep file or a profile is named on the command line. Each is read under the
same rules (docs/porting.md, "Security and limits"):

- **Regular files only.** The path is checked with stat, then opened with O_NONBLOCK (so
  a FIFO never hangs the open) and checked again with fstat: a FIFO, a device, a socket
  or a folder is refused, a device without being opened.
- **Symlinks stay inside their folder.** Given ``within`` (a run folder), the path is
  resolved and refused when it leaves that folder, and the resolved path is opened with
  O_NOFOLLOW. Files named on the command line (a config, a sweep file, a profile, and the
  configs a sweep file names) are the user's own choice: their links are followed.
- **A size cap per kind, checked from fstat before anything is read** (CAPS below; the
  stage caps come from the layout's size limit), and never more than that is read, even
  from a file that grows meanwhile.
- **Parsers with limits.** Text is strict UTF-8. JSON and TOML are pre-scanned for their
  nesting depth (MAX_DEPTH) before the parser sees them (in TOML also the parts of each
  dotted key and table header, on which tomllib's time is quadratic, and the tables once
  parsed); JSON refuses NaN, Infinity,
  numbers beyond float range or longer than MAX_NUMBER_DIGITS, and duplicate keys.
  An .npy header is read with numpy.lib.format and its dtype, shape and order checked
  against what the caller expects before any allocation; then exactly that many bytes
  are read (no trailing bytes; object arrays, that is pickles, never). A PNG's IHDR is
  read by hand (signature, IHDR first, size, bit depth and colour type) and its chunks
  walked before decoding; Pillow then decodes only the critical chunks, so no text or
  ICC chunk is ever decompressed.
- **Every refusal** is an InputError (a UserError): one line naming the file, the reason
  and what was expected; the CLI prints it and exits 2.

``for_terminal(text)`` is what input text becomes before it is printed: control characters
escaped, at most TERMINAL_MAX characters.

Imports nothing of refrender but refrender.errors (docs/architecture.md, layering).
"""

from __future__ import annotations

import io
import json
import os
import re
import stat
import struct
import tomllib
import zlib
from pathlib import Path

import numpy as np

from refrender.errors import UserError, cut, escaped, shown_path

KIB, MIB = 2 ** 10, 2 ** 20
# the most bytes of each kind of file (stages: per_stage_cap(size) below)
CAPS = {"run.json": MIB, "config": MIB, "sweep file": MIB, "profile": 64 * KIB}
MAX_DEPTH = 32  # nesting of JSON arrays/objects and TOML arrays/inline tables
MAX_NUMBER_DIGITS = 100  # characters of one JSON number
NPY_HEADER_MAX = 10_000  # numpy.lib.format's own default limit for a header
PNG_ANCILLARY_MAX = MIB  # all ancillary chunks (text, iCCP, ...) of one PNG together, skipped unread
TERMINAL_MAX = 200  # characters of one input string printed on a terminal


class InputError(UserError):
    """A file refused at the boundary: ``path``, ``reason`` (the message without the path) and
    ``code``, for callers that word some refusals their own way: "missing", "folder",
    "not regular", "too large", "outside", or None (the file's content)."""

    def __init__(self, path, reason: str, code: str | None = None, line: int | None = None):
        self.path, self.reason, self.code = path, reason, code
        super().__init__(f"{shown_path(path)}{f' line {line}' if line else ''}: {reason}")


def for_terminal(text, limit: int = TERMINAL_MAX) -> str:
    """Input text as it may be printed: every control character (C0, DEL, C1, ESC, line
    separators) written as a \\xNN or \\uNNNN escape, cut to at most ``limit`` characters
    with an ellipsis that says how long it was."""
    text = escaped(str(text))
    if len(text) <= limit:
        return text
    tail = f"... ({len(text)} characters)"
    return text[:max(limit - len(tail), 0)] + tail


# ----------------------------------------------------------------------------- opening

def _kind(mode: int) -> str:
    for test, name in ((stat.S_ISDIR, "a folder"), (stat.S_ISFIFO, "a FIFO"), (stat.S_ISCHR, "a character device"),
                       (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return name
    return "not a regular file"


def resolve_inside(path, within) -> Path:
    """path with every symlink resolved; InputError when that leaves the folder ``within``."""
    root = Path(os.path.realpath(within))
    real = Path(os.path.realpath(path))
    if real != root and root not in real.parents:
        raise InputError(path, f"a link to {shown_path(real)}, outside the folder {shown_path(root)}; "
                         "every file of the folder must be inside it", "outside")
    return real


def open_input(path, what: str, max_bytes: int, within=None) -> tuple[int, int]:
    """(file descriptor, size) of a regular file of at most max_bytes; InputError otherwise.
    ``what`` names the file's kind in messages ("a config file")."""
    expected = f"expected {what}: a regular file of no more than {max_bytes:,} bytes"
    target = resolve_inside(path, within) if within is not None else path
    flags = os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0)
    if within is not None:
        flags |= getattr(os, "O_NOFOLLOW", 0)
    try:
        mode = os.stat(target).st_mode  # a device is refused before it is even opened
        if not stat.S_ISREG(mode):
            raise InputError(path, f"{_kind(mode)} ({expected})", "folder" if stat.S_ISDIR(mode) else "not regular")
        fd = os.open(target, flags)  # O_NONBLOCK: should a FIFO take the file's place meanwhile, no hang
    except FileNotFoundError:
        raise InputError(path, "missing", "missing") from None
    except IsADirectoryError:
        raise InputError(path, f"a folder ({expected})", "folder") from None
    except ValueError:  # a NUL byte in the name
        raise InputError(path, "not a valid file name") from None
    except OSError as exc:
        raise InputError(path, f"cannot open it ({exc.strerror or exc})") from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            code = "folder" if stat.S_ISDIR(info.st_mode) else "not regular"
            raise InputError(path, f"{_kind(info.st_mode)} ({expected})", code)
        if info.st_size > max_bytes:
            raise InputError(path, f"{info.st_size:,} bytes ({expected})", "too large")
    except BaseException:
        os.close(fd)
        raise
    return fd, info.st_size


def read_bytes(path, what: str, max_bytes: int, within=None) -> bytes:
    """The whole file, a regular file of at most max_bytes (open_input's rules)."""
    fd, _ = open_input(path, what, max_bytes, within)
    with os.fdopen(fd, "rb") as fh:
        try:
            data = fh.read(max_bytes + 1)  # never more, even if the file grows
        except OSError as exc:
            raise InputError(path, f"cannot read it ({exc.strerror or exc})") from None
    if len(data) > max_bytes:
        raise InputError(path, f"grew beyond {max_bytes:,} bytes while read (expected {what})", "too large")
    return data


def decode_utf8(data: bytes, path) -> str:
    """data as strict UTF-8 (a leading byte-order mark skipped); InputError naming the offset."""
    try:
        return data.decode("utf-8").removeprefix("\ufeff")
    except UnicodeDecodeError as exc:
        raise InputError(path, f"byte 0x{data[exc.start]:02x} at offset {exc.start} is not UTF-8 "
                         "(expected UTF-8 text)") from None


def read_text(path, what: str, max_bytes: int, within=None) -> str:
    return decode_utf8(read_bytes(path, what, max_bytes, within), path)


# ----------------------------------------------------------------------------- JSON and TOML

# Strings (and TOML comments), each matched from its opening quote to its closing one or,
# unterminated, to the end of its line or text: every match that starts succeeds, and the
# quantifiers are possessive, so one pass over the text whatever it holds (a text of escaped
# quotes would otherwise be rescanned from every quote: quadratic).
_JSON_SKIP = re.compile(r'"(?:[^"\\]++|\\[\s\S]?)*+(?:"|\Z)')
_TOML_SKIP = re.compile(r'"""(?:[^"\\]++|\\[\s\S]?|"(?!""))*+(?:"{3,5}|\Z)'
                        r"|'''(?:[^']++|'(?!''))*+(?:'{3,5}|\Z)"
                        r'|"(?:[^"\\\n]++|\\[^\n]?)*+(?:"|(?=\n)|\Z)'
                        r"|'[^'\n]*+(?:'|(?=\n)|\Z)"
                        r"|#[^\n]*+")


def nesting_depth(text: str, skip: re.Pattern) -> int:
    """The deepest nesting of [ and { in text, strings (and comments) left out by ``skip``."""
    bare = np.frombuffer(skip.sub("", text).encode("utf-8", "replace"), np.uint8)
    step = np.zeros(len(bare), np.int64)
    step[(bare == ord("[")) | (bare == ord("{"))] = 1
    step[(bare == ord("]")) | (bare == ord("}"))] = -1
    return int(np.cumsum(step).max(initial=0))


# A TOML key with its dots (strings already taken out): at a line's start, or after { or ,
# (an inline table), up to its "="; or a table header's name, [a.b] or [[a.b]].
_TOML_KEY = re.compile(r"(?:^|[{,])[ \t]*([^=\n\[\]{},]*)=|^[ \t]*\[\[?([^\]\n]*)\]", re.M)


def toml_key_depth(bare: str) -> int:
    """The most parts of one dotted TOML key or table header in ``bare`` (TOML text with its
    strings and comments taken out): each part nests a table, and tomllib spends time
    quadratic in the parts (a 20,000-part key took 16 s), so they are counted before it runs."""
    return max((1 + (k or h).count(".") for k, h in _TOML_KEY.findall(bare)), default=0)


def _check_depth(text: str, skip, path, what: str) -> None:
    depth = nesting_depth(text, skip)
    if skip is _TOML_SKIP:
        depth = max(depth, toml_key_depth(skip.sub("", text)))
    if depth > MAX_DEPTH:
        raise InputError(path, f"nested {depth:,} deep, expected {what} nested at most {MAX_DEPTH} deep")


def _json_number(kind):
    def parse(text):
        if len(text) > MAX_NUMBER_DIGITS:
            raise ValueError(f"a number of {len(text):,} characters, expected at most {MAX_NUMBER_DIGITS}")
        value = kind(text)
        if kind is float and not np.isfinite(value):
            raise ValueError(f"{cut(text, 30)} is beyond the range of a double")
        return value
    return parse


def _no_constant(name):
    raise ValueError(f"{name} is not JSON (expected a finite number)")


def _unique_keys(pairs):
    out = {}
    for key, value in pairs:
        if key in out:
            raise ValueError(f"key {json.dumps(key)[:60]} given twice")
        out[key] = value
    return out


def parse_json(text: str, path, what: str = "a JSON object"):
    """JSON text -> its value, under the module's limits; InputError with the line otherwise."""
    _check_depth(text, _JSON_SKIP, path, what)
    try:
        return json.loads(text, parse_int=_json_number(int), parse_float=_json_number(float),
                          parse_constant=_no_constant, object_pairs_hook=_unique_keys)
    except json.JSONDecodeError as exc:
        raise InputError(path, f"not valid UTF-8 JSON ({exc}; expected {what})", line=exc.lineno) from None
    except (ValueError, RecursionError) as exc:  # the hooks' refusals; a depth the pre-scan missed
        reason = str(exc) if isinstance(exc, ValueError) else "nested too deeply"
        raise InputError(path, f"not usable JSON: {reason} (expected {what})") from None


def parse_toml(text: str, path, what: str = "a TOML file"):
    """TOML text -> dict, under the module's depth limit; InputError otherwise."""
    _check_depth(text, _TOML_SKIP, path, what)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(path, f"not valid TOML ({exc})") from None
    except RecursionError:
        data = None
    depth = MAX_DEPTH + 1 if data is None else value_depth(data)
    if depth > MAX_DEPTH:  # dotted keys and [a.b.c] headers nest tables without a bracket
        raise InputError(path, f"nested {'too' if data is None else f'{depth:,}'} deep, expected {what} "
                         f"nested at most {MAX_DEPTH} deep")
    return data


def value_depth(value) -> int:
    """How deep lists and dicts nest in value (1 for a flat one), without recursion."""
    deepest, stack = 0, [(value, 1)]
    while stack:
        item, depth = stack.pop()
        children = item.values() if isinstance(item, dict) else item if isinstance(item, list) else None
        if children is not None:
            deepest = max(deepest, depth)
            stack.extend((child, depth + 1) for child in children)
    return deepest


def load_json(path, what: str, kind: str, within=None):
    return parse_json(read_text(path, what, CAPS[kind], within), path, what)


# ----------------------------------------------------------------------------- .npy

def npy_cap(dtype, shape: tuple) -> int:
    """The most bytes an .npy file of that array may have: its data and the largest header."""
    return int(np.prod(shape)) * np.dtype(dtype).itemsize + NPY_HEADER_MAX + 12


def read_npy(path, dtype, shape: tuple, max_bytes: int, within=None) -> np.ndarray:
    """An .npy file (format 1.0 or 2.0) holding exactly dtype and shape in C order. The
    file is refused above max_bytes before anything is read; its header is checked before
    any allocation; then exactly the array's bytes must follow."""
    from numpy.lib import format as npformat

    dtype, shape = np.dtype(dtype), tuple(shape)
    want = f"{dtype.str} {shape}"
    nbytes = dtype.itemsize * int(np.prod(shape))
    fd, size = open_input(path, f"an .npy file of {want}", max_bytes, within)
    with os.fdopen(fd, "rb") as fh:
        try:
            version = npformat.read_magic(fh)
            if version not in ((1, 0), (2, 0)):
                raise ValueError(f"format version {version[0]}.{version[1]}, expected 1.0 or 2.0")
            reader = npformat.read_array_header_1_0 if version == (1, 0) else npformat.read_array_header_2_0
            got_shape, fortran, got_dtype = reader(fh, max_header_size=NPY_HEADER_MAX)
        except (ValueError, SyntaxError, TypeError, OverflowError, EOFError, OSError) as exc:
            raise InputError(path, f"not a readable .npy file ({cut(escaped(str(exc)), 80)}; expected {want})") from None
        if got_dtype.str != dtype.str or got_dtype.hasobject or tuple(got_shape) != shape:
            raise InputError(path, f"expected {want}, got {cut(escaped(got_dtype.str), 40)} "
                             f"{cut(escaped(str(tuple(got_shape))), 60)}")
        if fortran:
            raise InputError(path, f"expected {want} in C order, got Fortran order")
        if size - fh.tell() != nbytes:
            raise InputError(path, f"{size - fh.tell():,} bytes of data after the header, expected exactly "
                             f"{nbytes:,} for {want}")
        array = np.empty(shape, dtype)
        if fh.readinto(memoryview(array.reshape(-1)).cast("B")) != nbytes:
            raise InputError(path, f"ended early while read (expected {want})")
    return array


# ----------------------------------------------------------------------------- PNG

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
PNG_KEPT = (b"IHDR", b"IDAT", b"IEND")  # what Pillow is given; PLTE is only a suggestion for RGBA
PNG_MODES = {(0, 8): "L", (2, 8): "RGB", (3, 8): "P", (4, 8): "LA", (6, 8): "RGBA"}


def png_cap(size: int) -> int:
    """The most bytes an RGBA8 size x size PNG may have: its filtered rows stored uncompressed
    (deflate's stored blocks add 5 bytes per 65,535, zlib 6), chunk framing for IDATs of at
    least 1 KiB, and PNG_ANCILLARY_MAX of ancillary chunks."""
    raw = size * (4 * size + 1)
    return raw + 5 * (raw // 65535 + 1) + 6 + 12 * (raw // 1024 + 1) + PNG_ANCILLARY_MAX + 64


def _chunk_name(kind: bytes) -> str:
    return repr(kind)[1:]


def _check_ihdr(head: bytes, path, size: int) -> None:
    """The signature and IHDR (the first 33 bytes): an RGBA 8-bit size x size PNG."""
    want = f"a {size}x{size} RGBA 8-bit PNG"
    if not head.startswith(PNG_SIGNATURE):
        raise InputError(path, f"expected {want}, got no PNG signature")
    length, kind = struct.unpack(">I4s", head[8:16]) if len(head) >= 16 else (0, b"")
    if kind != b"IHDR" or length != 13 or len(head) < 33:
        raise InputError(path, f"expected {want}, got a first chunk {_chunk_name(kind)} (length {length}), not IHDR")
    width, height, depth, colour, compression, filtering, interlace = struct.unpack(">IIBBBBB", head[16:29])
    if (width, height, depth, colour) != (size, size, 8, 6):
        mode = PNG_MODES.get((colour, depth), f"colour type {colour} bit depth {depth}")
        if depth != 8 and colour in (0, 2, 4, 6):
            mode = f"{PNG_MODES[(colour, 8)]} {depth}-bit"
        raise InputError(path, f"expected {want}, got PNG {mode} {width}x{height}")
    if (compression, filtering) != (0, 0) or interlace not in (0, 1):
        raise InputError(path, f"IHDR compression {compression}, filter {filtering}, interlace {interlace}: "
                         "not a PNG method (expected 0, 0 and 0 or 1)")


def _critical_chunks(data: bytes, path, want: str) -> bytes:
    """The PNG with its ancillary chunks (and the suggested PLTE) left out, never decompressed;
    InputError on bad framing, an unknown critical chunk, too many ancillary bytes."""
    at, kept, ancillary = len(PNG_SIGNATURE), [PNG_SIGNATURE], 0
    while True:
        if at + 8 > len(data):
            raise InputError(path, f"ends before its IEND chunk (a truncated PNG; expected {want})")
        length, kind = struct.unpack(">I4s", data[at:at + 8])
        end = at + 12 + length
        if end > len(data):
            raise InputError(path, f"chunk {_chunk_name(kind)} runs past the end of the file (a truncated PNG; "
                             f"expected {want})")
        if kind[0] & 0x20:  # ancillary (a lower-case first letter): text, iCCP, gAMA ...
            ancillary += length
            if ancillary > PNG_ANCILLARY_MAX:
                raise InputError(path, f"more than {PNG_ANCILLARY_MAX:,} bytes of ancillary chunks (text, "
                                 f"iCCP, ...), expected {want} with at most that")
        elif kind in PNG_KEPT:
            kept.append(data[at:end])
        elif kind != b"PLTE":
            raise InputError(path, f"unknown critical chunk {_chunk_name(kind)} (expected {want})")
        at = end
        if kind == b"IEND":
            break
    if at != len(data):
        raise InputError(path, f"{len(data) - at:,} bytes after the IEND chunk, expected none")
    return b"".join(kept)


def read_png_rgba8(path, size: int, max_bytes: int, within=None) -> np.ndarray:
    """An RGBA 8-bit size x size PNG as a (size, size, 4) uint8 array (row 0 the file's top
    row). Refused above max_bytes before anything is read; the IHDR is checked before the
    rest is read (then the file must fit png_cap(size)); Pillow decodes only IHDR, IDAT and
    IEND, its image size known to be size x size."""
    from PIL import Image

    want = f"a {size}x{size} RGBA 8-bit PNG"
    fd, length = open_input(path, want, max_bytes, within)
    with os.fdopen(fd, "rb") as fh:
        try:
            head = fh.read(33)
            _check_ihdr(head, path, size)
            if length > png_cap(size):
                raise InputError(path, f"{length:,} bytes, expected {want} of at most {png_cap(size):,}")
            data = head + fh.read(png_cap(size) + 1 - len(head))
        except OSError as exc:
            raise InputError(path, f"cannot read it ({exc.strerror or exc})") from None
    if len(data) > png_cap(size):
        raise InputError(path, f"grew beyond {png_cap(size):,} bytes while read (expected {want})")
    data = _critical_chunks(data, path, want)
    try:
        with Image.open(io.BytesIO(data), formats=["PNG"]) as img:
            if img.size != (size, size) or img.mode != "RGBA":
                raise InputError(path, f"expected {want}, got PNG {img.mode} {img.size[0]}x{img.size[1]}")
            img.load()
            array = np.asarray(img, np.uint8)
    except (OSError, SyntaxError, ValueError, zlib.error, EOFError, struct.error) as exc:
        raise InputError(path, f"not a readable PNG ({cut(escaped(str(exc)), 80)}; expected {want})") from None
    if array.shape != (size, size, 4):
        raise InputError(path, f"expected {want}, got an image of shape {array.shape}")
    return array.copy()
