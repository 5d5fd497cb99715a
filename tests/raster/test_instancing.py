"""Conformance tests of instanced vertex attributes (OpenGL 4.3 core, §10.3.4 VertexAttribDivisor,
§10.5 DrawArraysInstancedBaseInstance / DrawElementsInstancedBaseInstance, §11.1.3.9 gl_InstanceID).

§10.5: for instance i, an attribute of divisor d > 0 is fetched from element
floor(i / d) + baseinstance; one of divisor 0 from the vertex's own element (first + k for
DrawArrays, the index value for DrawElements); gl_InstanceID is i, without baseinstance.

Most tests draw one-pixel points at window pixel (vertex id, instance id) into an RGBA32F
target, each writing what its vertex shader received (shaders_for_tests.vs_fetch_table), so the
image is the whole fetch table; the expected table is computed here from §10.5's formula.
"""

import numpy as np
import pytest

from refrender import raster as gl
from refrender.errors import UserError
from shaders_for_tests import (INSTANCE_IFACE, fetch_table_program, program, vs_offset_tint,
                               vs_offset_tint_uniform)

CLEAR = -1.0


def element(instance, vertex_id, divisor, base_instance):
    """§10.5: the element an attribute of `divisor` is fetched from."""
    return vertex_id if divisor == 0 else instance // divisor + base_instance


def instance_array(j, n_elements, width=1):
    """Array j's element e, component c = 1000 j + 10 e + c: every value names its element."""
    e, c = np.meshgrid(np.arange(n_elements), np.arange(width), indexing="ij")
    return (1000 * j + 10 * e + c).astype(np.float32)


def vertex_attribs(n_vertices):
    return (0.5 + np.arange(n_vertices, dtype=np.float32)).reshape(-1, 1)


def fetch_table(call, vertex_ids, instance_count, arrays, divisor, base_instance, width):
    """Draw the fetch table with `call` ('arrays': vertex_ids is range(first, first + count);
    'elements': vertex_ids are the indices). Returns the (instance_count, width, 4) image."""
    fb = gl.Framebuffer(width, instance_count, colors=[gl.RGBA32F], depth=None)
    fb.clear(color=(CLEAR,) * 4)
    prog = fetch_table_program(sum(a.shape[1] for a in arrays))
    common = dict(attribs=vertex_attribs(width), uniforms=np.array([width, instance_count], np.float32),
                  instance_count=instance_count, instance_attribs=arrays, divisor=divisor,
                  base_instance=base_instance)
    if call == "arrays":
        gl.draw_arrays(fb, gl.State(), prog, gl.POINTS, vertex_ids[0], len(vertex_ids), **common)
    else:
        gl.draw_elements(fb, gl.State(), prog, gl.POINTS, np.asarray(vertex_ids), **common)
    return fb.color[0]


def expected_table(vertex_ids, instance_count, arrays, divisors, base_instance, width):
    """§10.5 by hand: pixel (v, i) = (first array's value, last array's last value, vertex
    attribute, gl_InstanceID) for each vertex id v drawn and each instance i."""
    table = np.full((instance_count, width, 4), CLEAR, np.float32)
    first, last = arrays[0], arrays[-1]
    for i in range(instance_count):
        for v in vertex_ids:
            table[i, v] = (first[element(i, v, divisors[0], base_instance), 0],
                           last[element(i, v, divisors[-1], base_instance), -1], 0.5 + v, i)
    return table


def check(call, vertex_ids, instance_count, arrays, divisors, base_instance, width=12):
    divisor = divisors[0] if len(arrays) == 1 else divisors
    got = fetch_table(call, vertex_ids, instance_count, arrays, divisor, base_instance, width)
    want = expected_table(vertex_ids, instance_count, arrays, divisors, base_instance, width)
    wrong = np.argwhere(np.any(got != want, axis=-1))
    assert len(wrong) == 0, f"(instance, vertex) {wrong[:4].tolist()}: {got[tuple(wrong[0])]} != {want[tuple(wrong[0])]}"


@pytest.mark.parametrize("call, vertex_ids", [("arrays", [3, 4, 5, 6]), ("elements", [7, 2, 9, 2, 0])])
@pytest.mark.parametrize("divisor", [1, 2, 3])
@pytest.mark.parametrize("instance_count", [5, 7])
@pytest.mark.parametrize("base_instance", [0, 2])
def test_divisor_fetches_floor_of_instance_over_divisor_plus_base_instance(call, vertex_ids, divisor,
                                                                             instance_count, base_instance):
    n_elements = (instance_count - 1) // divisor + base_instance + 1      # exactly enough
    check(call, vertex_ids, instance_count, [instance_array(0, n_elements, 2)], [divisor], base_instance)


