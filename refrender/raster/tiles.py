"""The per-tile fragment loop: coverage, interpolation, the fragment shader and the
per-fragment operations (GL 4.3 §14.6.1 coverage, §15 fragment shaders, §17.3).

Tiles (64x64) are independent, so several threads shade them at once, each taking the
next tile from an atomic counter (engine/threads.parallel_items); inside a tile the
triangles are walked in submission order, so each pixel sees its fragments in primitive
order and the bytes do not depend on the thread count (§2.1, §17).

A triangle's covered pixels in a tile are found row by row, each row's span solved
exactly from the three integer edge functions (covered_span), and packed in that
order into batches of up to BATCH fragments (pack_fragments). A batch holds pixels of
one triangle only, so each pixel occurs at most once in it, and it is handled in named
steps, one spec rule each:

    interpolate_batch  eq. 14.9 / 14.10 for every input of the batch
    depth_test_batch   §17.3.6 against the stored depth (before the shader, see below)
    (shading)          the fragment shader, one fragment at a time or eight (lanes)
    depth_write_batch  §17.3.6's write for the fragments the shader kept
    write_unorm8_batch eq. 2.3 and §17.3.8 (8-bit integer blending) per UNORM8 target
    write_srgb8_batch  §17.3.9 sRGB encode, blending on linear values, per sRGB target
    write_float_batch  unclamped float targets (§17.3.8 in float32)

Depth is tested before the fragment shader runs and written after it keeps the
fragment. Shaders have no side effects and cannot write gl_FragDepth here, so this
gives exactly the late-test result of §17.3.6 (the "as if" rule), only faster (a fragment
that failed is not shaded, nor, with lanes, a group of eight that has none left). Each
pixel occurs once in a batch, so doing a batch step by step keeps GL's per-pixel
order. Packing whole rows of a small triangle together (instead of shading row by row)
fills the eight lanes of a group: the seaweed's rows are 17 pixels long on average.

The steps are inlined into the kernel (LLVM inlining: no call, and the arrays they
take are borrowed views, engine/borrow.py, so no reference counting). The kernel is
specialised per program by engine/specialize.bind with the compile-time key LANES,
DEPTH_FORMAT and SRGB_WRITES (the variant key, as llvmpipe's lp_fragment_shader_variant_key),
whose defaults are below.
"""

from typing import NamedTuple

import numpy as np
from numba import njit

from refrender.raster import constants as C
from refrender.raster.engine.atomic import fetch_add
from refrender.raster.engine.borrow import borrowed, keep_alive
from refrender.raster.engine.lanes import WIDTH, lanes_out, lanes_rows
from refrender.raster.engine.masks import lane_true
from refrender.raster.engine.swar8 import blend_over8
from refrender.raster.formats import SRGB8_TO_LINEAR
from refrender.raster.fragment_ops import (blend, blend_unorm8, clamp01, depth_passes, depth_to_unorm24, float_to_unorm8,
                                           linear_to_srgb8)
from refrender.raster.interpolate import FLAT, SMOOTH, evaluate
from refrender.raster.rasterize import TILE

F0 = np.float32(0.0)
F1 = np.float32(1.0)
F05 = np.float32(0.5)
INV255 = np.float32(1.0 / 255.0)     # UNORM8 -> float as c * (1/255), as the samplers convert
TRACE_RECORD = 8       # floats per traced fragment
NARROW = 24            # rows narrower than this are walked, wider ones solved
BATCH = 128            # fragments shaded together (a multiple of the lanes' WIDTH)
TRACE_DEPTH_FAIL, TRACE_DISCARDED, TRACE_WRITTEN = 0, 1, 2
TRACE_ALL = -2         # trace[:2] = (TRACE_ALL, TRACE_ALL): every fragment of the draw
TRACE_ROW = 1 << 16    # an every-fragment record's pixel: x + TRACE_ROW * y
KEPT, DEPTH_FAILED, DISCARDED = 1, 0, 2          # a fragment's fate in the batch's keep row

