"""Vertex stage: vertex fetch, index fetch and instancing for glDrawArrays /
glDrawElements and their Instanced forms (GL 4.3 §10.3-§10.5, §11.1).

gl_VertexID is the vertex's index (first + i for arrays, the element value for
elements, §11.1.3.9); gl_InstanceID counts instances 0..n-1 and the draw runs
instance-major (§10.5: each instance is a complete draw). Each vertex that the
draw references is shaded once per instance; shaders are pure functions, so
this matches GL's "as if shaded per element" (§11.1 post-transform reuse).

Instanced attributes (§10.3.4 VertexAttribDivisor, §10.5): a program with
n_instance_in > 0 takes the draw's instance arrays; for each vertex the kernel fetches,
from array j of divisor d_j, element instance_element(instance, d_j, base_instance)
(floor(instance / d) + base_instance; the vertex id when d = 0) and hands the shader
the rows, concatenated, as its second argument.
"""

from typing import NamedTuple

import numpy as np
from numba import njit

from refrender.errors import UserError
from refrender.raster.engine.borrow import borrowed
from refrender.raster.engine.specialize import bind
from refrender.raster.engine.threads import parallel_chunks

VERTICES_PER_CHUNK = 32768   # the least vertices a thread's chunk gets (below: one call)
INSTANCED = False            # specialize.bind's constant: the shader takes the per-instance row


class InstanceFetch(NamedTuple):
    """A draw's instance arrays as the vertex kernel reads them (§10.3.4, §10.5): `data` holds
    every array's rows, one after the other (float32, flat); table row j = (start of array j in
    data, its floats per element, its divisor, its first column in the shader's row)."""
    data: np.ndarray
    table: np.ndarray
    base_instance: int
    width: int


NO_INSTANCE_FETCH = InstanceFetch(np.zeros(1, np.float32), np.zeros((0, 4), np.int64), 0, 0)


@njit(nogil=True, error_model="numpy")
def instance_element(instance_id, divisor, base_instance):
    """The element an instanced attribute of `divisor` (> 0) is fetched from for instance
    `instance_id` (gl_InstanceID, 0..n-1): floor(instance_id / divisor) + base_instance
    (OpenGL 4.3 core, §10.5)."""
    return instance_id // divisor + base_instance


@njit(nogil=True, error_model="numpy")
def fetch_instance_row(fetch, vertex_id, instance_id, row):
    """The shader's per-instance row for one vertex of one instance: each array's element
    (the vertex's own where the divisor is 0, §10.5), its floats at the array's columns."""
    data, table = fetch.data, fetch.table
    for j in range(table.shape[0]):
        start, width, divisor, column = table[j, 0], table[j, 1], table[j, 2], table[j, 3]
        element = vertex_id if divisor == 0 else instance_element(instance_id, divisor, fetch.base_instance)
        at = start + element * width
        for c in range(width):
            row[column + c] = data[at + c]


# Takes the user's shader: run through specialize.bind (disk-cached) on chunks [lo, hi)
# of the rows inst * n + i; vertices are independent, so any split gives the same bytes.
# INSTANCED (a bind constant) picks the shader's signature; the other branch is pruned.
@njit(nogil=True, error_model="numpy")
def shade_vertex_rows(vs, lo, hi, attribs, vertex_ids, uniforms, textures, out, fetch):
    n = vertex_ids.shape[0]
    # borrowed views (borrow.py): the caller's arrays, alive for the whole call; no atomic
    # reference counting per vertex for the rows handed to the shader
    attribs, uniforms, out = borrowed(attribs), borrowed(uniforms), borrowed(out)
    if INSTANCED:
        row_in = np.empty(fetch.width, np.float32)
        for row in range(lo, hi):
            inst, i = row // n, row % n
            fetch_instance_row(fetch, vertex_ids[i], inst, row_in)
            vs(attribs, row_in, vertex_ids[i], inst, uniforms, textures, out[row])
    else:
        for row in range(lo, hi):
            inst, i = row // n, row % n
            vs(attribs, vertex_ids[i], inst, uniforms, textures, out[row])