@pytest.mark.parametrize("call, vertex_ids", [("arrays", [2, 3, 4, 5, 6]), ("elements", [8, 1, 5, 1])])
def test_divisor_zero_is_per_vertex_whatever_the_base_instance(call, vertex_ids):
    check(call, vertex_ids, 4, [instance_array(0, 12, 3)], [0], base_instance=5)


@pytest.mark.parametrize("call, vertex_ids", [("arrays", [0, 1, 2, 3]), ("elements", [6, 4, 11])])
@pytest.mark.parametrize("divisors", [(1, 3), (0, 2), (3, 0), (2, 2)])
def test_mixed_per_vertex_and_per_instance_attributes(call, vertex_ids, divisors):
    arrays = [instance_array(0, 12, 2), instance_array(1, 12, 1)]
    check(call, vertex_ids, 7, arrays, list(divisors), base_instance=1)


def test_gl_instance_id_counts_from_zero_under_a_base_instance():
    got = fetch_table("arrays", [0, 1], 3, [instance_array(0, 10)], 1, 7, width=2)
    assert got[:, :, 3].tolist() == [[0, 0], [1, 1], [2, 2]]                 # §11.1.3.9
    assert got[:, :, 0].tolist() == [[70, 70], [80, 80], [90, 90]]          # elements 7, 8, 9


def test_no_instances_fetch_nothing():
    fb = gl.Framebuffer(4, 4, colors=[gl.RGBA32F], depth=None)
    fb.clear(color=(CLEAR,) * 4)
    gl.draw_arrays(fb, gl.State(), fetch_table_program(1), gl.POINTS, 0, 4, attribs=vertex_attribs(4),
                   uniforms=np.array([4, 4], np.float32), instance_count=0,
                   instance_attribs=np.zeros((0, 1), np.float32), divisor=1, base_instance=3)
    assert np.all(fb.color[0] == CLEAR)


# --- the same triangles through the uniform-array route (a value per gl_InstanceID) ----------
def quads(rng, n):
    """n quads (two triangles each, as 6 indices into 4 n rows): clip position, colour."""
    centre = rng.uniform(-0.6, 0.6, size=(n, 2))
    half = rng.uniform(0.1, 0.3, size=(n, 1))
    corners = np.array([[-1, -1], [1, -1], [-1, 1], [1, 1]], np.float64)
    xy = (centre[:, None, :] + half[:, None, :] * corners[None]).reshape(-1, 2)
    rows = np.concatenate([xy, np.zeros((4 * n, 1)), np.ones((4 * n, 1)), rng.uniform(0, 1, (4 * n, 4))], 1)
    indices = (np.array([0, 1, 2, 2, 1, 3])[None] + 4 * np.arange(n)[:, None]).reshape(-1)
    return rows.astype(np.float32), indices


