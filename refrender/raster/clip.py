"""Clipping, perspective divide and viewport transform (GL 4.3 §13.5, §13.6, §13.6.1).

Triangles wholly inside the clip volume -w_c <= x_c, y_c, z_c <= w_c pass
unchanged; triangles wholly outside one plane are dropped (clip codes, as
llvmpipe's draw module does); the rest are clipped against all six planes with
Sutherland-Hodgman in homogeneous clip space and re-triangulated as a fan from
the polygon's first vertex. There is no guard band and no division by w <= 0.

Implementation-defined choices (docs/semantics.md):
- clipping arithmetic is float32, in llvmpipe's form (draw_pipe_clip.c do_clip_tri):
  a new vertex is A + t (B - A) with A the endpoint nearer the plane and
  t = d_A / (d_A - d_B); the choice depends only on the two distances, so two
  triangles sharing an edge get bit-identical new vertices;
- new vertices interpolate positions and smooth/flat outputs with that clip-space
  t (perspective-correct); noperspective outputs use the t that is linear in
  screen space, computed from x_d (or y_d) of the three points, as llvmpipe does;
- flat outputs are copied from the provoking vertex into every vertex first, so
  every fan triangle keeps the provoking vertex's flat values;
- triangles with a non-finite position, or clipped polygons with a vertex at
  w_c <= 0 (possible only for the degenerate point x = y = z = w = 0), are dropped;
- viewport: x_d = x_c * (1 / w_c) (the reciprocal, as llvmpipe), then
  x_w = (p_x / 2) x_d + o_x etc. in float32, fused (one rounding, llvmpipe's fmuladd;
  interpolate.fma32) for a vertex shader's own vertices, including the original
  corners of a clipped polygon, and unfused (multiply, round, add) for vertices the
  clipper makes and for every geometry-shader vertex, as llvmpipe (see _emit).
"""

import numpy as np
from numba import njit

from refrender.raster.engine.borrow import borrowed, keep_alive
from refrender.raster.interpolate import fma32

F0 = np.float32(0.0)
F1 = np.float32(1.0)
# Polygon vertex index 0 for _emit as int64, not an int literal: numba compiles a function once
# per distinct literal argument.
V0 = np.int64(0)
FLAT = 1
NOPERSPECTIVE = 2
MAX_POLY = 12          # a triangle clipped by 6 planes has at most 9 vertices


@njit(cache=True, error_model="numpy")
def plane_distance(v, plane):
    """Signed distance of clip-space vertex v to clip plane `plane` (>= 0 is inside)."""
    # llvmpipe's plane order (draw_context.c): right, left, top, bottom, near, far
    w = v[3]
    if plane == 0:
        return w - v[0]
    if plane == 1:
        return w + v[0]
    if plane == 2:
        return w - v[1]
    if plane == 3:
        return w + v[1]
    if plane == 4:
        return w + v[2]
    return w - v[2]


@njit(cache=True, error_model="numpy")
def clip_code(v):
    """Bit p set when v is outside plane p; NaN distances count as outside."""
    code = 0
    for p in range(6):
        if not (plane_distance(v, p) >= F0):
            code |= 1 << p
    return code


@njit(cache=True, error_model="numpy")
def _new_vertex(dst, out_v, in_v, t, interp):
    """dst = out + t (in - out) (llvmpipe's interp()), and for noperspective outputs
    the t that is linear in screen space (from x_d, or y_d when the x_d are equal)."""
    for k in range(dst.shape[0]):
        dst[k] = out_v[k] + t * (in_v[k] - out_v[k])
    t_screen = t
    for k in range(2):
        if in_v[k] != out_v[k]:
            in_c = in_v[k] / in_v[3]
            out_c = out_v[k] / out_v[3]
            dst_c = dst[k] / dst[3]
            t_screen = (dst_c - out_c) / (in_c - out_c)
            break
    for c in range(interp.shape[0]):
        if interp[c] == NOPERSPECTIVE:
            dst[4 + c] = out_v[4 + c] + t_screen * (in_v[4 + c] - out_v[4 + c])



@njit(cache=True, error_model="numpy")
def _copy(dst, src):
    """dst[:] = src as a loop: a slice assignment makes numba compile its broadcast checks and
    their error messages (tens of seconds of a cold start for four copies)."""
    for k in range(dst.shape[0]):
        dst[k] = src[k]

