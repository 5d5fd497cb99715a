"""The two machine operations llvmpipe's sRGB encode is built from, for jitted code.

    fast_rsqrt(x)    llvmpipe's lp_build_fast_rsqrt: the CPU's approximate 1/sqrt(x)
                     (x86 RSQRTPS, about 12 bits; exact 1/sqrt elsewhere, see below)
    fma32(a, b, c)   a * b + c rounded once (llvm.fma.f32; llvmpipe's lp_build_mad is
                     llvm.fmuladd, which is this FMA on CPUs that have one)
    FAST_RSQRT       True where llvmpipe uses RSQRTPS (x86 with SSE): fragment_ops.linear_to_srgb8
                     then follows llvmpipe's rsqrt form, else its sqrt form (llvmpipe's
                     PowerPC build uses an rsqrt estimate too, vrsqrtefp: not emulated)

RSQRTPS's result is not specified bit for bit by Intel or AMD: its table differs between CPU
makers (not between SSE and AVX forms on one CPU). refrender calls the same instruction, so on
any x86 CPU it gives what llvmpipe gives on that CPU; the bytes of an sRGB attachment may differ
between CPU makers, as llvmpipe's do. Not GL rules: GL asks only for an approximation of the
sRGB curve (§17.3.9); these are here so that refrender's approximation is llvmpipe's.
"""

import platform

from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

F32 = ir.FloatType()
V4 = ir.VectorType(F32, 4)
I32 = ir.IntType(32)
FAST_RSQRT = platform.machine().lower() in ("x86_64", "amd64", "i386", "i686", "x86")


@intrinsic
def fast_rsqrt(typingctx, x):
    """The CPU's approximate reciprocal square root of a float32 (RSQRTPS on x86; 1/sqrt(x),
    correctly rounded twice, elsewhere: llvmpipe does not use rsqrt there)."""
    if x != types.float32:
        return None

    def codegen(context, builder, sig, args):
        if FAST_RSQRT:
            vec = builder.insert_element(ir.Constant(V4, ir.Undefined), args[0], ir.Constant(I32, 0))
            fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(V4, [V4]), "llvm.x86.sse.rsqrt.ps")
            return builder.extract_element(builder.call(fn, [vec]), ir.Constant(I32, 0))
        fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(F32, [F32]), "llvm.sqrt.f32")
        return builder.fdiv(ir.Constant(F32, 1.0), builder.call(fn, [args[0]]))

    return types.float32(x), codegen


@intrinsic
def fma32(typingctx, a, b, c):
    """a * b + c for float32, rounded once (IEEE fusedMultiplyAdd; the same bits on any CPU)."""
    if not (a == b == c == types.float32):
        return None

    def codegen(context, builder, sig, args):
        fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(F32, [F32, F32, F32]), "llvm.fma.f32")
        return builder.call(fn, list(args))

    return types.float32(a, b, c), codegen
