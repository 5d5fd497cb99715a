"""Point rasterization set-up (GL 4.3 core §14.4 points, §14.4.1 basic point rasterization,
§13.5 clipping of points; GLSL 4.30 §7.1 gl_PointSize, §7.1.2 gl_PointCoord).

GL's rule: a point of size `size` at window position (x_w, y_w) produces the fragments whose
centres lie inside the square of side `size` centred on it; each gets the vertex's depth and
outputs, and gl_PointCoord = (1/2 + (x_f + 1/2 - x_w) / size, 1/2 -+ (y_f + 1/2 - y_w) / size)
(- for UPPER_LEFT, + for LOWER_LEFT). Where GL leaves the details to the implementation,
refrender does exactly what Mesa llvmpipe 22.3 does (docs/semantics.md, "Points"):

- clipping (draw_pipe_clip.c clip_point): a point whose vertex lies outside the clip volume,
  any of the six planes (clip.clip_code, NaN counts as outside), is discarded whole, however
  wide; the square of one inside is cut at the viewport and the framebuffer, the pixels a
  triangle may write (lp_setup_point.c try_setup_point intersects it with draw_regions, which
  lp_setup.c try_update_scene_state intersects with the viewport rectangle vpwh: measured on
  Mesa 22.3.6, docs/semantics.md "Points");
- size (lp_setup_point.c try_setup_point): min(size, 255) (LP_MAX_POINT_WIDTH), snapped to
  1/256 pixel by util_iround (half away from zero, in float32), at least one pixel:
  fw = max(256, iround(256 size));
- the square (the same function): X = iround(256 (x_w - 1/2)) - fw // 2, covering the pixels
  px with X <= 256 px < X + fw (left and bottom edges inclusive, right and top exclusive, the
  tie rule of llvmpipe's four point planes), and the same for y;
- depth and outputs (setup_point_coefficients): constant planes, z_w and 1/w_c of the vertex,
  flat and noperspective outputs as written, smooth ones as output * (1/w_c) (the kernel
  multiplies them by 1 / (1/w_c) at the fragment, as for triangles);
- gl_PointCoord (texcoord_coef): the planes dadx = 256 / fw, a0 = 0.5 - dadx (x_w - 1/2) (the
  difference in double, rounded to float32 once, as C computes it), and the same for t with
  dady = -+256 / fw; perspective (smooth), so all three are multiplied by 1/w_c, and the kernel's
  fma(dady, y, fma(dadx, x, a0)) * (1 / (1/w_c)) gives the fragment's value.

A point is handed to the tile kernel (tiles.shade_tiles) as a primitive whose three edge
functions are 0 (every pixel of its bounding box passes E + bias >= 0) and whose bounding box is
exactly the covered rectangle, so coverage packing, the shader and every per-fragment operation
are the triangles' own.
"""

import numpy as np
from numba import njit

from refrender.raster.clip import clip_code, window_position
from refrender.raster.engine.borrow import borrowed, keep_alive
from refrender.raster.interpolate import SMOOTH

F0 = np.float32(0.0)
F05 = np.float32(0.5)
F256 = np.float32(256.0)
MAX_POINT_SIZE = np.float32(255.0)     # llvmpipe's LP_MAX_POINT_WIDTH (lp_limits.h), GL_POINT_SIZE_RANGE's max
INT_MIN = np.int64(-2147483648)        # what x86-64's float -> int32 conversion gives NaN and overflows


@njit(cache=True, error_model="numpy")
def iround(f):
    """Mesa's util_iround (u_math.h) on x86-64: (int)(f + 0.5f) for f >= 0, else (int)(f - 0.5f),
    the sum in float32 and the conversion truncating (INT_MIN for NaN and out of range)."""
    f = np.float32(f)
    g = f + F05 if f >= F0 else f - F05
    if not (g > -2147483649.0 and g < 2147483648.0):
        return INT_MIN
    return np.int64(g)


@njit(cache=True, error_model="numpy")
def snapped_size(size):
    """The point's side in 1/256 pixel: max(256, iround(256 min(size, 255)))."""
    if size > MAX_POINT_SIZE:
        size = MAX_POINT_SIZE
    return max(np.int64(256), iround(F256 * np.float32(size)))


@njit(cache=True, error_model="numpy")
def _ceil_div256(v):
    return -((-v) >> 8)


@njit(cache=True, error_model="numpy")
def covered_range(centre, fw, grow=0):
    """The pixels [lo, hi] of one axis inside a point's square: X <= 256 p < X + fw with
    X = iround(256 (centre - 1/2)) - fw // 2 (llvmpipe's bounding box and four planes).
    grow (1/256 pixel, not GL: State.coverage_offset, for the port judge) moves both edges
    out (> 0) or in (< 0) by that much."""
    lo = iround(F256 * (np.float32(centre) - F05)) - fw // 2 - grow
    return _ceil_div256(lo), _ceil_div256(lo + fw + 2 * grow) - 1