@njit(cache=True, error_model="numpy")
def _clip_polygon(poly, origin, n, tmp, tmp_origin, plane, interp):
    """One Sutherland-Hodgman pass: clip poly[:n] against `plane` into tmp; returns the count.

    origin[i] is the input-triangle corner (0, 1, 2) that polygon vertex i is, or -1 for a
    vertex the clipper made; tmp_origin receives the same for tmp (provenance, not values:
    a vertex lying exactly on a plane is kept as it was, whatever its coordinates)."""
    m = 0
    for i in range(n):
        a = poly[i]
        b = poly[(i + 1) % n]
        da = plane_distance(a, plane)
        db = plane_distance(b, plane)
        a_in = da >= F0
        b_in = db >= F0
        if a_in:
            _copy(tmp[m], a)
            tmp_origin[m] = origin[i]
            m += 1
        if a_in != b_in:
            # llvmpipe's do_clip_tri: start from the vertex nearer the plane; the
            # choice depends only on the two distances, so shared edges clip identically
            denom = db - da
            if not b_in:                        # going out
                if -db < da:
                    _new_vertex(tmp[m], b, a, db / denom, interp)
                else:
                    _new_vertex(tmp[m], a, b, -da / denom, interp)
            else:                               # coming back in
                if -da < db:
                    _new_vertex(tmp[m], a, b, -da / denom, interp)
                else:
                    _new_vertex(tmp[m], b, a, db / denom, interp)
            tmp_origin[m] = -1
            m += 1
    return m


@njit(cache=True, error_model="numpy")
def window_position(v, vp, fused, dst):
    """§13.6, §13.6.1: dst = (x_w, y_w, z_w, 1/w_c) of clip-space vertex v, x_d = x_c * (1 / w_c),
    then x_w = (p_x / 2) x_d + o_x fused (one rounding, llvmpipe's fmuladd) or not (see _emit)."""
    oow = F1 / v[3]
    for c in range(3):
        if fused:
            dst[c] = fma32(v[c] * oow, vp[2 * c], vp[2 * c + 1])
        else:
            dst[c] = v[c] * oow * vp[2 * c] + vp[2 * c + 1]
    dst[3] = oow


@njit(cache=True, error_model="numpy")
def _emit(poly, origin, i0, i1, i2, vp, out_pos, out_var, k, fused_originals):
    """Perspective divide and viewport transform of three polygon vertices into slot k.

    llvmpipe transforms a vertex where it is made (docs/semantics.md, Viewport): the
    vertex shader's outputs in the JIT vertex pipeline with fmuladd (draw_llvm.c
    generate_viewport), a geometry shader's outputs in C with a separate multiply and add
    (draw_cliptest_tmp.h), the clipper's new vertices in C likewise (draw_pipe_clip.c
    interp()). A clipped polygon keeps its original corners' window positions. So a
    vertex is fused when fused_originals (no geometry shader) and origin >= 0."""
    nv = out_var.shape[2]
    for j in range(3):
        i = (i0, i1, i2)[j]
        v = poly[i]
        window_position(v, vp, fused_originals and origin[i] >= 0, out_pos[k, j])
        for c in range(nv):
            out_var[k, j, c] = v[4 + c]


@njit(cache=True, error_model="numpy", forceinline=True)
def _inside_finite(verts, tris, t):
    """Whether triangle t's three positions are finite (an infinite w_c can have clip code 0)."""
    for j in range(3):
        v = verts[tris[t, j]]
        for c in range(4):
            if not np.isfinite(v[c]):
                return False
    return True


@njit(cache=True, error_model="numpy", forceinline=True)
def _emit_inside(verts, tris, t, pv, interp, vp, fused, wpos, made, out_pos, out_var, k):
    """A triangle wholly inside the volume into slot k: what the general path's copy, flat
    copy and _emit(poly, origin, 0, 1, 2) give, without the copies (every corner an original,
    so fused as the vertex shader's own vertices are; flat outputs the provoking vertex's)."""
    nv = out_var.shape[2]
    for j in range(3):
        i = tris[t, j]
        if made[i] == 0:
            window_position(verts[i], vp, fused, wpos[i])
            made[i] = 1
        for c in range(4):
            out_pos[k, j, c] = wpos[i, c]
        for c in range(nv):
            out_var[k, j, c] = verts[pv if interp[c] == FLAT else i, 4 + c]


