"""Attribute interpolation at a fragment centre (GL 4.3 §14.6.1 eqs. 14.9 and 14.10,
§13.4 flat shading, GLSL 4.30 §4.5 interpolation qualifiers, §15.2.2 gl_FragCoord).

Formulation (implementation-defined; llvmpipe's, lp_state_setup.c / lp_bld_interp.c,
chosen so that depth and colours track Mesa llvmpipe): every interpolated quantity
gets a plane equation built from the *unsnapped* float32 window positions,

    ooa  = 1 / (dx01 dy20 - dx20 dy01)              dx01 = x0 - x1, dx20 = x2 - x0, ...
    dadx = da01 (dy20 ooa) - da20 (dy01 ooa)        da01 = a0 - a1, da20 = a2 - a0
    dady = da20 (dx01 ooa) - da01 (dx20 ooa)
    a00  = a_v0 - (dadx (x0 - 0.5) + dady (y0 - 0.5))   (the value at pixel (0, 0)'s centre)

with llvmpipe's vertex order (v0, v1, v2) (rasterize.plane_order) and its grouping
of the products, each operation rounded to float32 (no FMA in the set-up),

and is evaluated at pixel (x, y) as fma(dady, y, fma(dadx, x, a00)) (llvmpipe's
fmuladd, fused on FMA CPUs: llvm.fma here, see fma32).
- z_w and noperspective outputs use the plane directly (eq. 14.10, linear in window space);
- smooth outputs use the plane of a / w_c and are multiplied by 1 / (1/w_c)
  interpolated (eq. 14.9): a = plane(a/w)(x, y) * (1 / plane(1/w)(x, y));
- flat outputs were copied from the provoking vertex before clipping; constant plane;
- gl_FragCoord.w is plane(1/w)(x, y).
"""

import numpy as np
from numba import njit, types
from numba.extending import intrinsic

F0 = np.float32(0.0)
F1 = np.float32(1.0)
F05 = np.float32(0.5)
SMOOTH = 0
FLAT = 1


@intrinsic
def _llvm_fma_f32(typingctx, a, b, c):
    """LLVM's llvm.fma.f32: always fused, one rounding (the FMA instruction, or libm's fmaf on
    a CPU without one), and vectorised by LLVM in the span loops."""
    sig = types.float32(types.float32, types.float32, types.float32)

    def codegen(context, builder, signature, args):
        return builder.fma(*args)
    return sig, codegen


@njit(cache=True, error_model="numpy")
def fma32(a, b, c):
    """a * b + c with one rounding to float32 (a fused multiply-add, IEEE 754 fusedMultiplyAdd)."""
    return _llvm_fma_f32(np.float32(a), np.float32(b), np.float32(c))


@njit(cache=True, error_model="numpy")
def plane(a_0, a_1, a_2, dx01_ooa, dy01_ooa, dx20_ooa, dy20_ooa, x0c, y0c):
    """Plane equation (a00, dadx, dady) through three vertex values (float32)."""
    da01 = a_0 - a_1
    da20 = a_2 - a_0
    dadx = da01 * dy20_ooa - da20 * dy01_ooa
    dady = da20 * dx01_ooa - da01 * dx20_ooa
    a00 = a_0 - (dadx * x0c + dady * y0c)
    return a00, dadx, dady


@njit(cache=True, error_model="numpy")
def evaluate(a00, dadx, dady, fx, fy):
    """A plane at pixel (fx, fy) (integer pixel coordinates as float32)."""
    return fma32(dady, fy, fma32(dadx, fx, a00))


@njit(cache=True, error_model="numpy")
def triangle_planes(pos_t, var_t, order, interp, planes_t):
    """Fill planes_t (2 + nv, 3) for one triangle: row 0 z_w, row 1 1/w_c, then one
    row per output (smooth ones as output / w_c). pos_t: (3, 4) window x, y, z, 1/w;
    var_t: (3, nv); order: the vertex order used (v0, v1, v2)."""
    i0, i1, i2 = order[0], order[1], order[2]
    x0c = pos_t[i0, 0] - F05
    y0c = pos_t[i0, 1] - F05
    dx01 = pos_t[i0, 0] - pos_t[i1, 0]
    dy01 = pos_t[i0, 1] - pos_t[i1, 1]
    dx20 = pos_t[i2, 0] - pos_t[i0, 0]
    dy20 = pos_t[i2, 1] - pos_t[i0, 1]
    ooa = F1 / (dx01 * dy20 - dx20 * dy01)
    d = (dx01 * ooa, dy01 * ooa, dx20 * ooa, dy20 * ooa)
    for c in range(2):
        col = 2 if c == 0 else 3
        planes_t[c, 0], planes_t[c, 1], planes_t[c, 2] = plane(
            pos_t[i0, col], pos_t[i1, col], pos_t[i2, col], d[0], d[1], d[2], d[3], x0c, y0c)
    for c in range(var_t.shape[1]):
        q = interp[c]
        if q == FLAT:
            planes_t[2 + c, 0], planes_t[2 + c, 1], planes_t[2 + c, 2] = var_t[i2, c], F0, F0
            continue
        a_0, a_1, a_2 = var_t[i0, c], var_t[i1, c], var_t[i2, c]
        if q == SMOOTH:
            a_0, a_1, a_2 = a_0 * pos_t[i0, 3], a_1 * pos_t[i1, 3], a_2 * pos_t[i2, 3]
        planes_t[2 + c, 0], planes_t[2 + c, 1], planes_t[2 + c, 2] = plane(
            a_0, a_1, a_2, d[0], d[1], d[2], d[3], x0c, y0c)