# The variant key's defaults (engine/specialize.bind writes the program's values).
LANES = False          # True: the shader runs on eight fragments at once (engine/lanes.py)
DEPTH_FORMAT = 0       # 0 (no depth test or no buffer), DEPTH_COMPONENT24 or DEPTH_COMPONENT32F
SRGB_WRITES = False    # True: some 8-bit target is SRGB8_ALPHA8 with FRAMEBUFFER_SRGB on (RenderTargets.srgb8)


class TileVariant(NamedTuple):
    """The compile-time key of a tile kernel: one compiled kernel per program and key."""
    lanes: bool
    depth_format: int
    srgb_writes: bool = False

    def constants(self) -> dict:
        return {"LANES": bool(self.lanes), "DEPTH_FORMAT": int(self.depth_format),
                "SRGB_WRITES": bool(self.srgb_writes)}


class Bins(NamedTuple):
    """The binned triangles (rasterize.bin_triangles): the tiles to shade, busiest first, and
    each tile's triangles in submission order, tris[offsets[tile]:offsets[tile + 1]]."""
    tile_ids: np.ndarray
    offsets: np.ndarray
    tris: np.ndarray
    tiles_x: int


class SetUpTriangles(NamedTuple):
    """What rasterize.setup_triangles gives each kept triangle: edge functions, tie biases,
    bounding box, plane equations (z_w, 1/w_c, inputs) and facing."""
    edges: np.ndarray
    bias: np.ndarray
    bbox: np.ndarray
    planes: np.ndarray
    front: np.ndarray


class RenderTargets(NamedTuple):
    """The draw's attachments, split by storage: 8-bit targets (RGBA8, RG8, R8, SRGB8_ALPHA8) and
    float targets (RGBA32F, R32F), each with the fragment output it receives (§17.4.1) and whether
    it blends (glEnablei), the 8-bit targets' sRGB flags (1: encode, §17.3.9), and the depth
    buffer of the key's DEPTH_FORMAT (the other one a dummy)."""
    colors8: tuple
    outputs8: np.ndarray
    blend8: np.ndarray
    srgb8: np.ndarray
    colorsf: tuple
    outputsf: np.ndarray
    blendf: np.ndarray
    depth24: np.ndarray
    depthf: np.ndarray


# --- coverage ----------------------------------------------------------------------------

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


@njit(cache=True, error_model="numpy", forceinline=True)
def covered_span(e0, e1, e2, y, x_lo, x_hi):
    """§14.6.1: the pixels [lo, hi] of row y inside all three edges, E + bias >= 0; each e is an
    edge's (A * 256, B * 256, C, bias)."""
    r0, r1, r2 = e0[1] * y + e0[2], e1[1] * y + e1[2], e2[1] * y + e2[2]
    if x_hi - x_lo < NARROW:
        return scan_span(e0[0], r0, e0[3], e1[0], r1, e1[3], e2[0], r2, e2[3], x_lo, x_hi)
    lo, hi = edge_span(e0[0], r0, e0[3], x_lo, x_hi)
    lo, hi = edge_span(e1[0], r1, e1[3], lo, hi)
    return edge_span(e2[0], r2, e2[3], lo, hi)


@njit(cache=True, error_model="numpy", forceinline=True)
def pack_fragments(e0, e1, e2, x_lo, x_hi, y_hi, y, x, x_end, frag_x, frag_y, frag_xy):
    """The next covered pixels of a triangle in a tile, up to BATCH of them, into frag_x and
    frag_y (and as float32 into frag_xy's two rows), row by row from the bottom. (y, x, x_end) is
    where the last call stopped: the pixels x..x_end of row y are covered and not packed yet.
    Returns (n, y, x, x_end)."""
    n = 0
    while n < BATCH:
        if x > x_end:                    # row y is packed: the next row's span
            y += 1
            if y > y_hi:
                break
            x, x_end = covered_span(e0, e1, e2, y, x_lo, x_hi)
            continue
        m = min(x_end - x + 1, BATCH - n)
        fy = np.float32(y)
        for i in range(m):
            frag_x[n + i], frag_y[n + i] = x + i, y
            frag_xy[0, n + i], frag_xy[1, n + i] = np.float32(x + i), fy
        n += m
        x += m
    return n, y, x, x_end


