"""The addressing rules every sampling path shares, written once (GL 4.3 §8.13 table 8.18
cube-map face selection, §8.14.2 eq. 8.7-8.8 texel coordinates, table 8.19 wrap modes).

The float path (float_path.py) and the fixed-point path (fixed_path.py) call these
functions; the lanes path (lanes_path.py) emits the same operations as LLVM vector
instructions, each helper there naming the function here it mirrors, and
tests/raster/test_lanes.py checks them lane by lane against these.
"""

import numpy as np
from numba import njit

from refrender.raster.constants import CLAMP_TO_BORDER, CLAMP_TO_EDGE, REPEAT

F0 = np.float32(0.0)
F05 = np.float32(0.5)
F1 = np.float32(1.0)
F256 = np.float32(256.0)
INT32_LIMIT = np.float32(2.0**31)
# Coordinates are clamped to +-2^30 before the float -> int conversion: converting NaN,
# infinities or huge values to an integer is undefined in LLVM (and differs between
# CPUs). NaN is treated as -2^30.
COORD_LIMIT = np.float32(2.0**30)
BELOW_ONE = np.float32(1.0 - 2.0**-24)  # the largest float32 below 1 (0x3F7FFFFF)
FLOAT_MAX = np.float32(np.finfo(np.float32).max)


@njit(cache=True)
def sanitize(u):
    """u clamped to [-2^30, 2^30]; NaN becomes -2^30 (any fixed value keeps us deterministic)."""
    if u >= -COORD_LIMIT:
        if u <= COORD_LIMIT:
            return u
        return COORD_LIMIT
    return -COORD_LIMIT


@njit(cache=True)
def floor_int(x):
    """floor(x) as an int64 for a sanitized x, without a libm call (faster than math.floor)."""
    i = np.int64(x)  # truncation toward zero
    if np.float32(i) > x:
        i -= 1
    return i


@njit(cache=True)
def repeat(i, size):
    """fmod(i, size) of table 8.19 for an integer i: always in [0, size)."""
    if (size & (size - 1)) == 0:
        return i & (size - 1)  # two's complement AND is the floored modulo for powers of two
    return i % size  # numba follows Python: the result has the sign of size


@njit(cache=True)
def mirror(i, size):
    """MIRRORED_REPEAT of table 8.19: (size-1) - mirror(fmod(i, 2*size) - size)."""
    a = i % (2 * size) - size
    if a < 0:
        a = -(1 + a)
    return size - 1 - a


@njit(cache=True)
def wrap(i, size, mode):
    """wrap(i) of table 8.19 for one texel index (NEAREST)."""
    if mode == REPEAT:
        return repeat(i, size)
    if mode == CLAMP_TO_EDGE:
        return min(max(i, 0), size - 1)
    if mode == CLAMP_TO_BORDER:
        return min(max(i, -1), size)  # -1 and size mean "border colour"
    return mirror(i, size)


@njit(cache=True)
def fract_safe(s):
    """llvmpipe's lp_build_fract_safe (lp_bld_arit.c): min(s - floor(s), 1 - 2^-24) in float32.

    s - floor(s) rounds to 1.0 for a tiny negative s, hence the clamp to the largest float below 1;
    a finite s with |s| >= 2^30 is an integer (fract 0, as floor(s) == s there in llvmpipe); NaN and
    infinities give 1 - 2^-24 (their fract is NaN, which the clamp replaces).
    """
    if abs(s) < COORD_LIMIT:
        f = s - np.float32(floor_int(s))
        return f if f < BELOW_ONE else BELOW_ONE
    if abs(s) <= FLOAT_MAX:
        return F0
    return BELOW_ONE


