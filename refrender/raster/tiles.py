"""The per-tile fragment loop: coverage, interpolation, the fragment shader and the
per-fragment operations (GL 4.3 §14.6.1 coverage, §15 fragment shaders, §17.3).

Tiles (64x64) are independent, so chunks of them run on several threads
(refrender/raster/engine/threads.py); inside a tile the triangles are walked in
submission order, so each pixel sees its fragments in primitive order and the
bytes do not depend on the thread count (§2.1, §17).

For each row of a triangle's bounding box the covered span is solved exactly
from the three integer edge functions (E + bias >= 0 is linear in x), or walked
when the row is short. The span is then handled in three passes: interpolation
(simple loops that vectorize), depth test and fragment shader per pixel (the
outputs stashed per pixel), and the colour writes of the kept fragments. Each
pixel occurs once in a span, so the passes keep GL's per-pixel order.

Depth is tested before the fragment shader runs and written after it keeps the
fragment. Shaders have no side effects and cannot write gl_FragDepth here, so this
gives exactly the late-test result of §17.3.6 (the "as if" rule), only faster.

The hot loop is written out in one function on purpose: numba passes arrays to
helper functions with reference counting, which costs more than the work here,
so helpers take and return scalars only.
"""

import numpy as np
from numba import njit

from refrender.raster.engine.borrow import borrowed, keep_alive
from refrender.raster.fragment_ops import (DEPTH_UNORM24, blend, blend_unorm8, clamp01, depth_passes,
                                           depth_to_unorm24, float_to_unorm8)
from refrender.raster.interpolate import FLAT, SMOOTH, evaluate
from refrender.raster.engine.lanes import WIDTH, lanes_out, lanes_rows
from refrender.raster.rasterize import TILE

F0 = np.float32(0.0)
F1 = np.float32(1.0)
F05 = np.float32(0.5)
TRACE_RECORD = 8       # floats per traced fragment
NARROW = 24            # rows narrower than this are walked, wider ones solved
TRACE_DEPTH_FAIL, TRACE_DISCARDED, TRACE_WRITTEN = 0, 1, 2