# --- the steps of a batch --------------------------------------------------------------------

@njit(cache=True, error_model="numpy", forceinline=True)
def interpolate_batch(pl, interp, n, frag_xy, z_row, oow_row, w_row, in_row):
    """z_w (eq. 14.10), 1/w_c and every fragment input at the pixels frag_xy (x row, y row):
    noperspective and z from their planes, smooth ones as plane(a/w) * (1 / plane(1/w))
    (eq. 14.9), flat constant. Simple loops that LLVM vectorizes."""
    for i in range(n):
        fx, fy = frag_xy[0, i], frag_xy[1, i]
        z_row[i] = evaluate(pl[0, 0], pl[0, 1], pl[0, 2], fx, fy)
        oow = evaluate(pl[1, 0], pl[1, 1], pl[1, 2], fx, fy)
        oow_row[i] = oow
        w_row[i] = F1 / oow
    for c in range(in_row.shape[0]):
        q = interp[c]
        p0, p1, p2 = pl[2 + c, 0], pl[2 + c, 1], pl[2 + c, 2]
        if q == FLAT:
            for i in range(n):
                in_row[c, i] = p0
        elif q == SMOOTH:
            for i in range(n):
                in_row[c, i] = evaluate(p0, p1, p2, frag_xy[0, i], frag_xy[1, i]) * w_row[i]
        else:
            for i in range(n):
                in_row[c, i] = evaluate(p0, p1, p2, frag_xy[0, i], frag_xy[1, i])


@njit(cache=True, error_model="numpy", forceinline=True)
def depth_test_batch(depth_format, depth_func, depth24, depthf, n, frag_x, frag_y, z_row, z24_row, zf_row,
                     keep_row):
    """§17.3.6: keep_row[i] = KEPT where the fragment's depth passes against the stored one, else
    DEPTH_FAILED. The depth is converted once, as stored (DEPTH24: RNE(clamp(z) * (2^24 - 1))
    into z24_row; DEPTH32F: clamp(z) into zf_row), and depth_write_batch writes that value.
    Without a depth test every fragment is kept."""
    for i in range(n):
        keep_row[i] = KEPT
        if depth_format == C.DEPTH_COMPONENT24:
            z24_row[i] = depth_to_unorm24(clamp01(z_row[i]))
            if not depth_passes(depth_func, z24_row[i], depth24[frag_y[i], frag_x[i]]):
                keep_row[i] = DEPTH_FAILED
        elif depth_format == C.DEPTH_COMPONENT32F:
            zf_row[i] = clamp01(z_row[i])
            if not depth_passes(depth_func, zf_row[i], depthf[frag_y[i], frag_x[i]]):
                keep_row[i] = DEPTH_FAILED


@njit(cache=True, error_model="numpy", forceinline=True)
def depth_write_batch(depth_format, depth_mask, depth24, depthf, n, frag_x, frag_y, z24_row, zf_row, keep_row):
    """§17.3.6: the kept fragments' depths (as depth_test_batch converted them) go to the buffer
    when depth writes are on (and the test is on: DEPTH_FORMAT is 0 without a test)."""
    if not depth_mask:
        return
    for i in range(n):
        if keep_row[i] == KEPT:
            if depth_format == C.DEPTH_COMPONENT24:
                depth24[frag_y[i], frag_x[i]] = z24_row[i]
            elif depth_format == C.DEPTH_COMPONENT32F:
                depthf[frag_y[i], frag_x[i]] = zf_row[i]