@njit(cache=True)
def nearest_index(s, size, mode):
    """The texel index NEAREST reads along one axis of `size` texels, as llvmpipe's
    lp_build_sample_wrap_nearest (lp_bld_sample_soa.c) computes it.

    REPEAT on a size that is not a power of two wraps first in float: itrunc(fract_safe(s) * size),
    the product rounded to float32 (in [0, size): fract_safe(s) <= 1 - 2^-24). Every other case
    (REPEAT on a power of two included): wrap(floor(s * size)) of table 8.19, the product rounded
    to float32. Both are the spec's wrap(floor(u)), u = s * size (§8.14.2), but for the float
    rounding at texel boundaries (docs/semantics.md, Textures and sampling).
    """
    if mode == REPEAT and (size & (size - 1)) != 0:
        return np.int64(fract_safe(s) * np.float32(size))  # toward zero: the product is >= 0
    return wrap(floor_int(sanitize(s * np.float32(size))), size, mode)


@njit(cache=True)
def wrap_pair(i0, size, mode):
    """(wrap(i0), wrap(i0 + 1)) for LINEAR, with one modulo instead of two for REPEAT."""
    if mode == REPEAT:
        a = repeat(i0, size)
        b = a + 1
        if b == size:
            b = 0
        return a, b
    if mode == CLAMP_TO_EDGE:
        return min(max(i0, 0), size - 1), min(max(i0 + 1, 0), size - 1)
    if mode == CLAMP_TO_BORDER:
        return min(max(i0, -1), size), min(max(i0 + 1, -1), size)
    return mirror(i0, size), mirror(i0 + 1, size)


@njit(cache=True)
def layer_index(r, layers):
    """The layer a 2D array lookup reads (§8.14.2 for TEXTURE_2D_ARRAY: layer =
    clamp(floor(r + 1/2), 0, layers - 1)), as llvmpipe computes it: lp_build_iround(r) then
    lp_build_layer_coord's clamp (lp_bld_sample_soa.c, lp_build_sample_common). iround is the
    CPU's float -> int conversion in round-to-nearest-even (cvtps2dq), so r = k + 1/2 goes to the
    even neighbour (0.5 -> 0, 1.5 -> 2, 2.5 -> 2) where the spec's floor(r + 1/2) gives k + 1;
    NaN and |r| >= 2^31 convert to INT_MIN, which the clamp makes layer 0."""
    if not (r > -INT32_LIMIT and r < INT32_LIMIT):      # NaN too
        return np.int64(0)
    k = np.int64(np.rint(r))
    return min(max(k, np.int64(0)), np.int64(layers - 1))


@njit(cache=True)
def linear_axis(s, size, mode):
    """(i0, i1, weight) along one axis for LINEAR as llvmpipe's float (SoA) path computes them
    (lp_build_sample_wrap_linear, lp_bld_sample_soa.c), for the depth comparison's filter
    (float_path.sample_2d_compare), whose 0/1 results make every rounding of the weight visible:

    - REPEAT, size a power of two: x = s * size - 1/2, i0 = floor(x) & (size - 1), i1 = (i0 + 1) & ...,
      weight = x - floor(x);
    - REPEAT, other sizes (lp_build_coord_repeat_npot_linear): x = fract(s) * size - 1/2 with
      fract(s) = s - floor(s), i0 = floor(x), or size - 1 where x < 0; i1 = i0 + 1, or 0 where
      i0 = size - 1; weight = x - floor(x);
    - CLAMP_TO_EDGE: x = max(min(s * size, size) - 1/2, 0), i0 = floor(x),
      i1 = min(i0 + 1, size - 1), weight = x - floor(x) (0 left of the first texel centre);
    - CLAMP_TO_BORDER: x = s * size - 1/2, i0 = floor(x), i1 = i0 + 1 (clamped to [-1, size]:
      -1 and size read the border colour);
    - MIRRORED_REPEAT (lp_build_coord_mirror): m = |2 * (s/2 - rne(s/2))|, x = m * size - 1/2,
      i0 = max(floor(x), 0), i1 = min(floor(x) + 1, size - 1), weight = x - floor(x).
    Products and sums in float32; coordinates beyond +-2^30 are clamped first (sanitize).
    """
    fsize = np.float32(size)
    if mode == REPEAT:
        if (size & (size - 1)) == 0:
            x = sanitize(s * fsize) - F05
            i = floor_int(x)
            return i & (size - 1), (i + 1) & (size - 1), x - np.float32(i)
        f = s - np.float32(floor_int(s)) if abs(s) < COORD_LIMIT else F0
        x = f * fsize - F05
        i = floor_int(x)
        weight = x - np.float32(i)
        if x < F0:
            i = size - 1
        return i, (0 if i == size - 1 else i + 1), weight
    if mode == CLAMP_TO_EDGE:
        u = s * fsize
        if not u <= fsize:            # NaN too (GALLIVM_NAN_RETURN_OTHER_SECOND_NONNAN)
            u = fsize
        x = u - F05
        if x < F0:
            x = F0
        i = floor_int(sanitize(x))
        return i, min(i + 1, size - 1), x - np.float32(i)
    if mode == CLAMP_TO_BORDER:
        x = sanitize(s * fsize) - F05
        i = floor_int(x)
        return min(max(i, -1), size), min(max(i + 1, -1), size), x - np.float32(i)
    h = sanitize(s) * F05                  # MIRRORED_REPEAT
    m = h - np.rint(h)
    m = abs(m + m)
    x = m * fsize - F05
    i = floor_int(x)
    return max(i, 0), min(i + 1, size - 1), x - np.float32(i)


