"""Draw calls: glDrawArrays(Instanced) and glDrawElements(Instanced) running every
stage in order (GL 4.3 §10.4, §10.5; the pipeline of §2.1 / figure 3.1):

vertex shading -> [geometry shader] -> primitive assembly -> clipping, divide,
viewport -> set-up (snap, facing, culling) -> binning -> per-tile rasterization,
interpolation, fragment shader, depth test, blending, colour conversion.

POINTS with a geometry shader are its input; without one they are rasterized as points
(§14.4: raster/points.py sets them up, the tile kernel shades them as it shades triangles).
"""

import numpy as np
from numba.core.errors import TypingError

from refrender.errors import UserError
from refrender.raster import constants as C
from refrender.raster.assembly import assemble_instances, assemble_points
from refrender.raster.clip import clip_and_project
from refrender.raster.engine.specialize import bind
from refrender.raster.engine import overlap
from refrender.raster.fragment_ops import fragment_ops
from refrender.raster.geometry import run_geometry
from refrender.raster.points import point_sizes, setup_points
from refrender.raster.rasterize import bin_triangles, cull_flags, setup_triangles
from refrender.raster.tiles import (TRACE_ALL, TRACE_RECORD, TRACE_ROW, Bins, RenderTargets, SetUpTriangles,
                                   TileVariant, interpolate_batch, shade_tiles)
from refrender.raster.vertex import (as_attribs, as_instance_fetch, as_uniforms, fetch_indices, instance_arrays,
                                    shade_vertices)

_DUMMY8 = np.zeros((1, 1, 4), np.uint8)
_DUMMYF = np.zeros((1, 1, 4), np.float32)
_DUMMY_DEPTH24 = np.zeros((1, 1), np.uint32)
_DUMMY_DEPTHF = np.zeros((1, 1), np.float32)


def draw_arrays(fb, state, prog, mode, first, count, attribs=None, uniforms=None,
                textures=(), instance_count=1, trace=None, instance_attribs=None, divisor=1,
                base_instance=0):
    """glDrawArraysInstancedBaseInstance(mode, first, count, instance_count, base_instance)
    (§10.4, §10.5), with instance_attribs fetched per instance by glVertexAttribDivisor's
    `divisor` (§10.3.4; one int, or one per array)."""
    first, count = int(first), int(count)
    if first < 0 or count < 0:
        raise UserError(f"raster draw_arrays: first={first}, count={count}; expected >= 0")
    vertex_ids = np.arange(first, first + count, dtype=np.int64)
    local = np.arange(count, dtype=np.int64)
    return _draw(fb, state, prog, mode, vertex_ids, local, attribs, uniforms, textures,
                 instance_count, trace, (instance_attribs, divisor, base_instance))


def draw_elements(fb, state, prog, mode, indices, attribs=None, uniforms=None,
                  textures=(), instance_count=1, trace=None, instance_attribs=None, divisor=1,
                  base_instance=0, primitives=None):
    """glDrawElementsInstancedBaseInstance(mode, len(indices), ..., instance_count, base_instance)
    (§10.4, §10.5), instance_attribs and divisor as draw_arrays'.

    primitives (speed only): None, or the increasing numbers (instance * n_triangles + triangle,
    int64) of the TRIANGLES to draw, the caller certifying that each one left out lies wholly
    outside one clip plane (engine/cull.py), so that it would produce nothing (§13.5): the
    result, pixel traces included (primitive and instance ids are the whole draw's), is the
    whole draw's. With one instance only the vertices they use are shaded."""
    select = None
    if primitives is not None:
        indices, select = _select(mode, indices, instance_count, primitives)
    vertex_ids, local = fetch_indices(indices)
    return _draw(fb, state, prog, mode, vertex_ids, local, attribs, uniforms, textures,
                 instance_count, trace, (instance_attribs, divisor, base_instance), select)