@njit(cache=True, error_model="numpy", forceinline=True)
def blend_unorm8_batch(target, equation, src_f, dst_f, n, frag_x, frag_y, src8, keep_row):
    """§17.3.8 in 8-bit integers (fragment_ops.blend_unorm8) for the kept fragments, whose
    outputs src8 holds converted (eq. 2.3)."""
    nc = target.shape[2]
    for j in range(n):
        if keep_row[j] == KEPT:
            x, y = frag_x[j], frag_y[j]
            s_a = np.int64(src8[3, j])
            d_a = np.int64(target[y, x, 3]) if nc == 4 else np.int64(255)
            for c in range(nc):
                target[y, x, c] = blend_unorm8(equation, src_f, dst_f, np.int64(src8[c, j]), s_a,
                                               np.int64(target[y, x, c]), d_a)


@njit(cache=True, error_model="numpy", forceinline=True)
def write_unorm8_batch(target, o, blending, ops, n, frag_x, frag_y, out_row, src8, keep_row):
    """A UNORM8 target: eq. 2.3's conversion of output o (all four components, every fragment
    of the batch, into src8: a loop that LLVM vectorizes), then the kept fragments' bytes, or
    §17.3.8 blending in 8-bit integers (fragment_ops.blend_unorm8) when blending is on for it."""
    for c in range(4):
        for j in range(n):
            src8[c, j] = float_to_unorm8(out_row[o, c, j])
    nc = target.shape[2]
    if not blending:
        for j in range(n):
            if keep_row[j] == KEPT:
                for c in range(nc):
                    target[frag_y[j], frag_x[j], c] = src8[c, j]
    elif (nc == 4 and ops.blend_equation == C.FUNC_ADD and ops.blend_src == C.SRC_ALPHA
          and ops.blend_dst == C.ONE_MINUS_SRC_ALPHA):
        # the scene's blend, four channels at once (engine/swar8.py): the same integers
        for j in range(n):
            if keep_row[j] == KEPT:
                blend_over8(target, frag_y[j], frag_x[j], src8[0, j], src8[1, j], src8[2, j], src8[3, j])
    elif ops.blend_equation == C.FUNC_ADD and ops.blend_src == C.SRC_ALPHA and ops.blend_dst == C.ONE_MINUS_SRC_ALPHA:
        # the scene's blend function (and GL's usual one) passed as constants: LLVM folds table
        # 17.2's choice of factors out of the loop. The same function on the same integers.
        blend_unorm8_batch(target, C.FUNC_ADD, C.SRC_ALPHA, C.ONE_MINUS_SRC_ALPHA, n, frag_x, frag_y, src8, keep_row)
    else:
        blend_unorm8_batch(target, ops.blend_equation, ops.blend_src, ops.blend_dst, n, frag_x, frag_y, src8, keep_row)


@njit(cache=True, error_model="numpy", forceinline=True)
def write_srgb8_batch(target, o, blending, ops, n, frag_x, frag_y, out_row, keep_row):
    """An SRGB8_ALPHA8 target with FRAMEBUFFER_SRGB enabled (§17.3.9): output o's R, G, B encoded
    by fragment_ops.linear_to_srgb8, alpha by eq. 2.3. Blending (§17.3.8) is done in float32 on
    linear values, as llvmpipe does: the source clamped to [0, 1] (a fixed-point buffer), the
    destination decoded (R, G, B by formats.SRGB8_TO_LINEAR, alpha k * (1/255)), table 17.1, then
    encoded as above."""
    for j in range(n):
        if keep_row[j] != KEPT:
            continue
        x, y = frag_x[j], frag_y[j]
        if not blending:
            for c in range(3):
                target[y, x, c] = linear_to_srgb8(out_row[o, c, j])
            target[y, x, 3] = float_to_unorm8(out_row[o, 3, j])
            continue
        s_a = clamp01(out_row[o, 3, j])
        d_a = np.float32(target[y, x, 3]) * INV255
        for c in range(3):
            d_c = SRGB8_TO_LINEAR[target[y, x, c]]
            target[y, x, c] = linear_to_srgb8(blend(ops.blend_equation, ops.blend_src, ops.blend_dst,
                                                    clamp01(out_row[o, c, j]), s_a, d_c, d_a))
        target[y, x, 3] = float_to_unorm8(blend(ops.blend_equation, ops.blend_src, ops.blend_dst, s_a, s_a, d_a, d_a))


