"""Vertex stage: vertex fetch, index fetch and instancing for glDrawArrays /
glDrawElements and their Instanced forms (GL 4.3 §10.3-§10.5, §11.1).

gl_VertexID is the vertex's index (first + i for arrays, the element value for
elements, §11.1.3.9); gl_InstanceID counts instances 0..n-1 and the draw runs
instance-major (§10.5: each instance is a complete draw). Each vertex that the
draw references is shaded once per instance; shaders are pure functions, so
this matches GL's "as if shaded per element" (§11.1 post-transform reuse).
"""

import numpy as np
from numba import njit

from refrender.errors import UserError
from refrender.raster.engine.borrow import borrowed
from refrender.raster.engine.specialize import bind
from refrender.raster.engine.threads import parallel_chunks

VERTICES_PER_CHUNK = 32768   # the least vertices a thread's chunk gets (below: one call)


# Takes the user's shader: run through specialize.bind (disk-cached) on chunks [lo, hi)
# of the rows inst * n + i; vertices are independent, so any split gives the same bytes.
@njit(nogil=True, error_model="numpy")
def shade_vertex_rows(vs, lo, hi, attribs, vertex_ids, uniforms, textures, out):
    n = vertex_ids.shape[0]
    # borrowed views (borrow.py): the caller's arrays, alive for the whole call; no atomic
    # reference counting per vertex for the rows handed to the shader
    attribs, uniforms, out = borrowed(attribs), borrowed(uniforms), borrowed(out)
    for row in range(lo, hi):
        inst, i = row // n, row % n
        vs(attribs, vertex_ids[i], inst, uniforms, textures, out[row])


def shade_vertices(prog, attribs, vertex_ids, instance_count, uniforms, textures):
    """Run prog.vertex for each id in vertex_ids and each instance.

    Returns float32 (instance_count * len(vertex_ids), 4 + n_vs_out): row
    inst * n + i is vertex vertex_ids[i] of instance inst (gl_Position first).
    """
    stride = 4 + prog.n_vs_out
    out = np.zeros((instance_count * len(vertex_ids), stride), np.float32)
    if len(vertex_ids):
        run = bind(shade_vertex_rows, prog.vertex)
        # A chunk must outweigh what a kernel call and a thread hand-off cost (about 20 us):
        # the scene's vertex shaders take about 7 ns a vertex, and its 16,641-vertex sand draw
        # took 0.11 ms in one call but 0.60 ms in 16 chunks of 1,024 on two threads.
        parallel_chunks(run, out.shape[0], attribs, vertex_ids, uniforms, textures, out,
                        min_chunk=VERTICES_PER_CHUNK)
    return out


def as_attribs(attribs, max_vertex_id):
    """The attribute array, float32 (n_vertices, k), checked to cover every vertex id
    the draw uses (numba does not bounds-check, so this check is what prevents
    out-of-range reads)."""
    if attribs is None:
        attribs = np.zeros((max(max_vertex_id + 1, 1), 1), np.float32)
    attribs = np.ascontiguousarray(attribs, dtype=np.float32)
    if attribs.ndim == 1:
        attribs = attribs.reshape(-1, 1)
    if attribs.ndim != 2:
        raise UserError(f"raster draw: attribs has shape {attribs.shape}; expected "
                        "(n_vertices, floats_per_vertex)")
    if max_vertex_id >= attribs.shape[0]:
        raise UserError(f"raster draw: the draw uses vertex {max_vertex_id} but attribs has "
                        f"only {attribs.shape[0]} rows")
    return attribs


def as_uniforms(uniforms):
    if uniforms is None:
        return np.zeros(1, np.float32)
    return np.ascontiguousarray(uniforms, dtype=np.float32).reshape(-1)


def fetch_indices(indices):
    """§10.4 DrawElements: the element array as int64, checked to be non-negative.

    Returns (vertex_ids, local) where vertex_ids are the distinct vertex ids to
    shade and local[i] is the row of element i in vertex_ids.
    """
    indices = np.asarray(indices)
    if indices.ndim != 1 or indices.dtype.kind not in "iu":
        raise UserError(f"raster draw_elements: indices has shape {indices.shape} dtype "
                        f"{indices.dtype}; expected a 1-D integer array")
    indices = indices.astype(np.int64)
    if len(indices) == 0:
        return indices, indices
    lo, hi = int(indices.min()), int(indices.max())
    if lo < 0:
        raise UserError(f"raster draw_elements: negative index {lo}")
    if hi - lo + 1 <= 2 * len(indices):
        # A dense range: shade it whole, no sort needed.
        return np.arange(lo, hi + 1, dtype=np.int64), indices - lo
    vertex_ids, local = np.unique(indices, return_inverse=True)
    return vertex_ids.astype(np.int64), local.astype(np.int64)