# ---- the 8.8 fixed-point coordinates of llvmpipe's AoS path (lp_bld_sample_aos.c) ----

@njit(cache=True, forceinline=True)
def fixed_coord(s, size, mode):
    """(i0, i1, weight): texel pair and 8-bit weight for LINEAR along one axis (REPEAT or CLAMP_TO_EDGE).

    c = round_to_nearest_even(s * size * 256) - 128 (the -1/2 of eq. 8.8), i0 = c >> 8,
    weight = c & 255, then table 8.19's wrap on the integer texel pair. Non-power-of-two REPEAT
    wraps first in float: c from fract(s) * size * 256, then i0 = -1 becomes size - 1. Every index
    returned is in [0, size) whatever s is (NaN and infinities included).
    """
    if mode == REPEAT and (size & (size - 1)) != 0:
        # fract(s) in [0, 1]: exact for |s| < 2^30, 0 beyond (float32 values >= 2^24 are integers)
        # and for NaN and infinities, so that every index below is in range
        f = s - np.float32(floor_int(s)) if abs(s) < COORD_LIMIT else F0
        c = np.int64(np.rint(sanitize(f * np.float32(size) * F256))) - 128
        i0 = c >> 8
        if i0 < 0:
            i0 = size - 1
        i1 = i0 + 1
        if i1 == size:
            i1 = 0
        return i0, i1, c & 255
    c = np.int64(np.rint(sanitize(s * np.float32(size * 256)))) - 128
    i0 = c >> 8
    if mode == REPEAT:
        return i0 & (size - 1), (i0 + 1) & (size - 1), c & 255
    return min(max(i0, 0), size - 1), min(max(i0 + 1, 0), size - 1), c & 255



@njit(cache=True, forceinline=True)
def cube_face_st(x, y, z):
    """(face, s, t) for direction (x, y, z) by table 8.18.

    Ties go to Z, then Y, then X (llvmpipe's lp_build_cube_lookup: Z if |z| >= max(|x|, |y|),
    else X if |x| > |y|, else Y); the sign of the major axis picks + or - (0 counts as +).
    s = s_c * (0.5/|m_a|) + 0.5, llvmpipe's rounding of the spec's (s_c/|m_a| + 1)/2.
    """
    ax = abs(x)
    ay = abs(y)
    az = abs(z)
    if az >= ax and az >= ay:
        if z >= F0:
            face, sc, tc, ma = 4, x, -y, az
        else:
            face, sc, tc, ma = 5, -x, -y, az
    elif ax > ay:
        if x >= F0:
            face, sc, tc, ma = 0, -z, -y, ax
        else:
            face, sc, tc, ma = 1, z, -y, ax
    else:
        if y >= F0:
            face, sc, tc, ma = 2, x, z, ay
        else:
            face, sc, tc, ma = 3, x, -z, ay
    if ma == F0:  # the direction (0, 0, 0): undefined in GL; the centre of +Z, not a division by 0
        return face, F05, F05
    ima = F05 / ma
    return face, sc * ima + F05, tc * ima + F05