def _select(mode, indices, instance_count, primitives):
    """(indices, (primitives, subset)) for draw_elements' `primitives`: with one instance the
    element array of the selected triangles alone (subset True: assembly sees only them),
    else the whole array (subset False: the assembled triangles are selected)."""
    if mode != C.TRIANGLES:
        raise UserError(f"raster draw_elements: primitives= with mode {mode!r}; expected TRIANGLES")
    primitives = np.asarray(primitives, np.int64)
    n_tris = len(indices) // 3
    if primitives.ndim != 1 or (len(primitives) and (
            primitives[0] < 0 or primitives[-1] >= n_tris * int(instance_count)
            or (len(primitives) > 1 and not (primitives[1:] > primitives[:-1]).all()))):
        raise UserError("raster draw_elements: primitives must be increasing triangle numbers "
                        f"below {n_tris * int(instance_count)} (instance * {n_tris} + triangle)")
    if int(instance_count) == 1:
        tris = np.asarray(indices)[:3 * n_tris].reshape(n_tris, 3)
        return tris[primitives].reshape(-1), (primitives, True)
    return indices, (primitives, False)


def _viewport(fb, state):
    return viewport_transform(state, fb.width, fb.height)


def viewport_transform(state, width: int, height: int):
    """(vp, bounds) of a draw with `state` into a width x height framebuffer: vp the float32
    row (p_x/2, o_x, p_y/2, o_y, (f-n)/2, (n+f)/2) that clip.window_position reads, bounds the
    pixels that may be written (x0, y0, x1, y1), half-open."""
    x, y, w, h = state.viewport if state.viewport is not None else (0, 0, width, height)
    n, f = state.depth_range
    f32 = np.float32
    # §13.6.1: x_w = (p_x/2) x_d + o_x with o_x = x + p_x/2, z_w = ((f-n)/2) z_d + (n+f)/2
    vp = np.array([f32(w) / f32(2), f32(x) + f32(w) / f32(2),
                   f32(h) / f32(2), f32(y) + f32(h) / f32(2),
                   (f32(f) - f32(n)) / f32(2), (f32(n) + f32(f)) / f32(2)], np.float32)
    # pixels that may be written: viewport intersected with the framebuffer
    bounds = np.array([max(x, 0), max(y, 0), min(x + w, width), min(y + h, height)],
                      np.int64)
    return vp, bounds


def render_targets(fb, state) -> RenderTargets:
    """The draw's attachments as the tile kernel takes them, split by storage (8-bit or float;
    the format registry's is_8bit) (§17.4.1: colour attachment i receives fragment output i;
    blending per draw buffer, glEnablei), with each 8-bit target's sRGB flag: an SRGB8_ALPHA8
    attachment while FRAMEBUFFER_SRGB is enabled (§17.3.9)."""
    groups = {True: [], False: []}
    for i, (array, fmt) in enumerate(zip(fb.color, fb.formats)):
        groups[fmt.is_8bit].append((i, array, fmt))

    def pack(items, dummy):
        arrays = tuple(a for _, a, _ in items) or (dummy,)
        outputs = np.array([i for i, _, _ in items], np.int64)
        blend = np.array([state.blend_enabled(i) for i, _, _ in items], np.uint8)
        return arrays, outputs, blend
    srgb8 = np.array([fmt.kind == "srgb" and state.framebuffer_srgb for _, _, fmt in groups[True]], np.uint8)
    d24 = fb.depth if fb.depth_format == C.DEPTH_COMPONENT24 else _DUMMY_DEPTH24
    dfl = fb.depth if fb.depth_format == C.DEPTH_COMPONENT32F else _DUMMY_DEPTHF
    return RenderTargets(*pack(groups[True], _DUMMY8), srgb8, *pack(groups[False], _DUMMYF), d24, dfl)


