"""Texture lookups for eight fragments at once (engine/lanes.py): the 8.8 fixed-point LINEAR path on
8-bit textures, lane by lane the same integers as the scalar path (rules.py, engine/fixed_filter.py)
(GL 4.3 §8.13 table 8.18, §8.14.2 eq. 8.8-8.10, table 8.19).

    fixed_cube8(address, kind, x, y, z, size, wrap_s, wrap_t, scale)
    fixed_grid8(address, kind, coords, sizes, wraps, scale)      # 2D (s, t) or 3D (s, t, r)
    fixed_array8(address, kind, s, t, r, sizes, wraps, scale)    # a 2D array's layer, then 2D
    nearest_cube(address, kind, x, y, z, size, scale)            # NEAREST, CLAMP_TO_EDGE, RGBA

Each returns four f32x8 (r, g, b, a). Every step is the scalar path's, per lane:
- cube face and (s, t): rules.cube_face_st (ties Z, Y, X; s = s_c * (0.5/|m_a|) + 0.5;
  direction (0, 0, 0) -> +Z's centre);
- coordinates: rules.fixed_coord (clamp to +-2^30 with NaN -> -2^30 before the integer
  conversion, round to nearest even, -128, >> 8 and & 255, the wrap of the integer pair; for
  REPEAT on other sizes fract(s) first, 0 for |s| >= 2^30 and NaN);
- texels read as 32-bit words (RG8 as (r, g, 0, 255), R8 as (r, 0, 0, 255)), widened to 16-bit lanes, lerped
  (a * (256 - w) + b * w + 128) >> 8 in s, then t, then r (every value below 2^16, exact),
  converted k * scale.
nearest_cube is the G-buffer's lookup (NEAREST, CLAMP_TO_EDGE, RGBA8 or RGBA32F): the face and
(s, t) as above, then per axis the float path's wrap(floor(sanitize(s * size))) clamped to
[0, size - 1], and one texel gathered (RGBA8: one 32-bit word, k * scale; RGBA32F: four
floats, v * scale, as texel() computes). The other paths (NEAREST elsewhere, float-format
LINEAR, CLAMP_TO_BORDER, MIRRORED_REPEAT, one-channel NEAREST) run lane by lane through the
scalar functions (scalar.py).

texture_2d_lanes / texture_3d_lanes / texture_cube_lanes / texture_2d_array_lanes /
texture_2d_shadow_lanes at the end are the lanes forms of the shader-facing texture functions;
the package picks them when a coordinate is an f32x8. The 2D array's fixed-point path is vector
code (fixed_array8: the layer per lane as rules.layer_index, then fixed_grid8's bilinear); its
other paths and the shadow lookups run lane by lane through their scalar functions.
"""

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

from refrender.raster.constants import CLAMP_TO_EDGE, REPEAT
from refrender.raster.engine.lanes import WIDTH, as_lanes, f32x8, lane, splat, with_lane
from refrender.raster.sampling.handle import FILTER_INCOMPLETE, FILTER_NEAREST, fixed_word, plain_rgba
from refrender.raster.sampling.scalar import (texture_2d_array_scalar, texture_2d_scalar, texture_2d_shadow_scalar,
                                              texture_3d_scalar, texture_cube_scalar)

F0 = np.float32(0.0)
F1 = np.float32(1.0)

F32, I8, I16, I32, I64 = ir.FloatType(), ir.IntType(8), ir.IntType(16), ir.IntType(32), ir.IntType(64)
VF = ir.VectorType(F32, WIDTH)
VI = ir.VectorType(I32, WIDTH)
LIMIT = 2.0 ** 30


def _vi(value):
    return ir.Constant(VI, [ir.Constant(I32, value)] * WIDTH)


def _vf(value):
    return ir.Constant(VF, [ir.Constant(F32, value)] * WIDTH)


def _splat_i(builder, value):
    one = builder.insert_element(ir.Constant(VI, ir.Undefined), value, ir.Constant(I32, 0))
    return builder.shuffle_vector(one, ir.Constant(VI, ir.Undefined), _vi(0))


def _call(builder, name, value):
    fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(value.type, [value.type]), name)
    return builder.call(fn, [value])


def _select_min(builder, a, b):
    return builder.select(builder.icmp_signed("<", a, b), a, b)