@njit(cache=True, error_model="numpy")
def edge_span(a, r, k, lo, hi):
    """Narrow [lo, hi] to the x where a*x + r + k >= 0 (exact integer arithmetic)."""
    if a > 0:
        lo = max(lo, -((r + k) // a))        # ceil((-r - k) / a)
    elif a < 0:
        hi = min(hi, (r + k) // (-a))        # floor((r + k) / -a)
    elif r + k < 0:
        hi = lo - 1
    return lo, hi


@njit(cache=True, error_model="numpy")
def scan_span(a0, r0, k0, a1, r1, k1, a2, r2, k2, lo, hi):
    """The covered span of a row found by walking it (the coverage of a row of a
    triangle is one run, so: skip uncovered pixels, then take covered ones).
    Cheaper than edge_span's divisions on short rows."""
    e0, e1, e2 = a0 * lo + r0 + k0, a1 * lo + r1 + k1, a2 * lo + r2 + k2
    x = lo
    while x <= hi and not (e0 >= 0 and e1 >= 0 and e2 >= 0):
        x += 1
        e0 += a0
        e1 += a1
        e2 += a2
    first = x
    while x <= hi and e0 >= 0 and e1 >= 0 and e2 >= 0:
        x += 1
        e0 += a0
        e1 += a1
        e2 += a2
    return first, x - 1


@njit(cache=True, error_model="numpy")
def trace_record(trace, t, z, result, r, g, b, a):
    """Append one fragment to the trace buffer: [x, y, count, records...], each record
    (triangle, z_w, result, r, g, b, a, 0) with the pixel's first attachment after it."""
    n = int(trace[2])
    at = 3 + TRACE_RECORD * n
    if at + TRACE_RECORD <= trace.shape[0]:
        trace[at], trace[at + 1], trace[at + 2] = t, z, result
        trace[at + 3], trace[at + 4], trace[at + 5], trace[at + 6] = r, g, b, a
        trace[2] = n + 1


# Takes the user's fragment shader; draw.py runs it through specialize.bind (disk-cached)
# on chunks [lo, hi) of the non-empty tiles `tile_ids`, one thread per chunk.
@njit(nogil=True, error_model="numpy")
def shade_tiles(fs, lo_tile, hi_tile, tile_ids, offsets, tile_tris, tiles_x, edges, bias, bbox, planes, front,
                interp, uniforms, textures, n_outputs,
                colors8, attach8, blend8, n8, colorsf, attachf, blendf, nf,
                blend_src, blend_dst, blend_eq,
                depth24, depthf, depth_kind, depth_test, depth_func, depth_mask, trace, lanes):
    n_attr = planes.shape[1]
    n_in = n_attr - 2
    test_depth = depth_test and depth_kind != 0
    write_depth = test_depth and depth_mask
    depth_is_24 = depth_kind == DEPTH_UNORM24
    trace_x, trace_y = np.int64(trace[0]), np.int64(trace[1])
    # Scratch reused for every fragment. What the shader gets is borrowed (borrow.py): no
    # reference count, so no atomic operation per fragment; the owners live to keep_alive.
    frag_coord_mem = np.empty(4, np.float32)
    inputs_mem = np.empty(n_in, np.float32)
    out_mem = np.empty((n_outputs, 4), np.float32)
    frag_coord, inputs, out = borrowed(frag_coord_mem), borrowed(inputs_mem), borrowed(out_mem)
    # The caller's arrays, alive for the whole call: borrowed, so that taking a triangle's
    # planes or an attachment out of its tuple costs no atomic operation (per row, that
    # was most of the time of small triangles).
    uniforms, planes, colors8, colorsf = borrowed(uniforms), borrowed(planes), borrowed(colors8), borrowed(colorsf)
    z_row = np.empty(TILE, np.float32)
    z24_row = np.empty(TILE, np.uint32)        # the span's depths as stored: DEPTH24 ...
    zf_row = np.empty(TILE, np.float32)        # ... or DEPTH32F (clamped), tested in pass 1
    oow_row = np.empty(TILE, np.float32)
    w_row = np.empty(TILE, np.float32)
    in_row = np.empty((n_in, TILE), np.float32)
    out_row = np.empty((n_outputs, 4, TILE), np.float32)
    keep_row = np.zeros(TILE, np.uint8)
    fc_row = np.empty((4, TILE), np.float32)     # frag_coord of the span, for lanes shading
    for k in range(lo_tile, hi_tile):
        ti = tile_ids[k]
        first, last = offsets[ti], offsets[ti + 1]
        tx0 = (ti % tiles_x) * TILE
        ty0 = (ti // tiles_x) * TILE
        for j in range(first, last):
            t = tile_tris[j]
            x_lo = max(bbox[t, 0], tx0)
            y_lo = max(bbox[t, 1], ty0)
            x_hi = min(bbox[t, 2], tx0 + TILE - 1)
            y_hi = min(bbox[t, 3], ty0 + TILE - 1)
            a0, b0, c0 = edges[t, 0, 0] * 256, edges[t, 0, 1] * 256, edges[t, 0, 2]
            a1, b1, c1 = edges[t, 1, 0] * 256, edges[t, 1, 1] * 256, edges[t, 1, 2]
            a2, b2, c2 = edges[t, 2, 0] * 256, edges[t, 2, 1] * 256, edges[t, 2, 2]
            k0, k1, k2 = bias[t, 0], bias[t, 1], bias[t, 2]
            pl = planes[t]
            is_front = front[t] != 0
            for y in range(y_lo, y_hi + 1):
                r0, r1, r2 = b0 * y + c0, b1 * y + c1, b2 * y + c2
                if x_hi - x_lo < NARROW:
                    lo, hi = scan_span(a0, r0, k0, a1, r1, k1, a2, r2, k2, x_lo, x_hi)
                else:
                    lo, hi = edge_span(a0, r0, k0, x_lo, x_hi)
                    lo, hi = edge_span(a1, r1, k1, lo, hi)
                    lo, hi = edge_span(a2, r2, k2, lo, hi)
                fy = np.float32(y)
                # Interpolate the whole span first: simple loops that LLVM vectorizes.
                n_span = hi - lo + 1
                if n_span <= 0:          # the row misses the triangle
                    continue
                for i in range(n_span):
                    fx = np.float32(lo + i)
                    z_row[i] = evaluate(pl[0, 0], pl[0, 1], pl[0, 2], fx, fy)        # eq. 14.10
                    oow = evaluate(pl[1, 0], pl[1, 1], pl[1, 2], fx, fy)
                    oow_row[i] = oow
                    w_row[i] = F1 / oow
                for c in range(n_in):
                    q = interp[c]
                    p0, p1, p2 = pl[2 + c, 0], pl[2 + c, 1], pl[2 + c, 2]
                    if q == FLAT:
                        for i in range(n_span):
                            in_row[c, i] = p0
                    elif q == SMOOTH:                                       # eq. 14.9
                        for i in range(n_span):
                            in_row[c, i] = evaluate(p0, p1, p2, np.float32(lo + i), fy) * w_row[i]
                    else:
                        for i in range(n_span):
                            in_row[c, i] = evaluate(p0, p1, p2, np.float32(lo + i), fy)
                # 1. Depth test of the span (before shading: see the module docstring):
                #    keep_row[i] = 1 when the fragment passed, 0 when it failed.
                for i in range(n_span):
                    keep_row[i] = 1
                    if test_depth:
                        x = lo + i
                        zc = clamp01(z_row[i])
                        if depth_is_24:
                            z24_row[i] = depth_to_unorm24(zc)
                            passed = depth_passes(depth_func, z24_row[i], depth24[y, x])
                        else:
                            zf_row[i] = zc
                            passed = depth_passes(depth_func, zc, depthf[y, x])
                        if not passed:
                            keep_row[i] = 0
                            if x == trace_x and y == trace_y:
                                trace_record(trace, t, z_row[i], TRACE_DEPTH_FAIL, F0, F0, F0, F0)
                # 2. The fragment shader on the fragments that passed (keep_row 2: discarded).
                if lanes is None:          # one fragment at a time
                    for i in range(n_span):
                        if keep_row[i] == 0:
                            continue
                        frag_coord[0] = np.float32(lo + i) + F05
                        frag_coord[1] = fy + F05
                        frag_coord[2] = z_row[i]
                        frag_coord[3] = oow_row[i]
                        for c in range(n_in):
                            inputs[c] = in_row[c, i]
                        for o in range(n_outputs):
                            for c in range(4):
                                out[o, c] = F0
                        if fs(frag_coord, inputs, is_front, uniforms, textures, out):
                            for o in range(n_outputs):
                                for c in range(4):
                                    out_row[o, c, i] = out[o, c]
                        else:
                            keep_row[i] = 2
                else:                      # eight at a time (lanes.py), the same bits per lane
                    for i in range(n_span):
                        fc_row[0, i] = np.float32(lo + i) + F05
                        fc_row[1, i] = fy + F05
                        fc_row[2, i] = z_row[i]
                        fc_row[3, i] = oow_row[i]
                    # the last group's spare lanes compute a copy of the last fragment, discarded
                    for i in range(n_span, (n_span + WIDTH - 1) // WIDTH * WIDTH):
                        for c in range(4):
                            fc_row[c, i] = fc_row[c, n_span - 1]
                        for c in range(n_in):
                            in_row[c, i] = in_row[c, n_span - 1]
                    for g in range(0, n_span, WIDTH):
                        for o in range(n_outputs):
                            for c in range(4):
                                for i in range(g, g + WIDTH):
                                    out_row[o, c, i] = F0
                        if not fs(lanes_rows(fc_row, g), lanes_rows(in_row, g), is_front, uniforms, textures,
                                  lanes_out(out_row, g)):
                            for i in range(g, min(g + WIDTH, n_span)):
                                if keep_row[i] == 1:
                                    keep_row[i] = 2
                # 3. Depth writes and the pixel trace of the fragments that reached the shader.
                for i in range(n_span):
                    if keep_row[i] == 0:
                        continue
                    x = lo + i
                    tracing = x == trace_x and y == trace_y
                    if keep_row[i] == 2:
                        keep_row[i] = 0
                        if tracing:
                            trace_record(trace, t, z_row[i], TRACE_DISCARDED, F0, F0, F0, F0)
                        continue
                    if write_depth:              # written only where tested: pass 1's values
                        if depth_is_24:
                            depth24[y, x] = z24_row[i]
                        else:
                            depthf[y, x] = zf_row[i]
                    if tracing:
                        trace_record(trace, t, z_row[i], TRACE_WRITTEN,
                                     out_row[0, 0, i], out_row[0, 1, i], out_row[0, 2, i], out_row[0, 3, i])
                # Colour writes for the span's kept fragments, in a loop without calls.
                for i in range(n8):                   # UNORM8 attachments (§17.3.8, eq. 2.3)
                    o = attach8[i]
                    if o >= n_outputs:
                        continue
                    target = colors8[i]
                    nc = target.shape[2]
                    if blend8[i] == 0:
                        for j in range(n_span):
                            if keep_row[j]:
                                for c in range(nc):
                                    target[y, lo + j, c] = float_to_unorm8(out_row[o, c, j])
                        continue
                    for j in range(n_span):
                        if keep_row[j]:
                            x = lo + j
                            s_a = np.int64(float_to_unorm8(out_row[o, 3, j]))
                            d_a = np.int64(target[y, x, 3]) if nc == 4 else np.int64(255)
                            for c in range(nc):
                                s_c = np.int64(float_to_unorm8(out_row[o, c, j]))
                                target[y, x, c] = blend_unorm8(blend_eq, blend_src, blend_dst, s_c,
                                                               s_a, np.int64(target[y, x, c]), d_a)
                for i in range(nf):                   # float attachments: unclamped
                    o = attachf[i]
                    if o >= n_outputs:
                        continue
                    target = colorsf[i]
                    nc = target.shape[2]
                    if blendf[i] == 0:
                        for j in range(n_span):
                            if keep_row[j]:
                                for c in range(nc):
                                    target[y, lo + j, c] = out_row[o, c, j]
                        continue
                    for j in range(n_span):
                        if keep_row[j]:
                            x = lo + j
                            s_a = out_row[o, 3, j]
                            d_a = target[y, x, 3] if nc == 4 else F1
                            for c in range(nc):
                                target[y, x, c] = blend(blend_eq, blend_src, blend_dst,
                                                        out_row[o, c, j], s_a, target[y, x, c], d_a)
    keep_alive(frag_coord_mem, inputs_mem, out_mem)
