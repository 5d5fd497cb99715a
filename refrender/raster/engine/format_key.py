"""A compile-time format key inside a texture handle: a value whose numba *type* is the format.

    FormatKey(gl.SRGB8_ALPHA8)           # a Python value; numba types it as a record
                                         # with one field named format_0x8c43
    FormatKey(gl.DEPTH_COMPONENT24, gl.LEQUAL)   # a depth format with TEXTURE_COMPARE_MODE
                                         # COMPARE_REF_TO_TEXTURE: field format_0x81a6_cmp_0x203
    key_of(numba_type)                   # the GL enum, in a typing function (@overload)
    compare_of(numba_type)               # the compare func (0: compare mode NONE)

Texture handles are plain tuples of numbers (sampling/handle.py), so every handle of the same
storage dtype used to have the same numba type, and a lookup chose its conversion at run time
from the channel count. A handle now holds a FormatKey: handles of different formats have
different types, numba compiles each lookup once per format it reads, and the functions that
depend on the format (sampling/float_path.texel, the fixed-point load) pick their code in a
typing function from key_of(...) -- the compile-time dispatch llvmpipe gets from its shader
variant key, with no branch left in the compiled lookup.

*Why a record scalar.* The key is a numpy scalar of a structured dtype made once per format,
``[("format_<enum>", uint8)]``: numba types it as a Record whose field name is the key, and its
dispatcher's C fast path can fingerprint it (by the dtype) inside the tuple of handles a draw
passes. A key of a type of numba's extension API (a Python class with a typeof_impl) has no
fingerprint: every call taking a handle would then type the whole textures tuple in Python,
about 0.6 ms per kernel call, a third of a 256-pixel final pass (docs/performance.md, "Dispatch
per call"). The one byte of the record is never read; the kernel receives its address.

*The compare function.* A depth texture's TEXTURE_COMPARE_FUNC (GL 4.3 §8.23.1) is part of the
key too, when its TEXTURE_COMPARE_MODE is COMPARE_REF_TO_TEXTURE: llvmpipe compiles it into the
shader variant (its static sampler state), and refrender picks the comparison at compile time
the same way (sampling/float_path.compare_ref). Colour formats and compare mode NONE keep the
plain key, so their handles' types are what they were.
"""

import numpy as np
from numba import types

PREFIX = "format_"
COMPARE = "_cmp_"
_KEYS: dict[tuple, np.void] = {}   # one scalar (one dtype) per (format, compare func): the fingerprint is the dtype's


def FormatKey(value, compare=0) -> np.void:
    """The key of the format whose GL enum is ``value``, with compare func ``compare`` (a GL
    depth func; 0 for compare mode NONE): the same object for the same pair."""
    value, compare = int(value), int(compare)
    key = _KEYS.get((value, compare))
    if key is None:
        name = f"{PREFIX}{value:#x}" + (f"{COMPARE}{compare:#x}" if compare else "")
        key = _KEYS[(value, compare)] = np.zeros((), np.dtype([(name, np.uint8)]))[()]
    return key


def _fields(numba_type):
    fields = list(numba_type.fields) if isinstance(numba_type, types.Record) else []
    if len(fields) != 1 or not fields[0].startswith(PREFIX):
        raise TypeError(f"not a format key type: {numba_type}")
    body = fields[0][len(PREFIX):]
    value, _, compare = body.partition(COMPARE)
    return int(value, 16), int(compare, 16) if compare else 0


def key_of(numba_type) -> int:
    """The GL enum a FormatKey's numba type stands for (for typing functions)."""
    return _fields(numba_type)[0]


def compare_of(numba_type) -> int:
    """The compare func of a FormatKey's numba type: a GL depth func, 0 for compare mode NONE."""
    return _fields(numba_type)[1]
