"""Eight fragments at once: the f32x8 value type for SIMD fragment shading (llvmpipe's SoA idea).

A fragment shader whose arithmetic is float32 `+ - * /` and texture lookups, with no
control flow that depends on a value (GLSL's "uniform control flow"), computes the same
thing for every fragment. `gl.Program(..., lanes=True)` runs such a shader on 8 fragments
of a span at once: each float32 value the shader computes from its inputs becomes an
`f32x8`, eight float32 lanes in one LLVM vector, and every operation acts lane by lane.
Each lane's result is bit-identical to the scalar shader's: IEEE float32 operations are
exact per lane (no fusing, no reassociation: numba sets no fast-math flags) and the
samplers' integer paths are the same integers (fixed_filter8 below).

What a lanes shader may use: `inputs[k]` and `frag_coord[k]` (f32x8), float32 scalars and
constants, `+ - * /` and unary `-` between them, `out[o, c] = value`, the texture_*
functions (lanes coordinates give lanes results), tuples, loops with a constant trip count,
`return True` / `return False`. A comparison of lanes gives a mask8, which has no truth value,
so a plain value-dependent `if` does not compile: branches on values go through select,
any_, all_ and not_ (engine/masks.py), and the shader may return a mask. Mixing
in float64 (a bare Python float literal) or integers is a typing error here, because the
scalar shader would have computed that operation in float64.
"""

import operator

from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.core.typeconv import Conversion
from numba.core.typing.templates import AbstractTemplate, infer_global, signature
from numba.extending import intrinsic, lower_builtin, lower_cast, models, register_model

WIDTH = 8
F32 = ir.FloatType()
VEC = ir.VectorType(F32, WIDTH)
I32 = ir.IntType(32)


class F32x8Type(types.Type):
    """Eight float32 lanes."""

    def __init__(self):
        super().__init__(name="f32x8")

    def can_convert_from(self, typingctx, other):
        if other == types.float32:
            return Conversion.safe

    def unify(self, typingctx, other):
        if other == types.float32:
            return self
        return None


f32x8 = F32x8Type()


@register_model(F32x8Type)
class F32x8Model(models.PrimitiveModel):
    def __init__(self, dmm, fe_type):
        super().__init__(dmm, fe_type, VEC)


def splat(builder, value):
    """A vector with every lane the float32 `value`."""
    one = builder.insert_element(ir.Constant(VEC, ir.Undefined), value, ir.Constant(I32, 0))
    return builder.shuffle_vector(one, ir.Constant(VEC, ir.Undefined), ir.Constant(ir.VectorType(I32, WIDTH), [0] * WIDTH))


@lower_cast(types.float32, F32x8Type)
def _float32_to_lanes(context, builder, fromty, toty, val):
    return splat(builder, val)


def _is_operand(t):
    return t == f32x8 or t == types.float32


_OPS = {operator.add: "fadd", operator.sub: "fsub", operator.mul: "fmul", operator.truediv: "fdiv",
        operator.iadd: "fadd", operator.isub: "fsub", operator.imul: "fmul", operator.itruediv: "fdiv"}


def _register(op, method):
    class LanesBinop(AbstractTemplate):
        key = op

        def generic(self, args, kws):
            if len(args) == 2 and (args[0] == f32x8 or args[1] == f32x8) and all(map(_is_operand, args)):
                return signature(f32x8, f32x8, f32x8)
            return None

    infer_global(op)(LanesBinop)

    @lower_builtin(op, F32x8Type, F32x8Type)
    def lower(context, builder, sig, args):
        return getattr(builder, method)(args[0], args[1])


for _op, _method in _OPS.items():
    _register(_op, _method)


@infer_global(operator.neg)
class LanesNeg(AbstractTemplate):
    def generic(self, args, kws):
        if len(args) == 1 and args[0] == f32x8:
            return signature(f32x8, f32x8)
        return None


@lower_builtin(operator.neg, F32x8Type)
def _neg(context, builder, sig, args):
    return builder.fneg(args[0])


# ---- building and taking apart lanes (for the samplers' per-lane fallback and the tests) ----

@intrinsic
def as_lanes(typingctx, x):
    """x as f32x8: lanes pass through, a float32 is splat."""
    if x == f32x8:
        return f32x8(x), lambda context, builder, sig, args: args[0]
    if x == types.float32:
        return f32x8(x), lambda context, builder, sig, args: splat(builder, args[0])
    return None


@intrinsic
def lane(typingctx, v, k):
    """Lane k of v (a float32)."""
    if v != f32x8 or not isinstance(k, types.Integer):
        return None
    return types.float32(v, k), lambda context, builder, sig, args: builder.extract_element(
        args[0], builder.trunc(args[1], I32) if args[1].type.width > 32 else args[1])


