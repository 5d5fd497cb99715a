"""A compile-time format key inside a texture handle: a value whose numba *type* is the format.

    FormatKey(gl.SRGB8_ALPHA8)           # a Python value; numba types it format_key(0x8c43)
    key_of(numba_type)                   # the GL enum, in a typing function (@overload)

Texture handles are plain tuples of numbers (sampling/handle.py), so every handle of the same
storage dtype used to have the same numba type, and a lookup chose its conversion at run time
from the channel count. A handle now holds a FormatKey: handles of different formats have
different types, numba compiles each lookup once per format it reads, and the functions that
depend on the format (sampling/float_path.texel, the fixed-point load) pick their code in a
typing function from key_of(...) -- the compile-time dispatch llvmpipe gets from its shader
variant key, with no branch left in the compiled lookup. The value itself carries nothing at run
time (an opaque null pointer).
"""

from numba import types
from numba.core import cgutils
from numba.extending import NativeValue, models, register_model, typeof_impl, unbox


class FormatKey:
    """A format's key (its GL enum) as a value whose numba type is format_key(<enum>)."""

    __slots__ = ("value",)

    def __init__(self, value):
        self.value = int(value)

    def __eq__(self, other):
        return isinstance(other, FormatKey) and other.value == self.value

    def __hash__(self):
        return hash(("FormatKey", self.value))

    def __repr__(self):
        return f"FormatKey({self.value:#x})"


class FormatKeyType(types.Type):
    """numba's type of a FormatKey: one type per format."""

    def __init__(self, value):
        self.value = int(value)
        super().__init__(name=f"format_key({self.value:#x})")


@typeof_impl.register(FormatKey)
def _typeof_format_key(val, c):
    return FormatKeyType(val.value)


register_model(FormatKeyType)(models.OpaqueModel)


@unbox(FormatKeyType)
def _unbox_format_key(typ, obj, c):
    return NativeValue(cgutils.get_null_value(c.context.get_value_type(typ)))


def key_of(numba_type) -> int:
    """The GL enum a FormatKeyType stands for (for typing functions)."""
    if not isinstance(numba_type, FormatKeyType):
        raise TypeError(f"not a format key type: {numba_type}")
    return numba_type.value
