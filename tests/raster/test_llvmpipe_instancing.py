"""Cross-check of instanced vertex attributes against Mesa llvmpipe, bit for bit (OpenGL 4.3 core,
§10.3.4 VertexAttribDivisor, §10.5 DrawArraysInstancedBaseInstance /
DrawElementsInstancedBaseInstance).

Seeded quads (clip w from 0.5 to 2, so that the colour's interpolation is perspective-corrected)
drawn as 5 or 7 instances, each moved by a per-instance offset and tinted by a per-instance colour
(shaders_for_tests.INSTANCE_IFACE: vec2 off, vec4 tint, ordinary `in` attributes in GLSL), with
divisors 1, 2, 3 and 0 (per vertex) on either, base instance 0 or 3, through DrawArrays and
DrawElements; the twin sets the divisors with glVertexAttribDivisor (moderngl's VertexArray.bind)
and reaches the base instance through glMultiDraw*Indirect's baseInstance. Two passes: SRC_ALPHA /
ONE_MINUS_SRC_ALPHA blending, so instance order counts; then a depth test (LESS, DEPTH24). RGBA8
bytes and the depth buffer must be identical.
"""

import numpy as np
import pytest

import gltwin
from refrender import raster as gl
from shaders_for_tests import INSTANCE_GLSL_FS, INSTANCE_GLSL_VS, INSTANCE_IFACE, fs_inputs, vs_offset_tint

pytestmark = pytest.mark.llvmpipe

SEED = 1607
N_QUADS = 6

CASES = [  # (width, height, divisors (off, tint), instance count, base instance, draw call)
    (64, 64, (1, 1), 5, 0, "elements"),
    (64, 64, (2, 1), 7, 0, "arrays"),
    (64, 64, (1, 2), 7, 3, "elements"),
    (37, 29, (2, 2), 5, 3, "arrays"),
    (37, 29, (1, 2), 7, 0, "elements"),
    (37, 29, (3, 1), 7, 3, "elements"),
    (64, 64, (2, 0), 5, 3, "arrays"),
    (37, 29, (0, 1), 7, 3, "elements"),
]


def quads(rng):
    """Per-vertex rows (clip position with w in [0.5, 2], colour) of N_QUADS quads, and the
    TRIANGLES indices of their two triangles each."""
    w = np.repeat(rng.uniform(0.5, 2.0, N_QUADS), 4)
    centre = np.repeat(rng.uniform(-0.7, 0.7, size=(N_QUADS, 2)), 4, axis=0)
    half = np.repeat(rng.uniform(0.08, 0.35, size=(N_QUADS, 1)), 4, axis=0)
    corners = np.tile([[-1, -1], [1, -1.2], [-1.1, 1], [1, 1]], (N_QUADS, 1))
    xy = (centre + half * corners) * w[:, None]
    z = rng.uniform(-0.9, 0.9, 4 * N_QUADS) * w
    colour = rng.uniform(0.0, 1.0, size=(4 * N_QUADS, 4))
    rows = np.concatenate([xy, z[:, None], w[:, None], colour], 1).astype(np.float32)
    indices = (np.array([0, 1, 2, 2, 1, 3])[None] + 4 * np.arange(N_QUADS)[:, None]).reshape(-1)
    return rows, indices.astype(np.int64)


def instance_arrays(rng, n_elements):
    offsets = rng.uniform(-0.5, 0.5, size=(n_elements, 2)).astype(np.float32)
    tints = np.concatenate([rng.uniform(0.2, 1.0, size=(n_elements, 3)),
                            rng.uniform(0.3, 0.9, size=(n_elements, 1))], 1).astype(np.float32)
    return offsets, tints


@pytest.mark.parametrize("width, height, divisors, instance_count, base_instance, call", CASES)
def test_instanced_attributes_bit_identical(twin, width, height, divisors, instance_count, base_instance, call):
    rng = np.random.default_rng([SEED, width, height, *divisors, instance_count, base_instance])
    attribs, indices = quads(rng)
    if call == "arrays":                 # the same triangles, unindexed
        attribs, indices = attribs[indices], None
    n_elements = max(len(attribs), instance_count + base_instance)   # covers divisor 0 (per vertex) too
    offsets, tints = instance_arrays(rng, n_elements)
    prog = gl.Program(vs_offset_tint, fs_inputs, interface=INSTANCE_IFACE)
    gl_prog = twin.program(INSTANCE_GLSL_VS, INSTANCE_GLSL_FS)
    instancing = dict(instance_count=instance_count, instance_attribs=[offsets, tints], divisor=list(divisors),
                      base_instance=base_instance)
    passes = [gl.State(blend=True, blend_src=gl.SRC_ALPHA, blend_dst=gl.ONE_MINUS_SRC_ALPHA),
              gl.State(depth_test=True, depth_func=gl.LESS)]
    name = f"instancing {width}x{height} divisors {divisors} x{instance_count} base {base_instance} {call}"
    for k, state in enumerate(passes):
        ours, theirs = twin.framebuffer_pair(width, height, colors=(gl.RGBA8,), depth=gl.DEPTH_COMPONENT24,
                                             color=(0.1, 0.2, 0.3, 0.4))
        if call == "arrays":
            gl.draw_arrays(ours, state, prog, gl.TRIANGLES, 0, len(attribs), attribs=attribs, **instancing)
            twin.draw_arrays(theirs, state, gl_prog, gl.TRIANGLES, 0, len(attribs), attribs=attribs, **instancing)
        else:
            gl.draw_elements(ours, state, prog, gl.TRIANGLES, indices, attribs=attribs, **instancing)
            twin.draw_elements(theirs, state, gl_prog, gl.TRIANGLES, indices, attribs=attribs, **instancing)
        drawn = np.count_nonzero(np.any(theirs.color[0] != theirs.color[0][0, 0], axis=-1) |
                                 (theirs.depth != theirs.depth[0, 0]))
        print(f"{name} pass {k}: {drawn} of {width * height} pixels drawn")
        exact8, total8, _, _ = gltwin.compare(f"{name} pass {k} RGBA8", ours.color[0], theirs.color[0])
        exactd, totald, _, _ = gltwin.compare(f"{name} pass {k} depth", ours.depth, theirs.depth)
        assert drawn > width * height // 10
        assert (exact8, exactd) == (total8, totald), (
            f"differ at {np.argwhere(np.any(ours.color[0] != theirs.color[0], axis=-1))[:8][:, ::-1].tolist()} (x, y)")


def test_instances_differ_where_the_divisor_says(twin):
    """A guard on the twin itself: llvmpipe's image changes with the divisor and the base instance
    (so that the cross-check above cannot pass by both pipelines ignoring them)."""
    rng = np.random.default_rng(SEED)
    attribs, indices = quads(rng)
    offsets, tints = instance_arrays(rng, 32)
    gl_prog = twin.program(INSTANCE_GLSL_VS, INSTANCE_GLSL_FS)
    images = set()
    for divisor, base in ((1, 0), (2, 0), (1, 3)):
        fb = twin.framebuffer(37, 29, colors=(gl.RGBA8,), depth=None)
        fb.clear(color=(0.1, 0.2, 0.3, 0.4))
        twin.draw_elements(fb, gl.State(), gl_prog, gl.TRIANGLES, indices, attribs=attribs, instance_count=5,
                           instance_attribs=[offsets, tints], divisor=divisor, base_instance=base)
        images.add(fb.color[0].tobytes())
    assert len(images) == 3
