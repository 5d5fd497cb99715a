"""Primitive assembly: independent triangles, strips and fans from a vertex
sequence (GL 4.3 §10.1.5-§10.1.7), with the provoking vertex of table 13.2 (§13.4).

Strip triangle i (0-based) is (i, i+1, i+2) for even i and (i+1, i, i+2) for odd
i, so every triangle keeps the strip's winding; the provoking vertex is i+2
(last-vertex convention) or i (first). Fan triangle i is (0, i+1, i+2), provoking
i+2 or i+1. Independent triangle i is (3i, 3i+1, 3i+2), provoking 3i+2 or 3i.

Points (§10.1.1) are one vertex each: point i is vertex i of the sequence.

Under the first-vertex convention the vertices are listed starting from the
provoking one, as Mesa's draw module does (draw_decompose_tmp.h): odd strip
triangles as (i, i+2, i+1) and fan triangles as (i+1, i+2, 0). The winding is the
same; only which vertex is "v0" for the interpolation set-up changes.
"""

import numpy as np

from refrender.errors import UserError
from refrender.raster import constants as C


def assemble(mode, n, last_convention):
    """Triangles of a primitive of `mode` over a sequence of n vertices.

    Returns (tris int64 (T, 3), provoking int64 (T,)), both positions in the sequence.
    """
    if mode == C.TRIANGLES:
        k = n // 3
        tris = np.arange(3 * k, dtype=np.int64).reshape(k, 3)
        provoking = tris[:, 2] if last_convention else tris[:, 0]
    elif mode == C.TRIANGLE_STRIP:
        k = max(n - 2, 0)
        i = np.arange(k, dtype=np.int64)
        odd = (i & 1).astype(bool)
        if last_convention:
            tris = np.stack([np.where(odd, i + 1, i), np.where(odd, i, i + 1), i + 2], axis=1)
        else:
            tris = np.stack([i, np.where(odd, i + 2, i + 1), np.where(odd, i + 1, i + 2)], axis=1)
        provoking = i + 2 if last_convention else i
    elif mode == C.TRIANGLE_FAN:
        k = max(n - 2, 0)
        i = np.arange(k, dtype=np.int64)
        if last_convention:
            tris = np.stack([np.zeros(k, np.int64), i + 1, i + 2], axis=1)
        else:
            tris = np.stack([i + 1, i + 2, np.zeros(k, np.int64)], axis=1)
        provoking = i + 2 if last_convention else i + 1
    else:
        raise UserError(f"raster draw: primitive mode {mode!r}; expected POINTS, TRIANGLES, "
                        "TRIANGLE_STRIP or TRIANGLE_FAN")
    return tris.reshape(-1, 3), np.ascontiguousarray(provoking)


def assemble_instances(mode, local, n_shaded, instance_count, last_convention):
    """Triangles of every instance, instance-major (§10.5), as rows of the shaded
    vertex array of vertex.shade_vertices.

    local[i] is the shaded row of the i-th vertex of the sequence. Returns
    (tris (T, 3), provoking (T,), prim_id (T,), instance (T,)), all int64.
    """
    if mode == C.TRIANGLES and instance_count == 1:
        # the common case, without the gathers: local is already the triangle list
        k = len(local) // 3
        tris = local[:3 * k].reshape(k, 3)
        provoking = np.ascontiguousarray(tris[:, 2] if last_convention else tris[:, 0])
        return tris, provoking, np.arange(k, dtype=np.int64), np.zeros(k, np.int64)
    seq_tris, seq_prov = assemble(mode, len(local), last_convention)
    n_prim = len(seq_tris)
    base_tris = local[seq_tris]
    base_prov = local[seq_prov]
    offsets = (np.arange(instance_count, dtype=np.int64) * n_shaded)
    tris = (base_tris[None, :, :] + offsets[:, None, None]).reshape(-1, 3)
    provoking = (base_prov[None, :] + offsets[:, None]).reshape(-1)
    prim_id = np.tile(np.arange(n_prim, dtype=np.int64), instance_count)
    instance = np.repeat(np.arange(instance_count, dtype=np.int64), n_prim)
    return tris, provoking, prim_id, instance


def assemble_points(local, n_shaded, instance_count):
    """Points of every instance, instance-major (§10.5), as rows of the shaded vertex array.

    Returns (rows (P,), prim_id (P,), instance (P,)), all int64."""
    n = len(local)
    rows = (np.arange(instance_count, dtype=np.int64)[:, None] * n_shaded + local[None, :]).reshape(-1)
    prim_id = np.tile(np.arange(n, dtype=np.int64), instance_count)
    instance = np.repeat(np.arange(instance_count, dtype=np.int64), n)
    return np.ascontiguousarray(rows), prim_id, instance