def _draw(fb, state, prog, mode, vertex_ids, local, attribs, uniforms, textures,
          instance_count, trace, instancing, select=None):
    instance_count = int(instance_count)
    if instance_count < 0:
        raise UserError(f"raster draw: instance_count={instance_count}; expected >= 0")
    textures = tuple(textures)
    last = state.provoking_vertex == C.LAST_VERTEX_CONVENTION
    instance_attribs, divisor, base_instance = instancing
    arrays = instance_arrays(instance_attribs)
    # a pending draw (engine/overlap.py) that renders into an instance array ends before it is copied
    overlap.finish_if_sharing(arrays or [])
    fetch = as_instance_fetch(prog, arrays, divisor, base_instance, instance_count, vertex_ids)
    attribs = as_attribs(attribs, int(vertex_ids.max()) if len(vertex_ids) else 0)
    uniforms = as_uniforms(uniforms)
    # a pending draw (engine/overlap.py) that renders into what this one reads ends first
    overlap.finish_if_sharing([attribs, uniforms] + [h.keep for h in textures if hasattr(h, "keep")])
    verts = shade_vertices(prog, attribs, vertex_ids, instance_count, uniforms, textures, fetch)
    set_up, src2, prim_id, instance = _set_up(fb, state, prog, mode, verts, local, len(vertex_ids), instance_count,
                                              uniforms, textures, last, select)
    every = isinstance(trace, str) and trace == TRACE_EVERY
    if every:
        return _every_fragment(fb, state, prog, set_up, uniforms, textures, src2)
    trace_buf = np.zeros(3 + TRACE_RECORD * 256, np.float64)
    trace_buf[:2] = (-1, -1) if trace is None else trace
    if len(set_up.edges):
        _shade(fb, state, prog, set_up, uniforms, textures, trace_buf, trace is not None)
    if trace is None:
        return None
    return _trace_rows(trace_buf, src2, prim_id, instance, set_up.planes, prog.interpolation)


TRACE_EVERY = "every"   # draw_*(trace=TRACE_EVERY): every fragment of the draw (_every_fragment)


def _every_fragment(fb, state, prog, set_up, uniforms, textures, src2) -> dict:
    """The draw with the every-fragment trace, as arrays in the order the fragments were
    written (one thread: a pixel's fragments in primitive order, GL 4.3 section 2.1): x, y
    (window), triangle (the assembled primitive each came from, the same for any
    coverage_offset), result (0 depth test failed, 1 discarded, 2 written) and color (n, 4)
    float32, fragment output 0 as the shader wrote it (zeros unless written). Room for
    four fragments a pixel first; when more came, the attachments are put back as they were
    and the draw made again with room for all of them (it is deterministic)."""
    overlap.finish()        # a pending draw's writes land before the attachments are kept
    room = 4 * fb.width * fb.height + 1024
    kept = [a.copy() for a in fb.color] + ([fb.depth.copy()] if fb.depth is not None else [])
    while True:
        buf = np.zeros(3 + TRACE_RECORD * room, np.float64)
        buf[:2] = (TRACE_ALL, TRACE_ALL)
        if len(set_up.edges):
            _shade(fb, state, prog, set_up, uniforms, textures, buf, True, serial=True)
        if int(buf[2]) <= room:
            break
        room = int(buf[2])
        for target, saved in zip([*fb.color] + ([fb.depth] if fb.depth is not None else []), kept):
            target[...] = saved
    n = int(buf[2])
    rec = buf[3:3 + TRACE_RECORD * n].reshape(n, TRACE_RECORD)
    where = rec[:, 7].astype(np.int64)
    tri = rec[:, 0].astype(np.int64)
    return {"x": where % TRACE_ROW, "y": where // TRACE_ROW,
            "triangle": np.asarray(src2, np.int64)[tri] if n else tri,
            "result": rec[:, 2].astype(np.int64), "color": rec[:, 3:7].astype(np.float32)}