def _select_max(builder, a, b):
    return builder.select(builder.icmp_signed(">", a, b), a, b)


def _sanitize(builder, x):
    """rules.sanitize per lane: clamp to [-2^30, 2^30], NaN -> -2^30."""
    x = builder.select(builder.fcmp_ordered(">=", x, _vf(-LIMIT)), x, _vf(-LIMIT))
    return builder.select(builder.fcmp_ordered("<=", x, _vf(LIMIT)), x, _vf(LIMIT))


def _axis(builder, s, size, mode):
    """rules.fixed_coord per lane: (i0, i1, weight) as <8 x i32>; size, mode int64 scalars."""
    size32 = builder.trunc(size, I32)
    last = _splat_i(builder, builder.sub(size32, ir.Constant(I32, 1)))
    size_v = _splat_i(builder, size32)
    repeat = builder.icmp_signed("==", mode, ir.Constant(mode.type, REPEAT))
    pow2 = builder.icmp_signed("==", builder.and_(size, builder.sub(size, ir.Constant(size.type, 1))),
                               ir.Constant(size.type, 0))
    fsize = builder.sitofp(size, F32)
    fsize_v = splat(builder, fsize)
    # REPEAT on a size that is not a power of two: fract(s) first
    fract = builder.fsub(s, _call(builder, "llvm.floor.v8f32", s))
    small = builder.fcmp_ordered("<", _call(builder, "llvm.fabs.v8f32", s), _vf(LIMIT))
    fract = builder.select(small, fract, _vf(0.0))
    u_np2 = builder.fmul(builder.fmul(fract, fsize_v), _vf(256.0))
    c_np2 = builder.sub(builder.fptosi(_call(builder, "llvm.rint.v8f32", _sanitize(builder, u_np2)), VI), _vi(128))
    i0_np2 = builder.ashr(c_np2, _vi(8))
    i0_np2 = builder.select(builder.icmp_signed("<", i0_np2, _vi(0)), last, i0_np2)
    i1_np2 = builder.add(i0_np2, _vi(1))
    i1_np2 = builder.select(builder.icmp_signed("==", i1_np2, size_v), _vi(0), i1_np2)
    # the other cases: c = rne(s * size * 256) - 128
    scale256 = splat(builder, builder.sitofp(builder.mul(size, ir.Constant(size.type, 256)), F32))
    c = builder.sub(builder.fptosi(_call(builder, "llvm.rint.v8f32", _sanitize(builder, builder.fmul(s, scale256))),
                                   VI), _vi(128))
    i0 = builder.ashr(c, _vi(8))
    i0n = builder.add(i0, _vi(1))
    rep0, rep1 = builder.and_(i0, last), builder.and_(i0n, last)
    clamp0 = _select_min(builder, _select_max(builder, i0, _vi(0)), last)
    clamp1 = _select_min(builder, _select_max(builder, i0n, _vi(0)), last)
    a0 = builder.select(repeat, rep0, clamp0)
    a1 = builder.select(repeat, rep1, clamp1)
    np2 = builder.and_(repeat, builder.not_(pow2))
    a0 = builder.select(np2, i0_np2, a0)
    a1 = builder.select(np2, i1_np2, a1)
    weight = builder.select(np2, builder.and_(c_np2, _vi(255)), builder.and_(c, _vi(255)))
    return a0, a1, weight


def _gather(builder, address, item, elements):
    """The `item`-typed values (i8, i32 or float) at element indices `elements` (<8 x i32>) of the
    array at `address`: one masked gather with every lane on, which LLVM turns into the CPU's
    gather instruction or into eight loads."""
    v64 = ir.VectorType(I64, WIDTH)
    base = builder.insert_element(ir.Constant(v64, ir.Undefined), address, ir.Constant(I32, 0))
    base = builder.shuffle_vector(base, ir.Constant(v64, ir.Undefined), _vi(0))
    nbytes = (item.width if isinstance(item, ir.IntType) else 32) // 8
    size = ir.Constant(v64, [ir.Constant(I64, nbytes)] * WIDTH)
    addresses = builder.add(base, builder.mul(builder.sext(elements, v64), size))
    pointers = builder.inttoptr(addresses, ir.VectorType(item.as_pointer(), WIDTH))
    vec = ir.VectorType(item, WIDTH)
    mask_type = ir.VectorType(ir.IntType(1), WIDTH)
    suffix = f"i{item.width}" if isinstance(item, ir.IntType) else "f32"
    gather = cgutils.get_or_insert_function(
        builder.module, ir.FunctionType(vec, [pointers.type, I32, mask_type, vec]),
        f"llvm.masked.gather.v{WIDTH}{suffix}.v{WIDTH}p0")
    return builder.call(gather, [pointers, ir.Constant(I32, nbytes),
                                 ir.Constant(mask_type, [ir.Constant(ir.IntType(1), 1)] * WIDTH),
                                 ir.Constant(vec, ir.Undefined)])


