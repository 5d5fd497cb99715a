"""The per-tile fragment loop: coverage, interpolation, the fragment shader and the
per-fragment operations (GL 4.3 §14.6.1 coverage, §15 fragment shaders, §17.3).

Tiles (64x64) are independent, so they run under prange; inside a tile the
triangles are walked in submission order, so each pixel sees its fragments in
primitive order and the bytes do not depend on the thread count (§2.1, §17).

Depth is tested before the fragment shader runs and written after it keeps the
fragment. Shaders have no side effects and cannot write gl_FragDepth here, so this
gives exactly the late-test result of §17.3.6 (the "as if" rule), only faster.
"""

import numpy as np
from numba import njit, prange

from refrender.raster.fragment_ops import (DEPTH_UNORM24, clamp01, depth_passes,
                                           depth_to_unorm24, write_float32, write_unorm8)
from refrender.raster.interpolate import interpolate_fragment, triangle_coefficients
from refrender.raster.rasterize import TILE

F1 = np.float32(1.0)


# Not disk-cached: it takes the user's fragment shader (a numba dispatcher) as an argument.
@njit(parallel=True)
def shade_tiles(fs, offsets, tile_tris, tiles_x, edges, bias, bbox, area, attrs, front,
                interp, uniforms, textures, n_outputs,
                colors8, attach8, blend8, n8, colorsf, attachf, blendf, nf,
                blend_src, blend_dst, blend_eq,
                depth24, depthf, depth_kind, depth_test, depth_func, depth_mask, trace):
    n_tiles = offsets.shape[0] - 1
    n_attr = attrs.shape[2]
    n_in = n_attr - 2
    for ti in prange(n_tiles):
        first, last = offsets[ti], offsets[ti + 1]
        if first == last:
            continue
        tx0 = (ti % tiles_x) * TILE
        ty0 = (ti // tiles_x) * TILE
        # per-tile scratch, reused for every fragment of the tile
        base = np.empty(n_attr, np.float32)
        d0 = np.empty(n_attr, np.float32)
        d1 = np.empty(n_attr, np.float32)
        frag_coord = np.empty(4, np.float32)
        inputs = np.empty(n_in, np.float32)
        out = np.empty((n_outputs, 4), np.float32)
        src_tmp = np.empty(4, np.float32)
        dst_tmp = np.empty(4, np.float32)
        for j in range(first, last):
            t = tile_tris[j]
            x0 = max(bbox[t, 0], tx0)
            y0 = max(bbox[t, 1], ty0)
            x1 = min(bbox[t, 2], tx0 + TILE - 1)
            y1 = min(bbox[t, 3], ty0 + TILE - 1)
            a0, b0, c0 = edges[t, 0, 0] * 256, edges[t, 0, 1] * 256, edges[t, 0, 2]
            a1, b1, c1 = edges[t, 1, 0] * 256, edges[t, 1, 1] * 256, edges[t, 1, 2]
            a2, b2, c2 = edges[t, 2, 0] * 256, edges[t, 2, 1] * 256, edges[t, 2, 2]
            k0, k1, k2 = bias[t, 0], bias[t, 1], bias[t, 2]
            inv_area = F1 / np.float32(area[t])
            triangle_coefficients(attrs[t], base, d0, d1)
            is_front = front[t] != 0
            for y in range(y0, y1 + 1):
                e0 = a0 * x0 + b0 * y + c0
                e1 = a1 * x0 + b1 * y + c1
                e2 = a2 * x0 + b2 * y + c2
                for x in range(x0, x1 + 1):
                    if e0 + k0 >= 0 and e1 + k1 >= 0 and e2 + k2 >= 0:
                        interpolate_fragment(e0, e1, inv_area, attrs[t], interp, base, d0, d1,
                                             x, y, frag_coord, inputs)
                        _fragment(fs, x, y, t, frag_coord, inputs, is_front, uniforms, textures,
                                  out, colors8, attach8, blend8, n8, colorsf, attachf, blendf, nf,
                                  blend_src, blend_dst, blend_eq, depth24, depthf, depth_kind,
                                  depth_test, depth_func, depth_mask, src_tmp, dst_tmp, trace)
                    e0 += a0
                    e1 += a1
                    e2 += a2


@njit
def _fragment(fs, x, y, t, frag_coord, inputs, is_front, uniforms, textures, out,
              colors8, attach8, blend8, n8, colorsf, attachf, blendf, nf,
              blend_src, blend_dst, blend_eq, depth24, depthf, depth_kind,
              depth_test, depth_func, depth_mask, src_tmp, dst_tmp, trace):
    """One fragment: early depth test, shader, depth write, colour writes."""
    tracing = trace[0] == x and trace[1] == y
    test_depth = depth_test and depth_kind != 0
    z = clamp01(frag_coord[2])
    z24 = depth_to_unorm24(z) if depth_kind == DEPTH_UNORM24 else np.uint32(0)
    if test_depth:
        if depth_kind == DEPTH_UNORM24:
            passed = depth_passes(depth_func, z24, depth24[y, x])
        else:
            passed = depth_passes(depth_func, z, depthf[y, x])
        if not passed:
            if tracing:
                _trace_record(trace, t, frag_coord[2], 0, colors8, colorsf, n8, nf, x, y)
            return
    out[:, :] = 0
    if not fs(frag_coord, inputs, is_front, uniforms, textures, out):
        if tracing:
            _trace_record(trace, t, frag_coord[2], 1, colors8, colorsf, n8, nf, x, y)
        return
    if test_depth and depth_mask:
        if depth_kind == DEPTH_UNORM24:
            depth24[y, x] = z24
        else:
            depthf[y, x] = z
    for i in range(n8):
        o = attach8[i]
        if o < out.shape[0]:
            write_unorm8(colors8[i], y, x, out[o], blend8[i] != 0, blend_src, blend_dst,
                         blend_eq, src_tmp, dst_tmp)
    for i in range(nf):
        o = attachf[i]
        if o < out.shape[0]:
            write_float32(colorsf[i], y, x, out[o], blendf[i] != 0, blend_src, blend_dst,
                          blend_eq, src_tmp, dst_tmp)
    if tracing:
        _trace_record(trace, t, frag_coord[2], 2, colors8, colorsf, n8, nf, x, y)


@njit(cache=True)
def _trace_record(trace, t, z, result, colors8, colorsf, n8, nf, x, y):
    """Append (triangle, z_w, result, colour of attachment 0 after) to the trace buffer.

    trace: float64 [x, y, count, then 7 floats per record]; result 0 = depth fail,
    1 = discarded, 2 = written. Only one pixel is traced, so one thread writes it.
    """
    n = int(trace[2])
    at = 3 + 7 * n
    if at + 7 > trace.shape[0]:
        return
    trace[at] = t
    trace[at + 1] = z
    trace[at + 2] = result
    for c in range(4):
        if n8 > 0:
            v = np.float64(colors8[0][y, x, c]) / 255.0 if c < colors8[0].shape[2] else 1.0
        elif nf > 0:
            v = np.float64(colorsf[0][y, x, c]) if c < colorsf[0].shape[2] else 1.0
        else:
            v = 0.0
        trace[at + 3 + c] = v
    trace[2] = n + 1