@njit(cache=True, error_model="numpy")
def clip_and_project(verts, tris, provoking, interp, vp, last_convention, from_vertex_shader):
    """Clip every triangle and map the survivors to window coordinates.

    verts: float32 (N, 4 + nv) clip-space vertices; tris: int64 (T, 3);
    provoking: int64 (T,) vertex rows; interp: int32 (nv,) qualifiers;
    vp: float32[6] = (p_x/2, o_x, p_y/2, o_y, (f-n)/2, (n+f)/2);
    from_vertex_shader: True when verts are vertex-shader outputs (their viewport
    transform is fused), False for geometry-shader outputs (never fused; see _emit).
    Returns (pos float32 (K, 3, 4) = x_w, y_w, z_w, 1/w_c; var float32 (K, 3, nv);
    src int64 (K,) = the input triangle each output comes from), in input order.
    """
    n_verts = verts.shape[0]
    stride = verts.shape[1]
    nv = stride - 4
    # Inside the loops every array is a borrowed view (borrow.py): the rows and slices taken
    # per triangle then cost no atomic reference counting. The owners outlive the loops.
    verts = borrowed(verts)
    # clip codes of the vertices the triangles use (a draw's selected primitives may use few)
    codes = np.full(n_verts, -1, np.int64)
    for t in range(tris.shape[0]):
        for j in range(3):
            i = tris[t, j]
            if codes[i] < 0:
                codes[i] = clip_code(verts[i])
    # Window positions of the vertices inside the volume, each made once when a triangle wholly
    # inside first uses it (the same function of the same vertex: the same bits whichever
    # triangle asks), not once per triangle corner: vertices are shared by about six triangles.
    wpos_mem = np.empty((n_verts, 4), np.float32)
    made_mem = np.zeros(n_verts, np.uint8)
    wpos, made = borrowed(wpos_mem), borrowed(made_mem)
    n_tris = tris.shape[0]
    capacity = 0
    for t in range(n_tris):
        c0, c1, c2 = codes[tris[t, 0]], codes[tris[t, 1]], codes[tris[t, 2]]
        if (c0 | c1 | c2) == 0:
            capacity += 1
        elif (c0 & c1 & c2) == 0:
            capacity += MAX_POLY - 2
    out_pos = np.empty((capacity, 3, 4), np.float32)
    out_var = np.empty((capacity, 3, nv), np.float32)
    src = np.empty(capacity, np.int64)
    poly_mem = np.empty((MAX_POLY, stride), np.float32)
    tmp_mem = np.empty((MAX_POLY, stride), np.float32)
    origin_mem = np.empty(MAX_POLY, np.int64)
    tmp_origin_mem = np.empty(MAX_POLY, np.int64)
    poly, tmp = borrowed(poly_mem), borrowed(tmp_mem)
    origin, tmp_origin = borrowed(origin_mem), borrowed(tmp_origin_mem)
    pos_out, var_out = borrowed(out_pos), borrowed(out_var)
    k = 0
    for t in range(n_tris):
        c0, c1, c2 = codes[tris[t, 0]], codes[tris[t, 1]], codes[tris[t, 2]]
        if (c0 & c1 & c2) != 0:
            continue                      # trivially outside one plane
        if (c0 | c1 | c2) == 0 and _inside_finite(verts, tris, t):
            _emit_inside(verts, tris, t, provoking[t], interp, vp, from_vertex_shader, wpos, made, pos_out,
                         var_out, k)
            src[k] = t
            k += 1
            continue
        for j in range(3):
            _copy(poly[j], verts[tris[t, j]])
            origin[j] = j
        pv = verts[provoking[t]]
        for c in range(nv):
            if interp[c] == FLAT:
                for j in range(3):
                    poly[j, 4 + c] = pv[4 + c]
        finite = True
        for j in range(3):
            for c in range(4):
                if not np.isfinite(poly[j, c]):
                    finite = False
        if not finite:
            continue
        n = 3
        for j in range(3):          # llvmpipe drops a triangle with a NaN/Inf distance
            for plane in range(6):
                if not np.isfinite(plane_distance(poly[j], plane)):
                    finite = False
        if not finite:
            continue
        for plane in range(6):
            if ((c0 | c1 | c2) >> plane) & 1:
                n = _clip_polygon(poly, origin, n, tmp, tmp_origin, plane, interp)
                for j in range(n):
                    _copy(poly[j], tmp[j])
                    origin[j] = tmp_origin[j]
                if n < 3:
                    break
        if n < 3:
            continue
        positive = True
        for j in range(n):
            if not (poly[j, 3] > F0):
                positive = False
        if not positive:
            continue
        for j in range(2, n):
            # llvmpipe's emit_poly: the polygon's first vertex stays the provoking one
            if last_convention:
                _emit(poly, origin, j - 1, j, V0, vp, pos_out, var_out, k, from_vertex_shader)
            else:
                _emit(poly, origin, V0, j - 1, j, vp, pos_out, var_out, k, from_vertex_shader)
            src[k] = t
            k += 1
    keep_alive(poly_mem, tmp_mem, origin_mem, tmp_origin_mem, wpos_mem, made_mem)
    return out_pos[:k], out_var[:k], src[:k]
