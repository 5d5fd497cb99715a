"""Declared program interfaces (refrender/raster/interface.py; GL 4.3 §7.3.1, GLSL 4.30 §4.3-4.5):
offsets, packing, qualifiers and GLSL declarations derived from one declaration."""

import numpy as np
import pytest

from refrender import raster as gl
from refrender.errors import UserError
from refrender.raster.interface import Var

IFACE = gl.Interface(
    attributes=[Var("position", "vec3"), Var("uv", "vec2")],
    uniforms=[Var("m", "mat4"), Var("size", "vec2"), Var("terms", "int"), Var("tail", "vec3", count=None)],
    samplers=[Var("a", "sampler2D"), Var("b", "samplerCube")],
    vertex_out=[Var("vUV", "vec2"), Var("vId", "float", gl.FLAT)],
    geometry_out=[Var("gUV", "vec2", gl.NOPERSPECTIVE), Var("gC", "vec3", gl.FLAT)],
    outputs=[Var("colour", "vec4"), Var("extra", "vec4")], geometry_max_vertices=4)


def test_offsets_follow_declaration_order_tightly():
    assert [IFACE.uniform(n) for n in ("m", "size", "terms", "tail")] == [0, 16, 18, 19]
    assert (IFACE.attribute("position"), IFACE.attribute("uv"), IFACE.n_attribute_floats) == (0, 3, 5)
    assert (IFACE.n_vs_out, IFACE.n_gs_out, IFACE.n_outputs) == (3, 5, 2)
    assert IFACE.varying("gC") == 2 and IFACE.vertex_output("vId") == 2
    assert IFACE.interpolation == (gl.NOPERSPECTIVE,) * 2 + (gl.FLAT,) * 3
    assert (IFACE.unit("a"), IFACE.unit("b")) == (0, 1)


def test_fragment_inputs_by_name():
    # the fragment shader reads the geometry shader's outputs when there is one, else the vertex shader's
    assert IFACE.fragment_inputs([1.0, 2.0, 3.0, 4.0, 5.0]) == {"gUV": (1.0, 2.0), "gC": (3.0, 4.0, 5.0)}
    no_gs = gl.Interface(vertex_out=[Var("vP", "vec3"), Var("vT", "float")])
    assert no_gs.fragment_inputs((7.0, 8.0, 9.0, 10.0)) == {"vP": (7.0, 8.0, 9.0), "vT": (10.0,)}


def test_pack_uniforms_column_major_and_checked():
    m = np.arange(16, dtype=np.float64).reshape(4, 4)          # m[row, column]
    u = IFACE.pack_uniforms({"m": m, "size": (48, 80), "terms": 9, "tail": np.ones((2, 3))})
    assert u.dtype == np.float32 and len(u) == 16 + 2 + 1 + 6
    assert list(u[:4]) == [0, 4, 8, 12]                        # column 0 first, as glUniformMatrix4fv
    assert list(u[16:19]) == [48, 80, 9]
    with pytest.raises(UserError, match="terms"):
        IFACE.pack_uniforms({"m": m, "size": (1, 1), "terms": 2 ** 24, "tail": ()})
    with pytest.raises(UserError, match="missing"):
        IFACE.pack_uniforms({"m": m})
    with pytest.raises(UserError, match="size has 3 floats"):
        IFACE.pack_uniforms({"m": m, "size": (1, 2, 3), "terms": 0, "tail": ()})


def test_glsl_declarations_match_the_interface():
    vs = IFACE.glsl_declarations("vertex", {"tail": 7})
    assert "layout(location = 0) in vec3 position;" in vs and "layout(location = 1) in vec2 uv;" in vs
    assert "smooth out vec2 vUV;" in vs and "flat out float vId;" in vs
    assert "uniform vec3 tail[7];" in vs and "uniform int terms;" in vs
    assert "layout(binding = 1) uniform samplerCube b;" in vs
    gs = IFACE.glsl_declarations("geometry", {"tail": 7})
    assert "layout(triangle_strip, max_vertices = 4) out;" in gs and "flat in float vId[];" in gs
    fs = IFACE.glsl_declarations("fragment", {"tail": 7})
    assert "noperspective in vec2 gUV;" in fs and "flat in vec3 gC;" in fs
    assert "layout(location = 1) out vec4 extra;" in fs


def test_program_takes_its_counts_from_the_interface():
    from numba import njit

    @njit
    def vs(attribs, vertex_id, instance_id, uniforms, textures, out):
        pass

    @njit
    def fs(frag_coord, inputs, front_facing, uniforms, textures, out):
        return True

    prog = gl.Program(vs, fs, geometry=vs, interface=IFACE)
    assert (prog.n_vs_out, prog.n_gs_out, prog.gs_max_vertices, prog.n_outputs) == (3, 5, 4, 2)
    assert list(prog.interpolation) == [gl.NOPERSPECTIVE] * 2 + [gl.FLAT] * 3
    with pytest.raises(UserError, match="not both"):
        gl.Program(vs, fs, n_vs_out=3, interface=IFACE)


def test_bad_declarations_are_refused():
    with pytest.raises(UserError, match="twice"):
        gl.Interface(uniforms=[Var("a", "float"), Var("a", "vec2")])
    with pytest.raises(UserError, match="only the last"):
        gl.Interface(uniforms=[Var("a", "vec3", count=None), Var("b", "float")])
    with pytest.raises(UserError, match="type"):
        gl.Interface(uniforms=[Var("a", "dvec3")])
