"""Clipping, perspective divide and viewport transform (GL 4.3 §13.5, §13.6, §13.6.1).

Triangles wholly inside the clip volume -w_c <= x_c, y_c, z_c <= w_c pass
unchanged; triangles wholly outside one plane are dropped (clip codes, as
llvmpipe's draw module does); the rest are clipped against all six planes with
Sutherland-Hodgman in homogeneous clip space and re-triangulated as a fan from
the polygon's first vertex. There is no guard band and no division by w <= 0.

Implementation-defined choices (docs/semantics.md):
- clipping arithmetic is float32; an edge is always interpolated from its inside
  vertex towards its outside one (t = d_in / (d_in - d_out)), so two triangles
  sharing an edge get bit-identical new vertices;
- new vertices interpolate every output linearly in clip space (perspective-correct
  for smooth outputs; noperspective outputs get the same clip-space t, which the
  spec allows for polygons: any convex combination, §14.6.1);
- flat outputs are copied from the provoking vertex into every vertex first, so
  every fan triangle keeps the provoking vertex's flat values;
- triangles with a non-finite position, or clipped polygons with a vertex at
  w_c <= 0 (possible only for the degenerate point x = y = z = w = 0), are dropped;
- viewport: x_d = x_c * (1 / w_c) (the reciprocal, as llvmpipe), then
  x_w = (p_x / 2) x_d + o_x etc., all float32 without fused multiply-add.
"""

import numpy as np
from numba import njit

F0 = np.float32(0.0)
F1 = np.float32(1.0)
FLAT = 1
MAX_POLY = 12          # a triangle clipped by 6 planes has at most 9 vertices


@njit(cache=True)
def plane_distance(v, plane):
    """Signed distance of clip-space vertex v to clip plane `plane` (>= 0 is inside)."""
    w = v[3]
    if plane == 0:
        return w + v[0]
    if plane == 1:
        return w - v[0]
    if plane == 2:
        return w + v[1]
    if plane == 3:
        return w - v[1]
    if plane == 4:
        return w + v[2]
    return w - v[2]


@njit(cache=True)
def clip_code(v):
    """Bit p set when v is outside plane p; NaN distances count as outside."""
    code = 0
    for p in range(6):
        if not (plane_distance(v, p) >= F0):
            code |= 1 << p
    return code


@njit(cache=True)
def _clip_polygon(poly, n, tmp, plane):
    """One Sutherland-Hodgman pass: clip poly[:n] against `plane` into tmp; returns the count."""
    m = 0
    stride = poly.shape[1]
    for i in range(n):
        a = poly[i]
        b = poly[(i + 1) % n]
        da = plane_distance(a, plane)
        db = plane_distance(b, plane)
        a_in = da >= F0
        b_in = db >= F0
        if a_in:
            tmp[m, :] = a
            m += 1
        if a_in != b_in:
            # Interpolate from the inside vertex so shared edges clip identically.
            if a_in:
                t = da / (da - db)
                for k in range(stride):
                    tmp[m, k] = a[k] + t * (b[k] - a[k])
            else:
                t = db / (db - da)
                for k in range(stride):
                    tmp[m, k] = b[k] + t * (a[k] - b[k])
            m += 1
    return m


@njit(cache=True)
def _emit(poly, i0, i1, i2, vp, out_pos, out_var, k):
    """Perspective divide and viewport transform of three polygon vertices into slot k."""
    nv = out_var.shape[2]
    for j in range(3):
        v = poly[(i0, i1, i2)[j]]
        oow = F1 / v[3]
        out_pos[k, j, 0] = (v[0] * oow) * vp[0] + vp[1]
        out_pos[k, j, 1] = (v[1] * oow) * vp[2] + vp[3]
        out_pos[k, j, 2] = (v[2] * oow) * vp[4] + vp[5]
        out_pos[k, j, 3] = oow
        for c in range(nv):
            out_var[k, j, c] = v[4 + c]


@njit(cache=True)
def clip_and_project(verts, tris, provoking, interp, vp):
    """Clip every triangle and map the survivors to window coordinates.

    verts: float32 (N, 4 + nv) clip-space vertices; tris: int64 (T, 3);
    provoking: int64 (T,) vertex rows; interp: int32 (nv,) qualifiers;
    vp: float32[6] = (p_x/2, o_x, p_y/2, o_y, (f-n)/2, (n+f)/2).
    Returns (pos float32 (K, 3, 4) = x_w, y_w, z_w, 1/w_c; var float32 (K, 3, nv);
    src int64 (K,) = the input triangle each output comes from), in input order.
    """
    n_verts = verts.shape[0]
    stride = verts.shape[1]
    nv = stride - 4
    codes = np.empty(n_verts, np.int64)
    for i in range(n_verts):
        codes[i] = clip_code(verts[i])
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
    poly = np.empty((MAX_POLY, stride), np.float32)
    tmp = np.empty((MAX_POLY, stride), np.float32)
    k = 0
    for t in range(n_tris):
        c0, c1, c2 = codes[tris[t, 0]], codes[tris[t, 1]], codes[tris[t, 2]]
        if (c0 & c1 & c2) != 0:
            continue                      # trivially outside one plane
        for j in range(3):
            poly[j, :] = verts[tris[t, j]]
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
        if (c0 | c1 | c2) == 0:
            _emit(poly, 0, 1, 2, vp, out_pos, out_var, k)
            src[k] = t
            k += 1
            continue
        n = 3
        for plane in range(6):
            if ((c0 | c1 | c2) >> plane) & 1:
                n = _clip_polygon(poly, n, tmp, plane)
                poly[:n, :] = tmp[:n, :]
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
        for j in range(1, n - 1):
            _emit(poly, 0, j, j + 1, vp, out_pos, out_var, k)
            src[k] = t
            k += 1
    return out_pos[:k], out_var[:k], src[:k]