@njit(cache=True, error_model="numpy", forceinline=True)
def write_float_batch(target, o, blending, ops, n, frag_x, frag_y, out_row, keep_row):
    """A float target: the output unclamped, or §17.3.8 blending in float32."""
    nc = target.shape[2]
    if not blending:
        for j in range(n):
            if keep_row[j] == KEPT:
                for c in range(nc):
                    target[frag_y[j], frag_x[j], c] = out_row[o, c, j]
        return
    for j in range(n):
        if keep_row[j] == KEPT:
            x, y = frag_x[j], frag_y[j]
            s_a = out_row[o, 3, j]
            d_a = target[y, x, 3] if nc == 4 else F1
            for c in range(nc):
                target[y, x, c] = blend(ops.blend_equation, ops.blend_src, ops.blend_dst, out_row[o, c, j], s_a,
                                        target[y, x, c], d_a)


@njit(cache=True, error_model="numpy")
def trace_record(trace, t, z, result, r, g, b, a, where):
    """Append one fragment to the trace buffer: [x, y, count, records...], each record
    (triangle, z_w, result, r, g, b, a, where): where is 0 for the one-pixel trace, the
    pixel x + TRACE_ROW * y for the every-fragment trace (TRACE_ALL), which counts the
    fragments that did not fit too (the caller draws again with room for them)."""
    n = int(trace[2])
    at = 3 + TRACE_RECORD * n
    if at + TRACE_RECORD <= trace.shape[0]:
        trace[at], trace[at + 1], trace[at + 2] = t, z, result
        trace[at + 3], trace[at + 4], trace[at + 5], trace[at + 6] = r, g, b, a
        trace[at + 7] = where
        trace[2] = n + 1
    elif trace[1] == TRACE_ALL:
        trace[2] = n + 1


@njit(cache=True, error_model="numpy", forceinline=True)
def trace_batch(trace, t, n, frag_x, frag_y, z_row, out_row, keep_row):
    """The pixel trace (docs/semantics.md): the traced pixel's fragment of this batch, if any;
    with trace[1] == TRACE_ALL every fragment of the batch (the caller runs the tiles on one
    thread then, so that the records of a pixel are in the order it was written)."""
    tx, ty = np.int64(trace[0]), np.int64(trace[1])
    if ty < 0 and ty != TRACE_ALL:
        return
    for i in range(n):
        if ty != TRACE_ALL and (frag_x[i] != tx or frag_y[i] != ty):
            continue
        where = np.float64(frag_x[i] + TRACE_ROW * frag_y[i]) if ty == TRACE_ALL else 0.0
        if keep_row[i] == KEPT:
            trace_record(trace, t, z_row[i], TRACE_WRITTEN, out_row[0, 0, i], out_row[0, 1, i], out_row[0, 2, i],
                         out_row[0, 3, i], where)
        else:
            result = TRACE_DEPTH_FAIL if keep_row[i] == DEPTH_FAILED else TRACE_DISCARDED
            trace_record(trace, t, z_row[i], result, F0, F0, F0, F0, where)
        if ty != TRACE_ALL:
            return


@njit(cache=True, error_model="numpy", forceinline=True)
def any_kept(keep_row, lo, hi):
    """Whether a fragment of keep_row[lo:hi] is still KEPT (passed the depth test)."""
    for i in range(lo, hi):
        if keep_row[i] == KEPT:
            return True
    return False


# --- the kernel ------------------------------------------------------------------------------