@njit(cache=True, error_model="numpy")
def point_coord_plane(centre, fw, sign, oow, perspective, out):
    """llvmpipe's texcoord_coef for one axis: out = (a0, d) with d = sign * 256 / fw and
    a0 = float(0.5 - double(d (centre - 1/2))), both times 1/w_c for a perspective input."""
    d = F256 / np.float32(fw)
    if sign < 0:
        d = -d
    a0 = np.float32(np.float64(0.5) - np.float64(d * (np.float32(centre) - F05)))
    if perspective:
        d, a0 = d * oow, a0 * oow
    out[0], out[1] = a0, d


@njit(cache=True, error_model="numpy")
def setup_points(verts, rows, sizes, vp, interp, point_coord, upper_left, bounds, grow=0):
    """Clip, project and set up points for the tile kernel.

    verts: float32 (N, 4 + nv) clip-space vertex rows; rows: int64 (P,) the points' rows in
    submission order; sizes: float32 (P,) their sizes (points.point_sizes); vp: clip.py's viewport
    row; interp: the fragment inputs' qualifiers; point_coord: the first of gl_PointCoord's two
    inputs, or -1; upper_left: POINT_SPRITE_COORD_ORIGIN is UPPER_LEFT; bounds: int64[4], the
    pixels that may be written (x0, y0, x1, y1), half-open; grow: covered_range's (0: GL's rule).
    Returns what rasterize.setup_triangles returns (edges, bias, bbox, planes, src2, front: see
    there), with zero edges, the covered rectangle as bbox, constant planes (module doc) and src2
    the index in `rows`.
    """
    n = rows.shape[0]
    nv = verts.shape[1] - 4
    verts = borrowed(verts)
    edges = np.zeros((n, 3, 3), np.int64)
    bias = np.zeros((n, 3), np.int64)
    bbox = np.empty((n, 4), np.int64)
    planes = np.zeros((n, 2 + nv, 3), np.float32)
    src2 = np.empty(n, np.int64)
    front = np.ones(n, np.uint8)
    wpos_mem = np.empty(4, np.float32)
    wpos, planes_out = borrowed(wpos_mem), borrowed(planes)
    m = 0
    for p in range(n):
        v = verts[rows[p]]
        if clip_code(v) != 0:
            continue                     # clip_point: outside one plane, the whole point goes
        window_position(v, vp, True, wpos)
        if not (np.isfinite(wpos[0]) and np.isfinite(wpos[1]) and np.isfinite(wpos[3])):
            continue                     # w_c = 0 at the origin: no window position
        fw = snapped_size(sizes[p])
        x0, x1 = covered_range(wpos[0], fw, grow)
        y0, y1 = covered_range(wpos[1], fw, grow)
        x0, y0 = max(x0, bounds[0]), max(y0, bounds[1])
        x1, y1 = min(x1, bounds[2] - 1), min(y1, bounds[3] - 1)
        if x0 > x1 or y0 > y1:
            continue
        bbox[m, 0], bbox[m, 1], bbox[m, 2], bbox[m, 3] = x0, y0, x1, y1
        oow = wpos[3]
        pl = planes_out[m]
        pl[0, 0], pl[1, 0] = wpos[2], oow
        for c in range(nv):
            pl[2 + c, 0] = v[4 + c] * oow if interp[c] == SMOOTH else v[4 + c]
        if point_coord >= 0:
            perspective = interp[point_coord] == SMOOTH
            point_coord_plane(wpos[0], fw, 1, oow, perspective, pl[2 + point_coord, 0:2])
            point_coord_plane(wpos[1], fw, -1 if upper_left else 1, oow, perspective, pl[3 + point_coord, 0::2])
        src2[m] = p
        m += 1
    keep_alive(wpos_mem)
    return edges[:m], bias[:m], bbox[:m], planes[:m], src2[:m], front[:m]


def point_sizes(state, prog, verts, rows):
    """§14.4: each point's size, float32 (P,): the vertex shader's gl_PointSize when
    PROGRAM_POINT_SIZE is enabled and the program writes it, else the state's point size, which
    Mesa's state tracker clamps to [0, 255] (st_atom_rasterizer.c; snapped_size clamps both)."""
    if state.program_point_size and prog.point_size >= 0:
        return np.ascontiguousarray(verts[rows, 4 + prog.point_size], np.float32)
    return np.full(len(rows), min(state.point_size, float(MAX_POINT_SIZE)), np.float32)
