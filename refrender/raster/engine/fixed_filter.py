"""llvmpipe's 8.8 fixed-point LINEAR filter on 8-bit texels, as 16-bit vector lanes (GL 4.3 §8.14.2,
eq. 8.9 and 8.10; the filter of Mesa's lp_bld_sample_aos.c).

    filter_texels(address, kind, offsets, weights, scale) -> (r, g, b, a) float32

`offsets` are 4 (bilinear) or 8 (trilinear) texel offsets from `address`, in the order
n = i + 2 j (+ 4 k): texel (i0, j0, k0), (i1, j0, k0), (i0, j1, k0), (i1, j1, k0), then the
same at k1. `weights` are the 8-bit weights (w_s, w_t[, w_r]) in 0..255. `kind` is a zero of
the storage's texel type: np.uint32 for RGBA8 (one word a texel, r in the low byte), np.uint16
for RG8, read as (r, g, 0, 255), or np.uint8 for R8, read as (r, 0, 0, 255) (the RG and RED base
formats, §8.21). Each channel c of the result is
k * scale, with k the integer of the lerp tree

    lerp(a, b, w) = (a * (256 - w) + b * w + 128) >> 8      (= a + floor((w (b - a) + 128) / 256))

taken in s, then t, then r: llvmpipe's rounded 8-bit lerp, bit for bit (docs/semantics.md,
Textures and sampling).

Why an intrinsic: the filter is the inner loop of every RGBA8 lookup, and scalar numba code
spends most of a lookup moving bytes. Here the texels are loaded as 32-bit words into one vector,
widened to 16-bit lanes (4 channels x 8 texels) and lerped level by level with whole-vector
multiplies, which LLVM maps to the CPU's SIMD instructions (or to scalar code where there are
none). Every intermediate is an exact integer below 2^16 (255 * 256 + 128 < 2^16), so the lanes
never wrap and the result is the same integer on any CPU, with or without SIMD; the float
conversion is one IEEE multiply per channel.
"""

from llvmlite import ir
from numba import types
from numba.extending import intrinsic

I8, I16, I32, I64 = ir.IntType(8), ir.IntType(16), ir.IntType(32), ir.IntType(64)
F32 = ir.FloatType()


def _lanes(values):
    return ir.Constant(ir.VectorType(I32, len(values)), [ir.Constant(I32, v) for v in values])


def _splat16(builder, value, n):
    """A <n x i16> vector with every lane `value` (an i16)."""
    vec = ir.VectorType(I16, n)
    one = builder.insert_element(ir.Constant(vec, ir.Undefined), value, ir.Constant(I32, 0))
    return builder.shuffle_vector(one, ir.Constant(vec, ir.Undefined), _lanes([0] * n))


def _lerp_halves(builder, v, weight):
    """One level of the lerp tree: v holds texels of 4 channels as 16-bit lanes, ordered so that
    texels t and t + 1 (t even) are the two along the axis being filtered; returns lerp(t, t + 1,
    weight) per channel, one texel per pair. With n = i + 2 j + 4 k the s level pairs (i0, i1) and
    leaves the texels ordered j + 2 k, so the t level pairs (j0, j1), and the r level (k0, k1)."""
    n = v.type.count
    texels = n // 4
    even = [4 * t + c for t in range(0, texels, 2) for c in range(4)]
    odd = [4 * t + c for t in range(1, texels, 2) for c in range(4)]
    undef = ir.Constant(v.type, ir.Undefined)
    a = builder.shuffle_vector(v, undef, _lanes(even))
    b = builder.shuffle_vector(v, undef, _lanes(odd))
    m = n // 2
    w = builder.trunc(weight, I16)
    w_b = _splat16(builder, w, m)
    w_a = _splat16(builder, builder.sub(ir.Constant(I16, 256), w), m)
    half = ir.Constant(ir.VectorType(I16, m), [ir.Constant(I16, 128)] * m)
    total = builder.add(builder.add(builder.mul(a, w_a), builder.mul(b, w_b)), half)
    return builder.lshr(total, ir.Constant(ir.VectorType(I16, m), [ir.Constant(I16, 8)] * m))


@intrinsic
def filter_texels(typingctx, address, kind, offsets, weights, scale):
    """See the module docstring. A numba intrinsic: callable from jitted code only."""
    if not isinstance(offsets, types.UniTuple) or offsets.count not in (4, 8):
        return None
    if not isinstance(weights, types.UniTuple) or weights.count != {4: 2, 8: 3}[offsets.count]:
        return None
    if kind not in (types.uint32, types.uint16, types.uint8):
        return None
    n_texels = offsets.count
    sig = types.UniTuple(types.float32, 4)(address, kind, offsets, weights, scale)

    def codegen(context, builder, signature, args):
        address_v, _, offsets_v, weights_v, scale_v = args
        item = {types.uint32: I32, types.uint16: I16, types.uint8: I8}[kind]
        base = builder.inttoptr(address_v, item.as_pointer())
        words = ir.Constant(ir.VectorType(I32, n_texels), ir.Undefined)
        for n in range(n_texels):
            ptr = builder.gep(base, [builder.extract_value(offsets_v, n)], inbounds=True)
            if kind == types.uint32:
                word = builder.load(ptr, align=4)
            else:      # RG8: (r, g, 0, 255); R8: (r, 0, 0, 255)
                word = builder.or_(builder.zext(builder.load(ptr, align=item.width // 8), I32),
                                   ir.Constant(I32, 0xFF000000))
            words = builder.insert_element(words, word, ir.Constant(I32, n))
        # <n x i32> -> <4n x i8> (r, g, b, a of each texel, little-endian) -> <4n x i16>
        v = builder.zext(builder.bitcast(words, ir.VectorType(I8, 4 * n_texels)), ir.VectorType(I16, 4 * n_texels))
        for axis in range(weights.count):        # s, then t, then r
            v = _lerp_halves(builder, v, builder.extract_value(weights_v, axis))
        floats = builder.fmul(builder.uitofp(v, ir.VectorType(F32, 4)),
                              builder.shuffle_vector(
                                  builder.insert_element(ir.Constant(ir.VectorType(F32, 4), ir.Undefined),
                                                         scale_v, ir.Constant(I32, 0)),
                                  ir.Constant(ir.VectorType(F32, 4), ir.Undefined), _lanes([0, 0, 0, 0])))
        out = context.get_value_type(signature.return_type)
        result = ir.Constant(out, ir.Undefined)
        for c in range(4):
            result = builder.insert_value(result, builder.extract_element(floats, ir.Constant(I32, c)), c)
        return result

    return sig, codegen