# Takes the user's fragment shader; draw.py runs it through specialize.bind (disk-cached, with
# the program's TileVariant) on several threads at once (engine/threads.parallel_items), each
# taking the next of the n_tiles non-empty tiles from counters[0] until none is left, and
# counting the tiles it finished in counters[1]; returns the tiles finished by all threads.
@njit(nogil=True, error_model="numpy")
def shade_tiles(fs, counters, n_tiles, bins, tris, interp, uniforms, textures, n_outputs, ops, targets, trace):
    n_in = tris.planes.shape[1] - 2
    # The caller's arrays, alive for the whole call, as borrowed views (engine/borrow.py): taking
    # a triangle's rows or an attachment costs no atomic reference counting.
    tile_ids, offsets, tile_tris = borrowed(bins.tile_ids), borrowed(bins.offsets), borrowed(bins.tris)
    edges, bias, bbox = borrowed(tris.edges), borrowed(tris.bias), borrowed(tris.bbox)
    planes, front, uniforms = borrowed(tris.planes), borrowed(tris.front), borrowed(uniforms)
    colors8, colorsf = borrowed(targets.colors8), borrowed(targets.colorsf)
    outputs8, blend_on8, srgb8 = borrowed(targets.outputs8), borrowed(targets.blend8), borrowed(targets.srgb8)
    outputsf, blendf = borrowed(targets.outputsf), borrowed(targets.blendf)
    depth24, depthf = borrowed(targets.depth24), borrowed(targets.depthf)
    interp, trace = borrowed(interp), borrowed(trace)
    # Scratch reused for every batch and fragment, borrowed as well: the steps below are inlined,
    # and an array handed to one that numba reference-counts would cost atomic operations per
    # batch. The owners (*_mem) live to the keep_alive at the end.
    frag_coord_mem = np.empty(4, np.float32)
    inputs_mem = np.empty(n_in, np.float32)
    out_mem = np.empty((n_outputs, 4), np.float32)
    frag_x_mem = np.empty(BATCH, np.int64)                       # the batch's pixels
    frag_y_mem = np.empty(BATCH, np.int64)
    # the same as float32, converted once per fragment rather than once per input (one set of
    # workers: the static pass about 3% faster than converting in each interpolation loop)
    frag_xy_mem = np.empty((2, BATCH), np.float32)
    rows_mem = np.empty((4, BATCH + WIDTH), np.float32)         # z_w, 1/w_c, w_c, and DEPTH32F as stored
    z24_mem = np.empty(BATCH + WIDTH, np.uint32)                # DEPTH24 as stored
    in_mem = np.empty((n_in, BATCH + WIDTH), np.float32)
    out_row_mem = np.zeros((n_outputs, 4, BATCH + WIDTH), np.float32)
    keep_mem = np.zeros(BATCH + WIDTH, np.uint8)
    src8_mem = np.empty((4, BATCH + WIDTH), np.uint8)          # an output as UNORM8 (eq. 2.3)
    fc_mem = np.empty((4, BATCH + WIDTH), np.float32)           # gl_FragCoord of the batch, for lanes
    frag_coord, inputs, out = borrowed(frag_coord_mem), borrowed(inputs_mem), borrowed(out_mem)
    frag_x, frag_y, frag_xy = borrowed(frag_x_mem), borrowed(frag_y_mem), borrowed(frag_xy_mem)
    rows, z24_row, in_row = borrowed(rows_mem), borrowed(z24_mem), borrowed(in_mem)
    out_row, keep_row, fc_row = borrowed(out_row_mem), borrowed(keep_mem), borrowed(fc_mem)
    src8 = borrowed(src8_mem)
    z_row, oow_row, w_row, zf_row = rows[0], rows[1], rows[2], rows[3]
    while True:
        k = fetch_add(counters, 0, 1)
        if k >= n_tiles:
            break
        ti = tile_ids[k]
        tx0, ty0 = (ti % bins.tiles_x) * TILE, (ti // bins.tiles_x) * TILE
        for j in range(offsets[ti], offsets[ti + 1]):
            t = tile_tris[j]
            x_lo, y_lo = max(bbox[t, 0], tx0), max(bbox[t, 1], ty0)
            x_hi, y_hi = min(bbox[t, 2], tx0 + TILE - 1), min(bbox[t, 3], ty0 + TILE - 1)
            e0 = (edges[t, 0, 0] * 256, edges[t, 0, 1] * 256, edges[t, 0, 2], bias[t, 0])
            e1 = (edges[t, 1, 0] * 256, edges[t, 1, 1] * 256, edges[t, 1, 2], bias[t, 1])
            e2 = (edges[t, 2, 0] * 256, edges[t, 2, 1] * 256, edges[t, 2, 2], bias[t, 2])
            pl, is_front = planes[t], front[t] != 0
            y, x, x_end = y_lo - 1, 0, -1        # before the first row
            while y <= y_hi:
                n, y, x, x_end = pack_fragments(e0, e1, e2, x_lo, x_hi, y_hi, y, x, x_end, frag_x, frag_y,
                                             frag_xy)
                if n == 0:               # the triangle's last rows miss it
                    break
                interpolate_batch(pl, interp, n, frag_xy, z_row, oow_row, w_row, in_row)
                depth_test_batch(DEPTH_FORMAT, ops.depth_func, depth24, depthf, n, frag_x, frag_y, z_row, z24_row,
                                 zf_row, keep_row)
                if LANES:                # eight at a time (engine/lanes.py), the same bits per lane
                    for i in range(n):
                        fc_row[0, i], fc_row[1, i] = frag_xy[0, i] + F05, frag_xy[1, i] + F05
                        fc_row[2, i], fc_row[3, i] = z_row[i], oow_row[i]
                    # the last group's spare lanes compute a copy of the last fragment, dropped
                    for i in range(n, (n + WIDTH - 1) // WIDTH * WIDTH):
                        for c in range(4):
                            fc_row[c, i] = fc_row[c, n - 1]
                        for c in range(n_in):
                            in_row[c, i] = in_row[c, n - 1]
                    for g in range(0, n, WIDTH):
                        if not any_kept(keep_row, g, min(g + WIDTH, n)):
                            continue     # all failed the depth test: nothing reads their outputs
                        for o in range(n_outputs):
                            for c in range(4):
                                for i in range(g, g + WIDTH):
                                    out_row[o, c, i] = F0
                        kept = fs(lanes_rows(fc_row, g), lanes_rows(in_row, g), is_front, uniforms, textures,
                                  lanes_out(out_row, g))     # a bool, or a mask8: discard per lane
                        for i in range(WIDTH):   # spare lanes too: their flags are never read
                            fate = keep_row[g + i]
                            keep_row[g + i] = DISCARDED if fate == KEPT and not lane_true(kept, i) else fate
                else:                    # one fragment at a time
                    for i in range(n):
                        if keep_row[i] != KEPT:
                            continue
                        frag_coord[0], frag_coord[1] = frag_xy[0, i] + F05, frag_xy[1, i] + F05
                        frag_coord[2], frag_coord[3] = z_row[i], oow_row[i]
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
                            keep_row[i] = DISCARDED
                depth_write_batch(DEPTH_FORMAT, ops.depth_mask, depth24, depthf, n, frag_x, frag_y, z24_row, zf_row,
                                  keep_row)
                trace_batch(trace, t, n, frag_x, frag_y, z_row, out_row, keep_row)
                for a in range(len(outputs8)):            # colour writes (§17.4.1 draw buffers)
                    if SRGB_WRITES and outputs8[a] < n_outputs and srgb8[a] != 0:
                        write_srgb8_batch(colors8[a], outputs8[a], blend_on8[a] != 0, ops, n, frag_x, frag_y, out_row,
                                          keep_row)
                    elif outputs8[a] < n_outputs:
                        write_unorm8_batch(colors8[a], outputs8[a], blend_on8[a] != 0, ops, n, frag_x, frag_y,
                                           out_row, src8, keep_row)
                for a in range(len(outputsf)):
                    if outputsf[a] < n_outputs:
                        write_float_batch(colorsf[a], outputsf[a], blendf[a] != 0, ops, n, frag_x, frag_y, out_row,
                                          keep_row)
        fetch_add(counters, 1, 1)
    keep_alive(frag_coord_mem, inputs_mem, out_mem, frag_x_mem, frag_y_mem, frag_xy_mem, rows_mem, z24_mem, in_mem,
               out_row_mem, keep_mem, fc_mem, src8_mem)
    return fetch_add(counters, 1, 0)