def _load(builder, address, kind, offsets):
    """The texels at `offsets` (<8 x i32>) as 16-bit channel lanes <32 x i16> (lane p channel c at
    4p + c): one gather of 32-bit words (RG8: of 16-bit words, read as (r, g, 0, 255); R8: of bytes,
    read as (r, 0, 0, 255))."""
    words = _gather(builder, address, {types.uint32: I32, types.uint16: I16, types.uint8: I8}[kind], offsets)
    if kind != types.uint32:           # RG8: (r, g, 0, 255); R8: (r, 0, 0, 255)
        words = builder.or_(builder.zext(words, VI), _vi(-16777216))     # 0xFF000000
    v16 = ir.VectorType(I16, 4 * WIDTH)
    return builder.zext(builder.bitcast(words, ir.VectorType(I8, 4 * WIDTH)), v16)


def _lerp(builder, a, b, weight):
    """(a * (256 - w) + b * w + 128) >> 8 on the 16-bit channel lanes; w <8 x i32>, one per fragment."""
    v16 = a.type
    w = builder.trunc(weight, ir.VectorType(I16, WIDTH))
    w = builder.shuffle_vector(w, ir.Constant(w.type, ir.Undefined),
                               ir.Constant(ir.VectorType(I32, 4 * WIDTH),
                                           [ir.Constant(I32, p) for p in range(WIDTH) for _ in range(4)]))
    const = lambda v: ir.Constant(v16, [ir.Constant(I16, v)] * (4 * WIDTH))   # noqa: E731
    total = builder.add(builder.add(builder.mul(a, builder.sub(const(256), w)), builder.mul(b, w)), const(128))
    return builder.lshr(total, const(8))


def _channels(context, builder, v, scale, return_type):
    """The 16-bit channel lanes as four f32x8 k * scale, as a tuple."""
    scale_v = splat(builder, scale)
    out = []
    for c in range(4):
        lanes = builder.shuffle_vector(v, ir.Constant(v.type, ir.Undefined),
                                       ir.Constant(ir.VectorType(I32, WIDTH), [4 * p + c for p in range(WIDTH)]))
        out.append(builder.fmul(builder.uitofp(lanes, VF), scale_v))
    return context.make_tuple(builder, return_type, out)


def _offsets(builder, i, j, k, width, height):
    """((k * height) + j) * width + i per lane."""
    return builder.add(builder.mul(builder.add(builder.mul(k, height), j), width), i)


def _bilinear(builder, address, kind, layer, s, t, width, height, wrap_s, wrap_t):
    i0, i1, ws = _axis(builder, s, width, wrap_s)
    j0, j1, wt = _axis(builder, t, height, wrap_t)
    w_v, h_v = _splat_i(builder, builder.trunc(width, I32)), _splat_i(builder, builder.trunc(height, I32))
    t00 = _load(builder, address, kind, _offsets(builder, i0, j0, layer, w_v, h_v))
    t10 = _load(builder, address, kind, _offsets(builder, i1, j0, layer, w_v, h_v))
    t01 = _load(builder, address, kind, _offsets(builder, i0, j1, layer, w_v, h_v))
    t11 = _load(builder, address, kind, _offsets(builder, i1, j1, layer, w_v, h_v))
    return _lerp(builder, _lerp(builder, t00, t10, ws), _lerp(builder, t01, t11, ws), wt)


