"""The static draws' triangles that may reach a cube face, for speed only (raster's
draw_elements `primitives`; refrender/raster/engine/cull.py says why the bytes cannot change).

Each face sees about a sixth of the sea floor, yet the whole sand and every rock would be
shaded, assembled and clipped for each. Here each static mesh's triangles are grouped once
into cells of about CHUNK triangles that lie together (a grid over x and z), each with the box
of its vertices' world positions as the vertex shaders make them (scene/shaders/static.py: terrain_vertex uses the position as it
is; rock_vertex makes scale * p + offset per instance, from texel (gl_InstanceID, 0) of
rock_offsets); a face draws only the triangles of the cells whose box is not certainly
outside its clip volume, in submission order, under their own primitive and instance ids.
"""

from __future__ import annotations

from collections import OrderedDict

import numpy as np

from refrender.raster.engine.cull import boxes_outside
from refrender.scene.shaders import static as SS
from refrender.scene.shaders.programs import SCENE_PROGRAMS

CHUNK = 128           # triangles a cell, about: the sand's 32,768 in 16 x 16 cells, a rock's 1,152 in 3 x 3
_CACHE_SIZE = 64      # entries kept; each holds its arrays, so an id cannot be reused meanwhile
_boxes_cache: OrderedDict = OrderedDict()
_primitives_cache: OrderedDict = OrderedDict()


def _cached(cache, key, owners, make):
    """make()'s value under key (ids of `owners`, which the entry holds, and hashables)."""
    if key in cache:
        cache.move_to_end(key)
        return cache[key][1]
    value = make()
    cache[key] = (owners, value)
    if len(cache) > _CACHE_SIZE:
        cache.popitem(last=False)
    return value


def _chunks(vertices, indices):
    """The mesh's triangles grouped by where they lie: cells of a grid over x and z (the
    triangles' first vertex) with about CHUNK triangles a cell. Returns (order, starts, lo, hi):
    order int64 (n_tris,) the triangles cell by cell (each cell's in submission order), cell c
    is order[starts[c]:starts[c + 1]], lo / hi float64 (n_cells, 3) its box of vertex positions."""
    n_tris = len(indices) // 3
    tris = np.asarray(indices[:3 * n_tris], np.int64).reshape(n_tris, 3)
    pos = np.asarray(vertices, np.float64)[:, :3]
    side = max(1, int(np.ceil(np.sqrt(n_tris / CHUNK))))
    first = pos[tris[:, 0]]
    lo_all, hi_all = first.min(axis=0), first.max(axis=0)
    span = np.where(hi_all > lo_all, hi_all - lo_all, 1.0)
    cell_xz = np.clip(((first - lo_all) / span * side).astype(np.int64), 0, side - 1)
    cell = cell_xz[:, 0] * side + cell_xz[:, 2]
    order = np.argsort(cell, kind="stable")
    cells, starts = np.unique(cell[order], return_index=True)
    corners = pos[tris[order]]                       # (n_tris, 3, 3)
    lo = np.minimum.reduceat(corners.min(axis=1), starts, axis=0)
    hi = np.maximum.reduceat(corners.max(axis=1), starts, axis=0)
    return order, np.append(starts, n_tris), lo, hi


def _boxes(scene, draw, vertices, indices, instances):
    """(order, starts, lo, hi, magnitude): _chunks' cells, and their boxes for every instance
    (float64 (instances * n_cells, 3), instance-major); None where the draw's vertex shader is
    not one whose positions are known here."""
    vs = SCENE_PROGRAMS[draw.program].vertex
    if vs is not SS.terrain_vertex and vs is not SS.rock_vertex:
        return None
    order, starts, lo, hi = _chunks(vertices, indices)
    if vs is SS.terrain_vertex:
        lo, hi = np.tile(lo, (instances, 1)), np.tile(hi, (instances, 1))
        return order, starts, lo, hi, np.maximum(np.abs(lo), np.abs(hi))
    texels = scene.assets.textures[draw.textures[SS.T_ROCK_OFFSETS]].data
    if texels.shape[2] < instances:     # texelFetch out of range: nothing known
        return None
    offsets = texels[0, 0, :instances].astype(np.float64)
    o, s = offsets[:, None, :3], offsets[:, None, 3:4]
    a, b = lo[None] * s + o, hi[None] * s + o
    size = np.maximum(np.abs(lo), np.abs(hi))[None] * np.abs(s) + np.abs(o)
    return (order, starts, np.minimum(a, b).reshape(-1, 3), np.maximum(a, b).reshape(-1, 3),
            size.reshape(-1, 3))


def face_primitives(scene, draw, vertices, indices, instances, vp):
    """The triangles of a static draw (instance * n_triangles + triangle, increasing) that may
    produce a fragment under clip matrix vp (float64 4x4, rounded to float32 as the uniform
    is); None: all of them (or nothing is known of the draw's positions)."""
    n_tris = len(indices) // 3
    if n_tris == 0 or instances == 0:
        return None
    m = np.asarray(vp, np.float64).astype(np.float32)
    key = (id(vertices), id(indices), id(scene.assets), draw.program, instances)
    owners = (vertices, indices, scene.assets)
    boxes = _cached(_boxes_cache, key, owners, lambda: _boxes(scene, draw, vertices, indices, instances))
    if boxes is None:
        return None
    return _cached(_primitives_cache, key + (m.tobytes(),), owners,
                   lambda: _kept(boxes, m.astype(np.float64), n_tris))


def _kept(boxes, m, n_tris):
    """The triangles of the cells not certainly outside, as increasing primitive numbers."""
    order, starts, lo, hi, size = boxes
    keep = ~boxes_outside(lo, hi, m, size)
    if keep.all():
        return None
    n_cells = len(starts) - 1
    kept = np.flatnonzero(keep)
    inst, cell = kept // n_cells, kept % n_cells
    count = starts[cell + 1] - starts[cell]
    at = np.repeat(starts[cell] - (np.cumsum(count) - count), count) + np.arange(int(count.sum()))
    return np.sort(order[at] + np.repeat(inst * n_tris, count))
