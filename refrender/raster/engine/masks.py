"""Execution masks for lanes: shaders that branch on values, eight fragments at once.

A GPU compiler (and llvmpipe's gallivm) runs a fragment shader's `if` on a value for a
whole group of fragments: each lane computes both sides under a mask and keeps the side
its own condition chose. Lanes (engine/lanes.py) do the same:

- comparing an f32x8 with an f32x8 or a float32 (`<`, `<=`, `>`, `>=`, `==`, `!=`) gives a
  `mask8`, eight booleans in one LLVM vector (<8 x i1>); `==` and the orderings are false
  for NaN and `!=` is true, as for float32 (IEEE, GLSL's and numba's rules);
- masks combine with `&`, `|`, `^` and `not_(m)`;
- `select(m, a, b)` is a where m holds and b elsewhere, lane by lane (GLSL's
  mix(b, a, bvec) / the ?: operator);
- `any_(m)` / `all_(m)` reduce a mask to one bool, for a branch the whole group takes or
  skips (GLSL's any / all): `if any_(m): x = select(m, f(x), x)` skips work no lane needs.
  The rule that keeps lanes equal to one fragment at a time: what such a branch computes
  reaches a lane only through a select by that lane's own condition (one fragment's
  any_(m) is its own m, so the scalar code takes the branch exactly when it applies);
- a lanes fragment shader may return a mask: the lanes where it is false are discarded;
- `lane_true(m, k)` reads lane k (the tile kernel uses it).

Every function also takes the scalar forms (a bool, float32), so one shader source runs
one fragment at a time or eight: `select(c, a, b)` is `a if c else b`, `any_(c)` is `c`.
Because `select` only picks values, each lane's result is the bits the scalar shader
computes for that fragment (tests/raster/test_lanes.py).

f32x8 also gets `abs` (builtin), and, through the functions here, `sqrt` (correctly
rounded: llvm.sqrt, as the scalar float32 sqrt) and `floor`.
"""

import inspect
import math
import operator

import numpy as np
from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.core.typing.templates import AbstractTemplate, infer_global, signature
from numba.extending import intrinsic, lower_builtin, models, overload, register_model

from refrender.raster.engine.lanes import VEC, WIDTH, f32x8, splat

I1 = ir.IntType(1)
MVEC = ir.VectorType(I1, WIDTH)
_INLINE = {"forceinline": True}


class Mask8Type(types.Type):
    """Eight booleans, one per lane."""

    def __init__(self):
        super().__init__(name="mask8")


mask8 = Mask8Type()


@register_model(Mask8Type)
class Mask8Model(models.PrimitiveModel):
    def __init__(self, dmm, fe_type):
        super().__init__(dmm, fe_type, MVEC)


def _lanes_operands(args):
    return len(args) == 2 and f32x8 in args and all(a in (f32x8, types.float32) for a in args)


def _as_vector(builder, value):
    return value if value.type == VEC else splat(builder, value)


# (operator, ordered?, llvm comparison): false for NaN except !=, which is true (IEEE, as float32)
_COMPARE = ((operator.lt, True, "<"), (operator.le, True, "<="), (operator.gt, True, ">"),
            (operator.ge, True, ">="), (operator.eq, True, "=="), (operator.ne, False, "!="))


def _register_compare(op, ordered, cmp):
    class LanesCompare(AbstractTemplate):
        key = op

        def generic(self, args, kws):
            if _lanes_operands(args):
                return signature(mask8, *args)
            return None

    infer_global(op)(LanesCompare)

    def lower(context, builder, sig, args):
        a, b = (_as_vector(builder, v) for v in args)
        return builder.fcmp_ordered(cmp, a, b) if ordered else builder.fcmp_unordered(cmp, a, b)

    for operand_types in ((f32x8, f32x8), (f32x8, types.float32), (types.float32, f32x8)):
        lower_builtin(op, *operand_types)(lower)


for _op, _ordered, _cmp in _COMPARE:
    _register_compare(_op, _ordered, _cmp)


def _as_mask(builder, value):
    """A mask as it is; a bool (a uniform condition) in every lane."""
    if value.type == MVEC:
        return value
    one = builder.insert_element(ir.Constant(MVEC, ir.Undefined), builder.trunc(value, I1) if value.type != I1
                                 else value, ir.Constant(ir.IntType(32), 0))
    return builder.shuffle_vector(one, ir.Constant(MVEC, ir.Undefined),
                                  ir.Constant(ir.VectorType(ir.IntType(32), WIDTH), [0] * WIDTH))


def _register_logic(op, method):
    class MaskLogic(AbstractTemplate):
        key = op

        def generic(self, args, kws):
            if len(args) == 2 and mask8 in args and all(a == mask8 or isinstance(a, types.Boolean) for a in args):
                return signature(mask8, *args)
            return None

    infer_global(op)(MaskLogic)

    def lower(context, builder, sig, args):
        return getattr(builder, method)(*(_as_mask(builder, v) for v in args))

    for operand_types in ((mask8, mask8), (mask8, types.boolean), (types.boolean, mask8)):
        lower_builtin(op, *operand_types)(lower)


for _op, _method in ((operator.and_, "and_"), (operator.or_, "or_"), (operator.xor, "xor"),
                     (operator.iand, "and_"), (operator.ior, "or_"), (operator.ixor, "xor")):
    _register_logic(_op, _method)