def _face(builder, x, y, z):
    """rules.cube_face_st per lane: (face <8 x i32>, s, t)."""
    ax, ay, az = (_call(builder, "llvm.fabs.v8f32", v) for v in (x, y, z))
    zero = _vf(0.0)
    use_z = builder.and_(builder.fcmp_ordered(">=", az, ax), builder.fcmp_ordered(">=", az, ay))
    use_x = builder.fcmp_ordered(">", ax, ay)
    z_pos, x_pos, y_pos = (builder.fcmp_ordered(">=", v, zero) for v in (z, x, y))
    nx, ny, nz = builder.fneg(x), builder.fneg(y), builder.fneg(z)
    # Z faces 4 / 5, X faces 0 / 1, Y faces 2 / 3, chosen as the scalar branches do
    face_z = builder.select(z_pos, _vi(4), _vi(5))
    sc_z = builder.select(z_pos, x, nx)
    face_x = builder.select(x_pos, _vi(0), _vi(1))
    sc_x = builder.select(x_pos, nz, z)
    face_y = builder.select(y_pos, _vi(2), _vi(3))
    tc_y = builder.select(y_pos, z, nz)
    face = builder.select(use_z, face_z, builder.select(use_x, face_x, face_y))
    sc = builder.select(use_z, sc_z, builder.select(use_x, sc_x, x))
    tc = builder.select(use_z, ny, builder.select(use_x, ny, tc_y))
    ma = builder.select(use_z, az, builder.select(use_x, ax, ay))
    ima = builder.fdiv(_vf(0.5), ma)
    s = builder.fadd(builder.fmul(sc, ima), _vf(0.5))
    t = builder.fadd(builder.fmul(tc, ima), _vf(0.5))
    centre = builder.fcmp_ordered("==", ma, zero)        # direction (0, 0, 0): +Z's centre
    s = builder.select(centre, _vf(0.5), s)
    t = builder.select(centre, _vf(0.5), t)
    return face, s, t


@intrinsic
def fixed_cube8(typingctx, address, kind, x, y, z, size, wrap_s, wrap_t, scale):
    """See the module docstring (cube maps: square faces of `size`)."""
    if not all(v == f32x8 for v in (x, y, z)) or kind not in (types.uint32, types.uint16, types.uint8):
        return None
    ret = types.UniTuple(f32x8, 4)

    def codegen(context, builder, sig, args):
        address_v, _, x_v, y_v, z_v, size_v, wrap_s_v, wrap_t_v, scale_v = args
        face, s, t = _face(builder, x_v, y_v, z_v)
        v = _bilinear(builder, address_v, kind, face, s, t, size_v, size_v, wrap_s_v, wrap_t_v)
        return _channels(context, builder, v, scale_v, ret)

    return ret(address, kind, x, y, z, size, wrap_s, wrap_t, scale), codegen


@intrinsic
def fixed_grid8(typingctx, address, kind, coords, sizes, wraps, scale):
    """See the module docstring: coords (s, t) or (s, t, r) f32x8; sizes (width, height[, depth])."""
    if not (isinstance(coords, types.UniTuple) and coords.dtype == f32x8 and coords.count in (2, 3)):
        return None
    if kind not in (types.uint32, types.uint16, types.uint8):
        return None
    axes = coords.count
    ret = types.UniTuple(f32x8, 4)

    def codegen(context, builder, sig, args):
        address_v, _, coords_v, sizes_v, wraps_v, scale_v = args
        c = cgutils.unpack_tuple(builder, coords_v)
        n = cgutils.unpack_tuple(builder, sizes_v)
        w = cgutils.unpack_tuple(builder, wraps_v)
        if axes == 2:
            v = _bilinear(builder, address_v, kind, _vi(0), c[0], c[1], n[0], n[1], w[0], w[1])
        else:
            k0, k1, wr = _axis(builder, c[2], n[2], w[2])
            slice0 = _bilinear(builder, address_v, kind, k0, c[0], c[1], n[0], n[1], w[0], w[1])
            slice1 = _bilinear(builder, address_v, kind, k1, c[0], c[1], n[0], n[1], w[0], w[1])
            v = _lerp(builder, slice0, slice1, wr)
        return _channels(context, builder, v, scale_v, ret)

    return ret(address, kind, coords, sizes, wraps, scale), codegen


