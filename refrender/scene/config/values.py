"""One config value: parse it from text, check a Python value given for it, write it back.

The rules are docs/config.md's (and refrender.scene.config's module doc): uint is
decimal digits only, of any length (longer than its limit is out of range, never a
Python int-conversion error); float is a decimal number, finite in float32; vec3 is
three floats. Every message quotes the value escaped and cut (refrender.errors).
"""

from __future__ import annotations

import math
import numbers
import re

import numpy as np

from refrender.errors import UserError, cut, shown
from refrender.scene.config.keywords import Keyword

# Largest finite float32: values beyond it would become inf in the pipeline.
FLOAT32_MAX = 3.4028234663852886e38
FLOAT32_MIN_NORMAL = 1.1754943508222875e-38

_UINT = re.compile(r"[0-9]+")
_FLOAT = re.compile(r"[+-]?([0-9]+(\.[0-9]*)?|\.[0-9]+)([eE][+-]?[0-9]+)?")

EXPECTED = {
    "uint": "an unsigned integer (decimal digits only)",
    "float": "a finite decimal number such as 0.5, -2 or 1e-3",
    "vec3": "three numbers separated by commas, such as 0.3,1,0.2",
}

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


def _describe(value) -> str:
    """A Python value for a message: its repr, cut; an int too long for repr() by its digit count."""
    if isinstance(value, numbers.Integral) and not isinstance(value, bool) and int(value).bit_length() > 200:
        return f"a {int(int(value).bit_length() * math.log10(2)) + 1}-digit integer"
    try:
        return cut(repr(value))
    except ValueError:  # a container of huge ints: repr() refuses them too
        return f"a {type(value).__name__}"


def _too_large(kw: Keyword, where: str, shown_value: str):
    return UserError(f"{where}: {kw.name}: {shown_value} is too large, expected a magnitude of at "
                     f"most {FLOAT32_MAX!r} (the pipeline computes in float32)")


def _parse_float(kw: Keyword, text: str, where: str, context: str = "") -> float:
    """One float; context (" in '0,x,0'") places a vec3 component in its value."""
    got = shown(text) + context
    if not _FLOAT.fullmatch(text):
        if text.lower().lstrip("+-") in ("nan", "inf", "infinity"):
            raise UserError(f"{where}: {kw.name}: expected a finite number, got {got} "
                            "(NaN and infinity are not allowed)")
        raise UserError(f"{where}: {kw.name}: expected {EXPECTED['float']}, got {got}")
    value = float(text) + 0.0  # -0 reads as 0: equal configs must have equal digests
    if not abs(value) <= FLOAT32_MAX:
        raise _too_large(kw, where, cut(text) + context)
    _check_limits(kw, value, where, cut(text) + context)
    return value


def _check_direction(kw: Keyword, vector: tuple, where: str) -> None:
    """A direction must have a length that float32 can normalise (not zero, no overflow)."""
    length2 = sum(v * v for v in vector)
    if not FLOAT32_MIN_NORMAL <= length2 <= FLOAT32_MAX:
        raise UserError(f"{where}: {kw.name}: {format_value(kw, vector)} cannot be normalised in float32, "
                        "expected a direction of non-zero length (about 1e-19 to 1e19)")


def _parse_uint(kw: Keyword, text: str, where: str) -> int:
    if not _UINT.fullmatch(text):
        raise UserError(f"{where}: {kw.name}: expected {EXPECTED['uint']}, got {shown(text)}")
    digits = text.lstrip("0") or "0"
    if len(digits) > len(str(int(kw.hi))):  # beyond the limit (and int() refuses over 4300 digits)
        why = f" ({kw.why})" if kw.why else ""
        raise UserError(f"{where}: {kw.name}: {cut(text)} is out of range, "
                        f"expected {limits_phrase(kw)}{why}")
    value = int(digits)
    _check_limits(kw, value, where, cut(text))
    return value


def parse_value(kw: Keyword, text: str, where: str):
    """Text of one value -> int, float or tuple of 3 floats; UserError if it is not valid."""
    if text == "":
        raise UserError(f"{where}: {kw.name}: empty value, expected {EXPECTED[kw.type]}")
    if kw.type == "uint":
        return _parse_uint(kw, text, where)
    if kw.type == "float":
        return _parse_float(kw, text, where)
    parts = text.split(",")
    if len(parts) != 3 or any(p.strip() == "" for p in parts):
        raise UserError(f"{where}: {kw.name}: expected {EXPECTED['vec3']}, got {shown(text)}")
    vector = tuple(_parse_float(kw, p.strip(), where, f" in {shown(text)}") for p in parts)
    if kw.direction:
        _check_direction(kw, vector, where)
    return vector


def check_value(kw: Keyword, value, where: str):
    """A Python value given for kw (Config(...), cfg.replace) -> its normal form, or UserError."""
    def number(v, kind):
        # numbers.* so that numpy scalars (np.int64, np.float32) are accepted too
        ok = isinstance(v, numbers.Integral) if kind == "uint" else isinstance(v, numbers.Real)
        if isinstance(v, (bool, np.bool_)) or not ok:
            raise UserError(f"{where}: {kw.name}: expected {EXPECTED[kw.type]}, got {_describe(v)}")
        if kind == "uint":
            if v < 0:
                raise UserError(f"{where}: {kw.name}: expected {EXPECTED['uint']}, got {_describe(v)}")
            _check_limits(kw, int(v), where, _describe(v))
            return int(v)
        try:
            text = repr(float(v))
        except OverflowError:  # an int beyond float range
            raise _too_large(kw, where, _describe(v)) from None
        return _parse_float(kw, text, where)

    if kw.type != "vec3":
        return number(value, kw.type)
    if isinstance(value, np.ndarray) and value.shape == (3,):
        value = value.tolist()
    if not isinstance(value, (tuple, list)) or len(value) != 3:
        raise UserError(f"{where}: {kw.name}: expected {EXPECTED['vec3']}, got {_describe(value)}")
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
