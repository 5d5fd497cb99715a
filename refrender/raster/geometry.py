"""Geometry stage: `layout(points) in; layout(triangle_strip, max_vertices = N) out;`
(GL 4.3 §11.3, §11.3.4.2 EmitVertex / EndPrimitive; §10.1.6 strip order).

The shader runs once per input point (instance-major, in submission order) and
fills out[k] per EmitVertex, setting ends[k] for an EndPrimitive after vertex k.
Each output strip (a run of vertices closed by EndPrimitive or by the end of the
invocation) becomes triangles in the spec's A/B order: triangle j of a strip is
(j, j+1, j+2) for even j and (j+1, j, j+2) for odd j, provoking vertex j+2 (last
convention) or j (first; then odd triangles are listed (j, j+2, j+1), as in
assembly.py). Strips with fewer than 3 vertices produce nothing.
"""

import numpy as np
from numba import njit

from refrender.errors import UserError
from refrender.raster.engine.borrow import borrowed
from refrender.raster.engine.specialize import bind
from refrender.raster.engine.threads import parallel_chunks


# Takes the user's shader: run through specialize.bind (disk-cached) on chunks [lo, hi)
# of the points; invocations are independent, so any split gives the same bytes.
@njit(nogil=True, error_model="numpy")
def run_geometry_points(gs, lo, hi, points, uniforms, textures, out, ends, counts):
    # borrowed views (borrow.py): the caller's arrays, alive for the whole call
    points, uniforms, out, ends = borrowed(points), borrowed(uniforms), borrowed(out), borrowed(ends)
    for i in range(lo, hi):
        counts[i] = gs(points[i], uniforms, textures, out[i], ends[i])


@njit(cache=True, error_model="numpy")
def decompose_strips(counts, ends, max_vertices, last_convention):
    """Triangles of every invocation's strips, as rows of out reshaped to
    (n_points * max_vertices, stride). Returns (tris (T, 3), provoking (T,),
    point (T,)) int64, where point is the invocation that emitted the triangle."""
    total = 0
    for i in range(counts.shape[0]):
        total += max(counts[i] - 2, 0)
    tris = np.empty((total, 3), np.int64)
    provoking = np.empty(total, np.int64)
    point = np.empty(total, np.int64)
    m = 0
    for i in range(counts.shape[0]):
        base = i * max_vertices
        start = 0
        for k in range(counts[i]):
            if ends[i, k] or k == counts[i] - 1:
                for j in range(k - start - 1):        # strip start..k has k-start+1 vertices
                    a = base + start + j
                    odd = j % 2
                    if last_convention:     # (a, a+1, a+2) / (a+1, a, a+2)
                        tris[m, 0], tris[m, 1], tris[m, 2] = a + odd, a + 1 - odd, a + 2
                    else:                   # (a, a+1, a+2) / (a, a+2, a+1), see assembly.py
                        tris[m, 0], tris[m, 1], tris[m, 2] = a, a + 1 + odd, a + 2 - odd
                    provoking[m] = a + 2 if last_convention else a
                    point[m] = i
                    m += 1
                start = k + 1
    return tris[:m], provoking[:m], point[:m]


def run_geometry(prog, points, uniforms, textures, last_convention):
    """Run prog.geometry over the shaded points (P, 4 + n_vs_out).

    Returns (verts float32 (P * max_vertices, 4 + n_gs_out), tris, provoking, point).
    """
    n_points = points.shape[0]
    max_v = prog.gs_max_vertices
    stride = 4 + prog.n_gs_out
    out = np.zeros((n_points, max_v, stride), np.float32)
    ends = np.zeros((n_points, max_v), np.bool_)
    counts = np.zeros(n_points, np.int64)
    if n_points:
        run = bind(run_geometry_points, prog.geometry)
        parallel_chunks(run, n_points, points, uniforms, textures, out, ends, counts, min_chunk=256)
    if counts.size and (counts.min() < 0 or counts.max() > max_v):
        raise UserError(f"raster geometry shader: returned {int(counts.max())} vertices; "
                        f"max_vertices is {max_v}")
    tris, provoking, point = decompose_strips(counts, ends, max_v, last_convention)
    return out.reshape(n_points * max_v, stride), tris, provoking, point