@intrinsic
def with_lane(typingctx, v, k, x):
    """v with lane k replaced by the float32 x."""
    if v != f32x8 or not isinstance(k, types.Integer) or x != types.float32:
        return None
    return f32x8(v, k, x), lambda context, builder, sig, args: builder.insert_element(
        args[0], args[2], builder.trunc(args[1], I32) if args[1].type.width > 32 else args[1])


# ---- shader arguments: rows of a (rows, columns) float32 scratch, 8 columns from `col` ----

class LanesRowsType(types.Type):
    """What a lanes shader gets as `inputs` / `frag_coord`: rows[k] is columns col..col+7 of row k."""

    def __init__(self):
        super().__init__(name="LanesRows")


class LanesOutType(types.Type):
    """What a lanes shader gets as `out`: out[o, c] = value stores columns col..col+7."""

    def __init__(self):
        super().__init__(name="LanesOut")


lanes_rows_type = LanesRowsType()
lanes_out_type = LanesOutType()


@register_model(LanesRowsType)
class LanesRowsModel(models.StructModel):
    def __init__(self, dmm, fe_type):
        super().__init__(dmm, fe_type, [("data", types.CPointer(types.float32)), ("row", types.intp)])


@register_model(LanesOutType)
class LanesOutModel(models.StructModel):
    def __init__(self, dmm, fe_type):
        super().__init__(dmm, fe_type, [("data", types.CPointer(types.float32)), ("output", types.intp),
                                        ("channel", types.intp)])


def _column_pointer(context, builder, aryty, ary_v, col):
    ary = context.make_array(aryty)(context, builder, value=ary_v)
    itemsize = context.get_abi_sizeof(context.get_data_type(types.float32))
    strides = cgutils.unpack_tuple(builder, ary.strides)
    data = builder.gep(ary.data, [col])
    return data, [builder.sdiv(s, ir.Constant(s.type, itemsize)) for s in strides]


@intrinsic
def lanes_rows(typingctx, rows, col):
    """The LanesRows view of float32 rows (shape (n, columns), C order) at column col."""
    if not (isinstance(rows, types.Array) and rows.ndim == 2 and rows.dtype == types.float32):
        return None

    def codegen(context, builder, sig, args):
        data, strides = _column_pointer(context, builder, rows, args[0], args[1])
        view = cgutils.create_struct_proxy(lanes_rows_type)(context, builder)
        view.data, view.row = data, strides[0]
        return view._getvalue()

    return lanes_rows_type(rows, col), codegen


@intrinsic
def lanes_out(typingctx, out, col):
    """The LanesOut view of float32 outputs (shape (n_outputs, 4, columns), C order) at column col."""
    if not (isinstance(out, types.Array) and out.ndim == 3 and out.dtype == types.float32):
        return None

    def codegen(context, builder, sig, args):
        data, strides = _column_pointer(context, builder, out, args[0], args[1])
        view = cgutils.create_struct_proxy(lanes_out_type)(context, builder)
        view.data, view.output, view.channel = data, strides[0], strides[1]
        return view._getvalue()

    return lanes_out_type(out, col), codegen


@infer_global(operator.getitem)
class LanesRowsGetitem(AbstractTemplate):
    def generic(self, args, kws):
        if len(args) == 2 and args[0] == lanes_rows_type and isinstance(args[1], types.Integer):
            return signature(f32x8, lanes_rows_type, args[1])
        return None


@lower_builtin(operator.getitem, LanesRowsType, types.Integer)
def _rows_getitem(context, builder, sig, args):
    view = cgutils.create_struct_proxy(lanes_rows_type)(context, builder, value=args[0])
    k = context.cast(builder, args[1], sig.args[1], types.intp)
    ptr = builder.gep(view.data, [builder.mul(k, view.row)])
    return builder.load(builder.bitcast(ptr, VEC.as_pointer()), align=4)


@infer_global(operator.setitem)
class LanesOutSetitem(AbstractTemplate):
    def generic(self, args, kws):
        if len(args) == 3 and args[0] == lanes_out_type and isinstance(args[1], types.BaseTuple) \
                and len(args[1]) == 2 and all(isinstance(t, types.Integer) for t in args[1]) \
                and _is_operand(args[2]):
            return signature(types.none, lanes_out_type, args[1], f32x8)
        return None


@lower_builtin(operator.setitem, LanesOutType, types.BaseTuple, F32x8Type)
def _out_setitem(context, builder, sig, args):
    view = cgutils.create_struct_proxy(lanes_out_type)(context, builder, value=args[0])
    o, c = cgutils.unpack_tuple(builder, args[1])
    o = context.cast(builder, o, sig.args[1][0], types.intp)
    c = context.cast(builder, c, sig.args[1][1], types.intp)
    offset = builder.add(builder.mul(o, view.output), builder.mul(c, view.channel))
    ptr = builder.gep(view.data, [offset])
    builder.store(args[2], builder.bitcast(ptr, VEC.as_pointer()), align=4)
    return context.get_dummy_value()