def shade_vertices(prog, attribs, vertex_ids, instance_count, uniforms, textures, fetch=NO_INSTANCE_FETCH):
    """Run prog.vertex for each id in vertex_ids and each instance (with the per-instance
    rows of `fetch` when the program takes them, prog.n_instance_in > 0).

    Returns float32 (instance_count * len(vertex_ids), 4 + n_vs_out): row
    inst * n + i is vertex vertex_ids[i] of instance inst (gl_Position first).
    """
    stride = 4 + prog.n_vs_out
    out = np.zeros((instance_count * len(vertex_ids), stride), np.float32)
    if len(vertex_ids):
        run = bind(shade_vertex_rows, prog.vertex, constants={"INSTANCED": True} if prog.n_instance_in else None)
        # A chunk must outweigh what a kernel call and a thread hand-off cost (about 20 us):
        # the scene's vertex shaders take about 7 ns a vertex, and its 16,641-vertex sand draw
        # took 0.11 ms in one call but 0.60 ms in 16 chunks of 1,024 on two threads.
        parallel_chunks(run, out.shape[0], attribs, vertex_ids, uniforms, textures, out, fetch,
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


def instance_arrays(instance_attribs):
    """The draw's instance_attribs as a list of arrays (None: none given)."""
    if instance_attribs is None:
        return None
    if isinstance(instance_attribs, np.ndarray):
        return [instance_attribs]
    return [np.asarray(a) for a in instance_attribs]


def as_instance_fetch(prog, arrays, divisor, base_instance, instance_count, vertex_ids):
    """The draw's instance arrays (§10.3.4, §10.5) checked and packed for the vertex kernel.

    arrays: instance_arrays' list of float32 (n_elements, k) arrays, or None; divisor: one
    int for all, or one per array (0: per vertex, fetched by vertex id like attribs). Checked:
    divisors and base_instance >= 0, the floats per vertex equal to the program's
    n_instance_in, and every element the draw fetches within its array (numba does not
    bounds-check)."""
    base_instance = _whole(base_instance, "base_instance")
    one_divisor = np.ndim(divisor) == 0
    divisors = [_whole(d, "divisor") for d in ([divisor] if one_divisor else divisor)]
    if arrays is None:
        if prog.n_instance_in:
            raise UserError(f"raster draw: the vertex shader takes {prog.n_instance_in} per-instance floats "
                            "(Program n_instance_in); expected instance_attribs=")
        return NO_INSTANCE_FETCH
    divisors = divisors * len(arrays) if one_divisor else divisors
    if len(divisors) != len(arrays):
        raise UserError(f"raster draw: {len(divisors)} divisors for {len(arrays)} instance_attribs arrays; "
                        "expected one int or one per array")
    fetched = instance_count > 0 and len(vertex_ids) > 0
    max_vertex_id = int(vertex_ids.max()) if len(vertex_ids) else 0
    table, parts, start, column = [], [], 0, 0
    for j, (a, d) in enumerate(zip(arrays, divisors)):
        a = np.ascontiguousarray(a, dtype=np.float32)
        a = a.reshape(-1, 1) if a.ndim == 1 else a
        if a.ndim != 2:
            raise UserError(f"raster draw: instance_attribs[{j}] has shape {a.shape}; expected "
                            "(n_elements, floats_per_element)")
        last = max_vertex_id if d == 0 else (instance_count - 1) // d + base_instance
        if fetched and last >= a.shape[0]:
            raise UserError(f"raster draw: instance_attribs[{j}] (divisor {d}, base_instance {base_instance}) "
                            f"is fetched at element {last} but has only {a.shape[0]} rows")
        table.append((start, a.shape[1], d, column))
        parts.append(a.reshape(-1))
        start, column = start + a.size, column + a.shape[1]
    if column != prog.n_instance_in:
        raise UserError(f"raster draw: instance_attribs give {column} floats per instance; expected "
                        f"{prog.n_instance_in}, the program's n_instance_in")
    data = np.concatenate(parts + [np.zeros(1, np.float32)])   # never empty
    return InstanceFetch(data, np.array(table, np.int64).reshape(-1, 4), base_instance, column)


def _whole(value, name):
    """A divisor or base_instance as an int, checked to be a whole number >= 0."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) or value < 0:
        raise UserError(f"raster draw: {name}={value!r}; expected a whole number >= 0")
    return int(value)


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