# ---- select, any_, all_, not_, lane_true: masks and their scalar forms ----

def _lanes_or_scalar(stub, lanes_type, lanes, is_scalar, scalar):
    """Give the Python stub its numba forms by the type of its first argument: `lanes` for
    lanes_type (mask8 or f32x8), `scalar` where is_scalar(type) holds; both are inlined.
    (numba wants the typing function to take the stub's arguments by name: one per signature.)"""
    def pick(first):
        if first == lanes_type:
            return lanes
        return scalar if is_scalar(first) else None

    names = tuple(inspect.signature(stub).parameters)
    typed = {("m",): lambda m: pick(m), ("x",): lambda x: pick(x), ("m", "k"): lambda m, k: pick(m),
             ("m", "a", "b"): lambda m, a, b: pick(m)}[names]
    overload(stub, jit_options=_INLINE)(typed)


def _is_bool(t):
    return isinstance(t, types.Boolean)



@intrinsic
def _select_lanes(typingctx, m, a, b):
    if m != mask8 or a not in (f32x8, types.float32) or b not in (f32x8, types.float32):
        return None

    def codegen(context, builder, sig, args):
        return builder.select(args[0], _as_vector(builder, args[1]), _as_vector(builder, args[2]))

    return f32x8(m, a, b), codegen


def select(m, a, b):
    """a where m holds, else b (lane by lane for a mask; `a if m else b` for a bool)."""
    raise NotImplementedError("jitted code only")


_lanes_or_scalar(select, mask8, lambda m, a, b: _select_lanes(m, a, b), _is_bool, lambda m, a, b: a if m else b)


def _reduce(kind):
    @intrinsic
    def reduce(typingctx, m):
        if m != mask8:
            return None

        def codegen(context, builder, sig, args):
            bits = builder.bitcast(args[0], ir.IntType(WIDTH))
            full = ir.Constant(ir.IntType(WIDTH), (1 << WIDTH) - 1 if kind == "all" else 0)
            return builder.icmp_unsigned("==" if kind == "all" else "!=", bits, full)

        return types.boolean(m), codegen
    return reduce


_any_lanes, _all_lanes = _reduce("any"), _reduce("all")


def any_(m):
    """True when some lane of m holds (m itself for a bool)."""
    raise NotImplementedError("jitted code only")


def all_(m):
    """True when every lane of m holds (m itself for a bool)."""
    raise NotImplementedError("jitted code only")


_lanes_or_scalar(any_, mask8, lambda m: _any_lanes(m), _is_bool, lambda m: m)
_lanes_or_scalar(all_, mask8, lambda m: _all_lanes(m), _is_bool, lambda m: m)


@intrinsic
def _not_lanes(typingctx, m):
    if m != mask8:
        return None
    return mask8(m), lambda context, builder, sig, args: builder.not_(args[0])


def not_(m):
    """The lanes where m does not hold (`not m` for a bool)."""
    raise NotImplementedError("jitted code only")


_lanes_or_scalar(not_, mask8, lambda m: _not_lanes(m), _is_bool, lambda m: not m)


@intrinsic
def _lane_of_mask(typingctx, m, k):
    if m != mask8 or not isinstance(k, types.Integer):
        return None

    def codegen(context, builder, sig, args):
        k = args[1]
        k = builder.trunc(k, ir.IntType(32)) if k.type.width > 32 else k
        return builder.extract_element(args[0], k)

    return types.boolean(m, k), codegen


def lane_true(m, k):
    """Lane k of a mask; a bool holds for every lane."""
    raise NotImplementedError("jitted code only")


_lanes_or_scalar(lane_true, mask8, lambda m, k: _lane_of_mask(m, k), _is_bool, lambda m, k: m)


# ---- float32 math on lanes ----

def _unary_intrinsic(name):
    @intrinsic
    def call(typingctx, x):
        if x != f32x8:
            return None

        def codegen(context, builder, sig, args):
            return _vector_intrinsic(builder, name, args[0])

        return f32x8(x), codegen
    return call


def _vector_intrinsic(builder, name, value):
    """llvm.<name>.v8f32(value)."""
    fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(VEC, [VEC]), f"llvm.{name}.v8f32")
    return builder.call(fn, [value])


_sqrt_lanes, _floor_lanes = (_unary_intrinsic(n) for n in ("sqrt", "floor"))


@infer_global(abs)
class LanesAbs(AbstractTemplate):
    def generic(self, args, kws):
        if len(args) == 1 and args[0] == f32x8:
            return signature(f32x8, f32x8)
        return None


@lower_builtin(abs, type(f32x8))
def _abs(context, builder, sig, args):
    return _vector_intrinsic(builder, "fabs", args[0])


def sqrt(x):
    """The correctly rounded float32 square root (lane by lane)."""
    raise NotImplementedError("jitted code only")


def floor(x):
    """floor(x) in float32, keeping the sign of zero (lane by lane)."""
    raise NotImplementedError("jitted code only")


def _is_float32(t):
    return t == types.float32


_lanes_or_scalar(sqrt, f32x8, lambda x: _sqrt_lanes(x), _is_float32, lambda x: np.float32(math.sqrt(x)))
_lanes_or_scalar(floor, f32x8, lambda x: _floor_lanes(x), _is_float32, lambda x: np.floor(x))


__all__ = ["mask8", "select", "any_", "all_", "not_", "lane_true", "sqrt", "floor"]