def _layer(builder, r, layers):
    """rules.layer_index per lane: clamp(rne(r), 0, layers - 1), NaN and |r| >= 2^31 -> 0
    (the out-of-range lanes are zeroed before the conversion, which LLVM leaves undefined there)."""
    valid = builder.and_(builder.fcmp_ordered(">", r, _vf(-2.0 ** 31)), builder.fcmp_ordered("<", r, _vf(2.0 ** 31)))
    k = builder.fptosi(_call(builder, "llvm.rint.v8f32", builder.select(valid, r, _vf(0.0))), VI)
    last = _splat_i(builder, builder.sub(builder.trunc(layers, I32), ir.Constant(I32, 1)))
    return _select_min(builder, _select_max(builder, k, _vi(0)), last)


@intrinsic
def fixed_array8(typingctx, address, kind, s, t, r, sizes, wraps, scale):
    """A 2D array's 8.8 fixed-point LINEAR lookup: the layer of rules.layer_index per lane, then
    the bilinear filter of that layer; sizes (width, height, layers), wraps (wrap_s, wrap_t)."""
    if not all(v == f32x8 for v in (s, t, r)) or kind not in (types.uint32, types.uint16, types.uint8):
        return None
    ret = types.UniTuple(f32x8, 4)

    def codegen(context, builder, sig, args):
        address_v, _, s_v, t_v, r_v, sizes_v, wraps_v, scale_v = args
        n = cgutils.unpack_tuple(builder, sizes_v)
        w = cgutils.unpack_tuple(builder, wraps_v)
        layer = _layer(builder, r_v, n[2])
        v = _bilinear(builder, address_v, kind, layer, s_v, t_v, n[0], n[1], w[0], w[1])
        return _channels(context, builder, v, scale_v, ret)

    return ret(address, kind, s, t, r, sizes, wraps, scale), codegen


def _nearest_axis(builder, s, size32):
    """wrap(floor_int(sanitize(s * size)), size, CLAMP_TO_EDGE) per lane (float_path.sample_2d):
    |u| <= 2^30 after sanitize, so the truncation fits in 32 bits."""
    u = _sanitize(builder, builder.fmul(s, splat(builder, builder.sitofp(size32, F32))))
    i = builder.fptosi(u, VI)                                  # toward zero, then floor
    i = builder.select(builder.fcmp_ordered(">", builder.sitofp(i, VF), u), builder.sub(i, _vi(1)), i)
    last = _splat_i(builder, builder.sub(size32, ir.Constant(I32, 1)))
    return _select_min(builder, _select_max(builder, i, _vi(0)), last)


@intrinsic
def nearest_cube(typingctx, address, kind, x, y, z, size, scale):
    """See the module docstring: kind is the handle's (a zero of the storage dtype), uint8 for
    RGBA8 (one 32-bit word a texel) or float32 for RGBA32F, so the path is chosen at compile time."""
    if not all(v == f32x8 for v in (x, y, z)) or kind not in (types.uint8, types.float32):
        return None
    ret = types.UniTuple(f32x8, 4)

    def codegen(context, builder, sig, args):
        address_v, _, x_v, y_v, z_v, size_v, scale_v = args
        face, s, t = _face(builder, x_v, y_v, z_v)
        size32 = builder.trunc(size_v, I32)
        i, j = _nearest_axis(builder, s, size32), _nearest_axis(builder, t, size32)
        n = _splat_i(builder, size32)
        offsets = _offsets(builder, i, j, face, n, n)
        if kind == types.uint8:
            return _channels(context, builder, _load(builder, address_v, types.uint32, offsets), scale_v, ret)
        scale_lanes = splat(builder, scale_v)
        first = builder.mul(offsets, _vi(4))
        out = [builder.fmul(_gather(builder, address_v, F32, builder.add(first, _vi(c))), scale_lanes)
               for c in range(4)]
        return context.make_tuple(builder, ret, out)

    return ret(address, kind, x, y, z, size, scale), codegen


# ---- the lanes forms of texture_2d / texture_3d / texture_cube (the package chooses them when
# a coordinate is f32x8; plain Python functions that numba compiles into the caller) ----

