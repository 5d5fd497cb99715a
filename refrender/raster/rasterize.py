"""Polygon rasterization set-up and tile binning (GL 4.3 §14.6.1, §14.2, §14.6.4).

- Window positions are snapped to 8 sub-pixel bits: X = RNE((x_w - 0.5) * 256) as
  int64, so the centre of pixel (px, py) is the integer point (256 px, 256 py)
  (llvmpipe's calc_fixed_position). x_w - 0.5 and the product by 256 are exact in
  float32 for |x_w| < 2^22, so float32 and float64 give the same snap.
- Facing and zero-area culling use the snapped signed area (eq. 14.8, doubled, in
  int64): area > 0 is counter-clockwise in GL window coordinates (y up).
- Edge functions are exact int64; a pixel centre is inside when every edge value
  is > 0, or == 0 on an edge that owns ties: left edges (interior at +x) and
  horizontal bottom edges (interior at +y), as llvmpipe and dEQP do in GL coordinates.
- Triangles are binned, in submission order, into 64x64-pixel tiles.
"""

import numpy as np
from numba import njit

from refrender.raster import constants as C
from refrender.raster.engine.borrow import borrowed, keep_alive
from refrender.raster.interpolate import triangle_planes

TILE = 64
F256 = np.float32(256.0)
F05 = np.float32(0.5)


@njit(cache=True, error_model="numpy")
def snap(v):
    """8 sub-pixel bits, pixel centre pre-offset, round-to-nearest-even."""
    return np.int64(np.rint((np.float32(v) - F05) * F256))


@njit(cache=True, error_model="numpy")
def _ceil_div256(v):
    return -((-v) >> 8)


@njit(cache=True, error_model="numpy")
def setup_triangles(pos, var, src, interp, cull_front, cull_back, front_is_ccw, bounds,
                    last_convention, coverage_offset=0.0):
    """Snap, cull and orient window-space triangles; compute edge functions and bounds.

    pos: float32 (K, 3, 4) from clip.clip_and_project; var: float32 (K, 3, nv).
    bounds: int64[4] = (x0, y0, x1, y1), the pixels that may be written (half-open).
    coverage_offset: pixels (State.coverage_offset; 0 is GL's rule): every edge moves by this
    much along its outward normal, so that a centre is covered when its distance to the
    snapped triangle, outside (> 0) or inside (< 0), is at most |offset| (dilated) or at
    least (shrunk): E_k gains ceil(|offset| * 256 * |edge|) with the offset's sign, and the
    bounding box grows by ceil(256 * offset) sub-pixels when the offset is positive.
    Returns the kept triangles, counter-clockwise, in input order:
      edges int64 (M, 3, 3): (A, B, C) of edge k (opposite vertex k) with
             E_k(px, py) = A*256*px + B*256*py + C;
      bias  int64 (M, 3): 0 when edge k owns ties, -1 otherwise (inside: E + bias >= 0);
      bbox  int64 (M, 4): pixel rectangle (x0, y0, x1, y1), inclusive;
      area  int64 (M,): twice the snapped area (> 0);
      planes float32 (M, 2 + nv, 3): plane equations of z_w, 1/w_c and the outputs
             (interpolate.triangle_planes);
      src2  int64 (M,): the assembled triangle (src of that clip output);
      front uint8 (M,): 1 when front-facing.
    """
    k_in = pos.shape[0]
    nv = var.shape[2]
    pos, var = borrowed(pos), borrowed(var)    # rows taken per triangle: no reference counting
    edges = np.empty((k_in, 3, 3), np.int64)
    bias = np.empty((k_in, 3), np.int64)
    bbox = np.empty((k_in, 4), np.int64)
    area = np.empty(k_in, np.int64)
    planes = np.empty((k_in, 2 + nv, 3), np.float32)
    src2 = np.empty(k_in, np.int64)
    front = np.empty(k_in, np.uint8)
    planes_out = borrowed(planes)
    xs = np.empty(3, np.int64)
    ys = np.empty(3, np.int64)
    order = np.empty(3, np.int64)
    porder_mem = np.empty(3, np.int64)
    porder = borrowed(porder_mem)
    m = 0
    for t in range(k_in):
        for j in range(3):
            xs[j] = snap(pos[t, j, 0])
            ys[j] = snap(pos[t, j, 1])
        # eq. 14.8 (times 2) on the snapped positions
        a2 = ((xs[0] * ys[1] - xs[1] * ys[0]) + (xs[1] * ys[2] - xs[2] * ys[1])
              + (xs[2] * ys[0] - xs[0] * ys[2]))
        if a2 == 0:
            continue
        ccw = a2 > 0
        is_front = ccw == front_is_ccw
        if (is_front and cull_front) or ((not is_front) and cull_back):
            continue
        order[0], order[1], order[2] = (0, 1, 2) if ccw else (0, 2, 1)
        if not ccw:
            a2 = -a2
        x0, y0 = xs[order[0]], ys[order[0]]
        x1, y1 = xs[order[1]], ys[order[1]]
        x2, y2 = xs[order[2]], ys[order[2]]
        grow = np.int64(np.ceil(coverage_offset * 256.0)) if coverage_offset > 0.0 else np.int64(0)
        bx0 = max(_ceil_div256(min(x0, min(x1, x2)) - grow), bounds[0])
        by0 = max(_ceil_div256(min(y0, min(y1, y2)) - grow), bounds[1])
        bx1 = min((max(x0, max(x1, x2)) + grow) >> 8, bounds[2] - 1)
        by1 = min((max(y0, max(y1, y2)) + grow) >> 8, bounds[3] - 1)
        if bx0 > bx1 or by0 > by1:
            continue
        for k in range(3):
            ia = order[(k + 1) % 3]
            ib = order[(k + 2) % 3]
            dx = xs[ib] - xs[ia]
            dy = ys[ib] - ys[ia]
            # E_k(p) = dx (p_y - y_a) - dy (p_x - x_a): > 0 inside a CCW triangle
            edges[m, k, 0] = -dy
            edges[m, k, 1] = dx
            edges[m, k, 2] = dy * xs[ia] - dx * ys[ia]
            owns = dy < 0 or (dy == 0 and dx > 0)
            bias[m, k] = 0 if owns else -1
            if coverage_offset != 0.0:
                # distance (pixels) of p from the edge's line: E_k / (256 |edge|), |edge| in 1/256 px
                move = np.int64(np.ceil(abs(coverage_offset) * 256.0 * np.sqrt(np.float64(dx * dx + dy * dy))))
                bias[m, k] += move if coverage_offset > 0.0 else -move
        bbox[m, 0], bbox[m, 1], bbox[m, 2], bbox[m, 3] = bx0, by0, bx1, by1
        area[m] = a2
        # plane equations in llvmpipe's vertex order (lp_setup_tri.c triangle_both:
        # its positive area is GL's clockwise, and the other winding is reordered
        # (v1, v0, v2), or (v0, v2, v1) under the first-vertex convention)
        if not ccw:
            porder[0], porder[1], porder[2] = 0, 1, 2
        elif last_convention:
            porder[0], porder[1], porder[2] = 1, 0, 2
        else:
            porder[0], porder[1], porder[2] = 0, 2, 1
        triangle_planes(pos[t], var[t], porder, interp, planes_out[m])
        src2[m] = src[t]
        front[m] = 1 if is_front else 0
        m += 1
    keep_alive(porder_mem)
    return edges[:m], bias[:m], bbox[:m], area[:m], planes[:m], src2[:m], front[:m]