def _set_up(fb, state, prog, mode, verts, local, n_shaded, instance_count, uniforms, textures, last,
            select=None):
    """The primitives after the vertex shader, set up for the tile kernel: geometry shading,
    assembly, clipping and set-up of triangles or points. Returns (SetUpTriangles, src2, prim_id,
    instance): src2[i] is the primitive (prim_id, instance) that set-up primitive i comes from.
    select: draw_elements' (primitives, subset)."""
    vp, bounds = _viewport(fb, state)
    if prog.geometry is not None:
        if mode != C.POINTS:
            raise UserError(f"raster draw: mode {mode!r} with a geometry shader; its input "
                            "layout is points, so the mode must be POINTS")
        rows, _, _ = assemble_points(local, n_shaded, instance_count)
        points = np.ascontiguousarray(verts[rows])
        verts, tris, provoking, point = run_geometry(prog, points, uniforms, textures, last)
        n_seq = max(len(local), 1)
        prim_id, instance = point % n_seq, point // n_seq
        set_up, src2 = _set_up_triangles(state, prog, _with_point_coord(prog, verts), tris, provoking, vp,
                                         bounds, last)
    elif mode == C.POINTS:
        rows, prim_id, instance = assemble_points(local, n_shaded, instance_count)
        edges, bias, bbox, planes, src2, front = setup_points(
            _with_point_coord(prog, verts), rows, point_sizes(state, prog, verts, rows), vp, prog.interpolation,
            prog.n_fs_in - 2 if prog.point_coord else -1, state.point_sprite_coord_origin == C.UPPER_LEFT,
            bounds, _point_grow(state.coverage_offset))
        set_up = SetUpTriangles(edges, bias, bbox, planes, front)
    else:
        tris, provoking, prim_id, instance = assemble_instances(mode, local, n_shaded,
                                                                instance_count, last)
        if select is not None:
            tris, provoking, prim_id, instance = _selected(select, tris, provoking, prim_id, instance)
        set_up, src2 = _set_up_triangles(state, prog, _with_point_coord(prog, verts), tris, provoking, vp,
                                         bounds, last)
    return set_up, src2, prim_id, instance


def _selected(select, tris, provoking, prim_id, instance):
    """The assembled triangles of draw_elements' `primitives`, under the whole draw's ids."""
    primitives, subset = select
    if subset:      # one instance, assembled from the selected triangles' elements alone
        return tris, provoking, primitives, instance
    return (np.ascontiguousarray(tris[primitives]), np.ascontiguousarray(provoking[primitives]),
            prim_id[primitives], instance[primitives])


def _point_grow(coverage_offset: float) -> np.int64:
    """State.coverage_offset for points, in 1/256 pixel: the square's edges move out (> 0) or in
    (< 0) by ceil(|offset| * 256), as a triangle's edges do (rasterize.setup_triangles)."""
    move = int(np.ceil(abs(coverage_offset) * 256.0))
    return np.int64(move if coverage_offset > 0.0 else -move)


def _shade(fb, state, prog, set_up, uniforms, textures, trace_buf, wait, serial=False):
    """Binning and the tile kernel: coverage, the fragment shader, the per-fragment operations
    (serial: every tile on this thread, as the every-fragment trace needs)."""
    offsets, tile_tris, tiles_x = bin_triangles(set_up.bbox, fb.width, fb.height)
    # Non-empty tiles, shaded by several threads (each takes the next tile): each tile
    # is one thread's, so the per-pixel order is the submission order whatever the
    # thread count. Busiest tiles first (by triangle count; a stable sort), so that the
    # threads' last tiles are small ones and they finish together.
    counts = offsets[1:] - offsets[:-1]
    tile_ids = np.flatnonzero(counts > 0).astype(np.int64)
    tile_ids = tile_ids[np.argsort(-counts[tile_ids], kind="stable")]
    depth_format = fb.depth_format if state.depth_test and fb.depth is not None else 0
    targets = render_targets(fb, state)
    variant = TileVariant(lanes=prog.lanes, depth_format=depth_format or 0,
                          srgb_writes=bool(targets.srgb8.any()))
    run = bind(shade_tiles, prog.fragment, constants=variant.constants())
    args = (Bins(tile_ids, offsets, tile_tris, tiles_x), set_up,
            prog.interpolation, uniforms, textures, prog.n_outputs, fragment_ops(state),
            targets, trace_buf)
    if prog.lanes:
        _check_lanes(run, prog, args)
    if serial:
        overlap.finish()
        run(np.zeros(2, np.int64), len(tile_ids), *args)
        return
    writes = [*fb.color] + ([fb.depth] if fb.depth is not None else [])
    overlap.run_items(run, len(tile_ids), args, writes, wait=wait)