@pytest.mark.parametrize("divisors", [(1, 1), (2, 1), (1, 2), (3, 2)])
def test_instanced_attributes_draw_as_the_uniform_array_route(divisors):
    rng = np.random.default_rng([1051, *divisors])
    attribs, indices = quads(rng, 3)
    count, base = 7, 2
    offsets = rng.uniform(-0.4, 0.4, size=(count // min(divisors) + base + 1, 2)).astype(np.float32)
    tints = rng.uniform(0.0, 1.0, size=(count // min(divisors) + base + 1, 4)).astype(np.float32)
    # instance i's row of the uniform array: §10.5's elements, computed here
    rows = np.concatenate([np.concatenate([offsets[element(i, 0, divisors[0], base)],
                                           tints[element(i, 0, divisors[1], base)]]) for i in range(count)])
    state = gl.State(blend=True, blend_src=gl.SRC_ALPHA, blend_dst=gl.ONE_MINUS_SRC_ALPHA)
    images = []
    for prog, kw in ((gl.Program(vs_offset_tint, program(4).fragment, interface=INSTANCE_IFACE),
                      dict(instance_attribs=[offsets, tints], divisor=list(divisors), base_instance=base)),
                     (program(4, vertex=vs_offset_tint_uniform), dict(uniforms=rows.astype(np.float32)))):
        fb = gl.Framebuffer(37, 29, colors=[gl.RGBA8, gl.RGBA32F], depth=None)
        fb.clear(color=(0.1, 0.2, 0.3, 0.4))
        gl.draw_elements(fb, state, prog, gl.TRIANGLES, indices, attribs=attribs, instance_count=count, **kw)
        images.append([np.asarray(c).copy() for c in fb.color])
    assert np.count_nonzero(np.any(images[0][0] != images[0][0][0, 0], axis=-1)) > 100     # drawn
    for ours, route in zip(*images):
        assert ours.tobytes() == route.tobytes()


def test_a_program_without_instance_attributes_ignores_base_instance():
    rng = np.random.default_rng(7)
    attribs, indices = quads(rng, 2)
    images = []
    for kw in ({}, dict(base_instance=3)):
        fb = gl.Framebuffer(16, 16, colors=[gl.RGBA8], depth=None)
        gl.draw_elements(fb, gl.State(), program(4), gl.TRIANGLES, indices, attribs=attribs, instance_count=2, **kw)
        images.append(fb.color[0].tobytes())
    assert images[0] == images[1]


# --- errors ---------------------------------------------------------------------------------
ONE = [np.zeros((4, 1), np.float32)]


@pytest.mark.parametrize("kw, message", [
    (dict(instance_attribs=ONE, divisor=1, instance_count=5), "fetched at element 4 but has only 4 rows"),
    (dict(instance_attribs=ONE, divisor=2, instance_count=7, base_instance=1), "fetched at element 4"),
    (dict(instance_attribs=ONE, divisor=0, instance_count=1, first=2), "fetched at element 5"),
    (dict(instance_attribs=ONE, divisor=-1), "divisor=-1; expected a whole number >= 0"),
    (dict(instance_attribs=ONE, divisor=1.5), "divisor=1.5"),
    (dict(instance_attribs=ONE, base_instance=-2), "base_instance=-2; expected a whole number >= 0"),
    (dict(instance_attribs=ONE, divisor=[1, 2]), "2 divisors for 1 instance_attribs arrays"),
    (dict(instance_attribs=[ONE[0], ONE[0]]), "give 2 floats per instance; expected 1"),
    (dict(), "takes 1 per-instance floats (Program n_instance_in); expected instance_attribs="),
    (dict(instance_attribs=[np.zeros((4, 2, 2), np.float32)]), "has shape (4, 2, 2)"),
])
def test_user_errors(kw, message):
    kw = dict(kw)
    first = kw.pop("first", 0)
    fb = gl.Framebuffer(4, 4, colors=[gl.RGBA32F], depth=None)
    with pytest.raises(UserError) as info:
        gl.draw_arrays(fb, gl.State(), fetch_table_program(1), gl.POINTS, first, 4, attribs=vertex_attribs(8),
                       uniforms=np.array([4, 4], np.float32), **kw)
    assert message in str(info.value) and "\n" not in str(info.value)


def test_instance_attribs_for_a_program_without_them_is_an_error():
    with pytest.raises(UserError, match="give 1 floats per instance; expected 0"):
        gl.draw_arrays(gl.Framebuffer(4, 4), gl.State(), program(4), gl.TRIANGLES, 0, 3,
                       attribs=np.zeros((3, 8), np.float32), instance_attribs=ONE)


# --- the declared interface -----------------------------------------------------------------
def test_interface_declares_instance_attributes_as_ordinary_inputs():
    assert (INSTANCE_IFACE.instance_attribute("off"), INSTANCE_IFACE.instance_attribute("tint")) == (0, 2)
    assert INSTANCE_IFACE.n_instance_floats == 6 and INSTANCE_IFACE.attribute("colour") == 4
    vertex = INSTANCE_IFACE.glsl_declarations("vertex").splitlines()
    assert vertex[:4] == ["layout(location = 0) in vec4 position;", "layout(location = 1) in vec4 colour;",
                          "layout(location = 2) in vec2 off;", "layout(location = 3) in vec4 tint;"]
    assert "off" not in INSTANCE_IFACE.glsl_declarations("fragment")
    prog = gl.Program(vs_offset_tint, program(4).fragment, interface=INSTANCE_IFACE)
    assert prog.n_instance_in == 6 and program(4).n_instance_in == 0


def test_interface_errors():
    with pytest.raises(UserError, match="declared as attribute and instance attribute"):
        gl.Interface(attributes=[gl.Var("a", "vec2")], instance_attributes=[gl.Var("a", "vec2")])
    with pytest.raises(UserError, match="not both"):
        gl.Program(vs_offset_tint, program(4).fragment, interface=INSTANCE_IFACE, n_instance_in=6)
    with pytest.raises(UserError, match="n_instance_in=-1"):
        gl.Program(vs_offset_tint, program(4).fragment, n_vs_out=4, n_instance_in=-1)
    with pytest.raises(UserError, match="takes 6 arguments; expected 7"):
        gl.Program(program(4).vertex, program(4).fragment, n_vs_out=4, n_instance_in=6)
    with pytest.raises(UserError, match="takes 7 arguments; expected 6"):
        gl.Program(vs_offset_tint, program(4).fragment, n_vs_out=4)