@njit(cache=True, error_model="numpy")
def bin_triangles(bbox, width, height):
    """Lists of triangles per 64x64 tile, each list in submission order.

    Returns (offsets int64 (n_tiles + 1,), tris int64 (total,), tiles_x); tile
    (tx, ty) = tx + tiles_x * ty holds tris[offsets[i]:offsets[i + 1]].
    """
    tiles_x = (width + TILE - 1) // TILE
    tiles_y = (height + TILE - 1) // TILE
    n_tiles = tiles_x * tiles_y
    counts = np.zeros(n_tiles + 1, np.int64)
    for t in range(bbox.shape[0]):
        for ty in range(bbox[t, 1] // TILE, bbox[t, 3] // TILE + 1):
            for tx in range(bbox[t, 0] // TILE, bbox[t, 2] // TILE + 1):
                counts[tx + tiles_x * ty + 1] += 1
    offsets = np.cumsum(counts)
    fill = offsets[:-1].copy()
    tris = np.empty(offsets[-1], np.int64)
    for t in range(bbox.shape[0]):
        for ty in range(bbox[t, 1] // TILE, bbox[t, 3] // TILE + 1):
            for tx in range(bbox[t, 0] // TILE, bbox[t, 2] // TILE + 1):
                i = tx + tiles_x * ty
                tris[fill[i]] = t
                fill[i] += 1
    return offsets, tris, tiles_x


def cull_flags(state):
    """(cull_front, cull_back, front_is_ccw) from glCullFace / glFrontFace (§14.6.1)."""
    if not state.cull_face:
        return False, False, state.front_face == C.CCW
    return (state.cull_mode in (C.FRONT, C.FRONT_AND_BACK),
            state.cull_mode in (C.BACK, C.FRONT_AND_BACK),
            state.front_face == C.CCW)