def _with_point_coord(prog, verts):
    """The vertex rows with gl_PointCoord's two input floats appended (zeros: points set up their
    planes, triangles leave them 0) when the program reads it."""
    if not prog.point_coord:
        return verts
    return np.ascontiguousarray(np.concatenate([verts, np.zeros((len(verts), 2), np.float32)], axis=1))


def _set_up_triangles(state, prog, verts, tris, provoking, vp, bounds, last):
    """Clipping, divide, viewport and triangle set-up (clip.py, rasterize.py): (SetUpTriangles, src2)."""
    pos, var, src = clip_and_project(verts, tris, provoking, prog.interpolation, vp, last,
                                     prog.geometry is None)
    cull_front, cull_back, front_is_ccw = cull_flags(state)
    edges, bias, bbox, area, planes, src2, front = setup_triangles(
        pos, var, src, prog.interpolation, cull_front, cull_back, front_is_ccw, bounds, last,
        np.float64(state.coverage_offset))
    return SetUpTriangles(edges, bias, bbox, planes, front), src2


def _check_lanes(run, prog, args):
    """Compile the lanes kernel (an empty call); a shader that cannot shade eight fragments at
    once is the user's mistake, reported as one (engine/lanes.py says what a lanes shader may use)."""
    try:
        run(np.zeros(2, np.int64), 0, *args)
    except TypingError as exc:      # kept as the cause: numba's text names the line that branched
        name = getattr(prog.fragment, "__name__", "the fragment shader")
        raise UserError(f"raster Program(lanes=True): fragment shader {name!r} does not compile for eight "
                        "fragments at once; a lanes shader may use float32 arithmetic, texture lookups and "
                        "outputs, and branches on values only through select / any_ / all_ / not_ "
                        "(see refrender/raster/engine/lanes.py and masks.py); or use lanes=False") from exc


_RESULTS = ("depth_fail", "discarded", "written")


def _trace_rows(buf, src2, prim_id, instance, planes, interp):
    """The pixel trace: one dict per fragment that reached the pixel, in order.

    color is fragment output 0 as the shader wrote it (zeros when the fragment failed the
    depth test or was discarded); inputs are the fragment shader's inputs at the pixel centre
    (z_w, 1/w_c, then every varying), interpolated by the kernel's own span step from the
    triangle's planes, so a shader re-run on them computes what the kernel computed."""
    rows = []
    x, y = int(buf[0]), int(buf[1])
    for r in range(int(buf[2])):
        rec = buf[3 + TRACE_RECORD * r: 3 + TRACE_RECORD * (r + 1)]
        t = int(rec[0])
        tri = src2[t]                    # the assembled triangle it came from
        rows.append({"primitive": int(prim_id[tri]), "instance": int(instance[tri]),
                     "depth": float(rec[1]), "result": _RESULTS[int(rec[2])],
                     "color": tuple(float(v) for v in rec[3:7]), "inputs": _inputs_at(planes[t], interp, x, y)})
    return rows


def _inputs_at(pl, interp, x, y) -> tuple:
    """(z_w, 1/w_c, inputs...) of triangle planes `pl` at pixel (x, y) (tiles.interpolate_batch)."""
    rows = np.zeros((3, 1), np.float32)
    inputs = np.zeros((pl.shape[0] - 2, 1), np.float32)
    interpolate_batch(pl, interp, 1, np.array([[x], [y]], np.float32), rows[0], rows[1], rows[2], inputs)
    return (float(rows[0, 0]), float(rows[1, 0]), *(float(v) for v in inputs[:, 0]))