def _lane_by_lane(scalar_form):
    """The lanes form of a three-coordinate lookup that has no vector code: `scalar_form` on
    each lane (the same bits by construction)."""
    def lanes_form(h, a, b, c):
        a, b, c = as_lanes(a), as_lanes(b), as_lanes(c)
        red = green = blue = alpha = as_lanes(F0)
        for k in range(WIDTH):
            v = scalar_form(h, lane(a, k), lane(b, k), lane(c, k))
            red, green = with_lane(red, k, v[0]), with_lane(green, k, v[1])
            blue, alpha = with_lane(blue, k, v[2]), with_lane(alpha, k, v[3])
        return red, green, blue, alpha
    return lanes_form


# the other paths of 3D, cube and 2D array lookups, lane by lane (jitted: the lanes forms call them; not
# cached, as closures: inlined into their cached callers)
_texture_3d_by_lane = njit(forceinline=True)(_lane_by_lane(texture_3d_scalar))
_texture_cube_by_lane = njit(forceinline=True)(_lane_by_lane(texture_cube_scalar))
_texture_2d_array_by_lane = njit(forceinline=True)(_lane_by_lane(texture_2d_array_scalar))


def texture_2d_lanes(h, s, t):
    s, t = as_lanes(s), as_lanes(t)
    if h.filter == FILTER_INCOMPLETE:
        return as_lanes(F0), as_lanes(F0), as_lanes(F0), as_lanes(F1)
    if h.fixed:
        return fixed_grid8(h.address, fixed_word(h.format), (s, t), (h.width, h.height), (h.wrap_s, h.wrap_t),
                           h.scale)
    red = green = blue = alpha = as_lanes(F0)
    for k in range(WIDTH):       # the other paths, lane by lane
        c = texture_2d_scalar(h, lane(s, k), lane(t, k))
        red, green = with_lane(red, k, c[0]), with_lane(green, k, c[1])
        blue, alpha = with_lane(blue, k, c[2]), with_lane(alpha, k, c[3])
    return red, green, blue, alpha


def texture_3d_lanes(h, s, t, r):
    s, t, q = as_lanes(s), as_lanes(t), as_lanes(r)
    if h.filter == FILTER_INCOMPLETE:
        return as_lanes(F0), as_lanes(F0), as_lanes(F0), as_lanes(F1)
    if h.fixed:
        sizes, wraps = (h.width, h.height, h.layers), (h.wrap_s, h.wrap_t, h.wrap_r)
        return fixed_grid8(h.address, fixed_word(h.format), (s, t, q), sizes, wraps, h.scale)
    return _texture_3d_by_lane(h, s, t, q)


def texture_cube_lanes(h, x, y, z):
    x, y, z = as_lanes(x), as_lanes(y), as_lanes(z)
    if h.filter == FILTER_INCOMPLETE:
        return as_lanes(F0), as_lanes(F0), as_lanes(F0), as_lanes(F1)
    if h.fixed:
        return fixed_cube8(h.address, fixed_word(h.format), x, y, z, h.width, h.wrap_s, h.wrap_t, h.scale)
    if (h.filter == FILTER_NEAREST and h.wrap_s == CLAMP_TO_EDGE and h.wrap_t == CLAMP_TO_EDGE
            and plain_rgba(h.format)):               # the G-buffer's lookups (RGBA8, RGBA32F)
        return nearest_cube(h.address, h.kind, x, y, z, h.width, h.scale)
    return _texture_cube_by_lane(h, x, y, z)


def texture_2d_array_lanes(h, a, b, c):
    """(s, t, r) = (a, b, c): the 8.8 fixed-point path as vector code (fixed_array8), the other
    paths lane by lane."""
    if h.filter == FILTER_INCOMPLETE:
        return as_lanes(F0), as_lanes(F0), as_lanes(F0), as_lanes(F1)
    if h.fixed:
        return fixed_array8(h.address, fixed_word(h.format), as_lanes(a), as_lanes(b), as_lanes(c),
                            (h.width, h.height, h.layers), (h.wrap_s, h.wrap_t), h.scale)
    return _texture_2d_array_by_lane(h, a, b, c)


def texture_2d_shadow_lanes(h, a, b, c):
    """(s, t, ref) = (a, b, c): texture_2d_shadow_scalar lane by lane; one f32x8."""
    s, t, ref = as_lanes(a), as_lanes(b), as_lanes(c)
    out = as_lanes(F0)
    for k in range(WIDTH):
        out = with_lane(out, k, texture_2d_shadow_scalar(h, lane(s, k), lane(t, k), lane(ref, k)))
    return out
