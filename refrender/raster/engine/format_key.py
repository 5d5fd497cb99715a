"""A compile-time format key inside a texture handle: a value whose numba *type* is the format.

    FormatKey(gl.SRGB8_ALPHA8)           # a Python value; numba types it as a record
                                         # with one field named format_0x8c43
    key_of(numba_type)                   # the GL enum, in a typing function (@overload)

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
"""

import numpy as np
from numba import types

PREFIX = "format_"
_KEYS: dict[int, np.void] = {}   # one scalar (one dtype) per format: the fingerprint is the dtype's


def FormatKey(value) -> np.void:
    """The key of the format whose GL enum is ``value``: the same object for the same enum."""
    value = int(value)
    key = _KEYS.get(value)
    if key is None:
        key = _KEYS[value] = np.zeros((), np.dtype([(f"{PREFIX}{value:#x}", np.uint8)]))[()]
    return key


def key_of(numba_type) -> int:
    """The GL enum a FormatKey's numba type stands for (for typing functions)."""
    fields = list(numba_type.fields) if isinstance(numba_type, types.Record) else []
    if len(fields) != 1 or not fields[0].startswith(PREFIX):
        raise TypeError(f"not a format key type: {numba_type}")
    return int(fields[0][len(PREFIX):], 16)
