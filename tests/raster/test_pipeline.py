"""Draw calls end to end (GL 4.3 §10.4-10.5 draw commands and instancing, §11.3
geometry shaders, §10.1.6 strip order), the pixel trace, and the UserErrors."""

import numpy as np
import pytest
from numba import njit

from refrender import raster as gl
from refrender.errors import UserError
from shaders_for_tests import (COUNT_STATE, ONES, count_fb, fs_inputs, fs_uniforms, program,
                               vs_clip, window_to_clip)

F1 = np.float32(1.0)


@njit(cache=True)
def quad_gs(inp, uniforms, textures, out, ends):
    """A point becomes a square of half-size uniforms[0]: one 4-vertex strip, then
    EndPrimitive and a 2-vertex strip, which is too short to make a triangle."""
    h = uniforms[0]
    x, y = inp[0], inp[1]
    corners = ((-h, -h), (h, -h), (-h, h), (h, h))
    for k in range(4):
        out[k, 0] = x + corners[k][0]
        out[k, 1] = y + corners[k][1]
        out[k, 2] = inp[2]
        out[k, 3] = inp[3]
    ends[3] = True
    # a second strip of two vertices: too short for a triangle (§11.3.4.2)
    out[4, :4] = out[0, :4]
    out[5, :4] = out[1, :4]
    return 6


def test_geometry_shader_points_to_strips():
    # two points whose squares tile the viewport [-1, 1]^2 exactly
    points = np.array([[-0.5, 0.0, 0.0, 1.0], [0.5, 0.0, 0.0, 1.0]], np.float32)
    prog = gl.Program(vertex=vs_clip, geometry=quad_gs, fragment=fs_uniforms, n_vs_out=0,
                      n_gs_out=0, gs_max_vertices=6)
    fb = count_fb(16)
    state = gl.State(cull_face=True, **COUNT_STATE)        # A/B order keeps the winding
    # uniforms[0] is both the half-size and the value each fragment adds
    gl.draw_arrays(fb, state, prog, gl.POINTS, 0, 2, attribs=points,
                   uniforms=np.array([0.5, 1, 1, 1], np.float32))
    expected = np.zeros((16, 16), np.float32)
    expected[4:12, :] = 0.5                 # y in [-0.5, 0.5], every pixel once
    assert np.array_equal(fb.color[0][..., 0], expected)


def test_draw_elements_instanced_matches_draw_arrays():
    rng = np.random.default_rng(5)
    verts = np.concatenate([rng.uniform(-1, 1, (12, 2)), np.zeros((12, 1)), np.ones((12, 1)),
                            rng.uniform(0, 1, (12, 4))], 1).astype(np.float32)
    indices = rng.integers(0, 12, 30)
    results = []
    for use_elements in (True, False):
        fb = gl.Framebuffer(16, 16, colors=[gl.RGBA8], depth=None)
        prog = program(4, fs_inputs)
        if use_elements:
            gl.draw_elements(fb, gl.State(), prog, gl.TRIANGLES, indices, attribs=verts)
        else:
            gl.draw_arrays(fb, gl.State(), prog, gl.TRIANGLES, 0, 30, attribs=verts[indices])
        results.append(fb.color[0].copy())
    assert results[0].any() and np.array_equal(results[0], results[1])


def test_pixel_trace_records_fragments_in_order():
    rows = []
    for z, g in ((0.5, 1.0), (0.8, 0.5), (0.2, 0.25)):       # near, farther (fails), nearest
        for x, y in ((-1, -1), (3, -1), (-1, 3)):
            rows.append([x, y, z, 1, 1.0, g, 0.0, 1.0])
    fb = gl.Framebuffer(4, 4, colors=[gl.RGBA8], depth=gl.DEPTH_COMPONENT24)
    fb.clear(depth=1.0)
    trace = gl.draw_arrays(fb, gl.State(depth_test=True), program(4, fs_inputs), gl.TRIANGLES,
                           0, 9, attribs=np.array(rows, np.float32), trace=(2, 1))
    assert [t["result"] for t in trace] == ["written", "depth_fail", "written"]
    assert [t["primitive"] for t in trace] == [0, 1, 2]
    assert trace[2]["color"] == (1.0, 0.25, 0.0, 1.0)
    assert abs(trace[0]["depth"] - 0.75) < 1e-7
    # the shader's inputs at the pixel centre: z_w, 1/w_c, then the varyings (constant here)
    assert trace[2]["inputs"][0] == trace[2]["depth"] and trace[2]["inputs"][1] == 1.0
    assert trace[2]["inputs"][2:] == (1.0, 0.25, 0.0, 1.0)


def test_every_fragment_trace_is_the_pixel_trace_at_every_pixel():
    """trace=TRACE_EVERY (refrender.port.intervals' input): every fragment of the draw, each
    pixel's in the order they were written, the same records as the one-pixel trace's there,
    and the same image as an untraced draw."""
    from refrender.raster.draw import TRACE_EVERY

    rows = []
    for z, g in ((0.5, 1.0), (0.8, 0.5), (0.2, 0.25)):
        for x, y in ((-1, -1), (3, -1), (-1, 3)):
            rows.append([x, y, z, 1, 1.0, g, 0.0, 1.0])
    attribs = np.array(rows, np.float32)

    def draw(trace):
        fb = gl.Framebuffer(8, 8, colors=[gl.RGBA8], depth=gl.DEPTH_COMPONENT24)
        fb.clear(depth=1.0)
        out = gl.draw_arrays(fb, gl.State(depth_test=True), program(4, fs_inputs), gl.TRIANGLES, 0, 9,
                             attribs=attribs, trace=trace)
        return fb, out

    plain, _ = draw(None)
    fb, every = draw(TRACE_EVERY)
    assert np.array_equal(plain.color[0], fb.color[0]) and len(every["x"]) > 8
    names = ("depth_fail", "discarded", "written")
    for x, y in ((2, 1), (0, 0), (5, 2), (7, 7)):
        _, one = draw((x, y))
        at = (every["x"] == x) & (every["y"] == y)
        assert [names[r] for r in every["result"][at]] == [t["result"] for t in one]
        assert list(every["triangle"][at]) == [t["primitive"] for t in one]
        assert [tuple(float(v) for v in c) for c in every["color"][at]] == [t["color"] for t in one]


def test_every_fragment_trace_that_overflows_its_first_room_draws_once():
    """More fragments than the every-fragment trace's first room (4 a pixel and 1024): it
    draws again from the attachments as they were, so a blended image is blended once."""
    from refrender.raster.draw import TRACE_EVERY

    layers = 80     # 80 full-window triangles over 4 x 4 pixels: 1280 fragments
    rows = [[x, y, 0.5, 1, 0.25 + 0.5 * (k % 2), 0.5, 0.0, 0.5] for k in range(layers)
            for x, y in ((-1, -1), (3, -1), (-1, 3))]
    state = gl.State(blend=True, blend_src=gl.SRC_ALPHA, blend_dst=gl.ONE_MINUS_SRC_ALPHA)
    images = []
    for trace in (None, TRACE_EVERY):
        fb = gl.Framebuffer(4, 4, colors=[gl.RGBA8], depth=None)
        fb.clear(color=(0.0, 0.0, 1.0, 1.0))
        out = gl.draw_arrays(fb, state, program(4, fs_inputs), gl.TRIANGLES, 0, 3 * layers,
                             attribs=np.array(rows, np.float32), trace=trace)
        images.append(fb.color[0].copy())
    assert np.array_equal(images[0], images[1])
    assert len(out["x"]) == 16 * layers and (out["result"] == 2).all()
    at = (out["x"] == 1) & (out["y"] == 2)
    assert list(out["triangle"][at]) == list(range(layers))


@pytest.mark.parametrize("call, message", [
    (lambda fb, p: gl.draw_arrays(fb, gl.State(), p, 0x0001, 0, 3, attribs=np.zeros((3, 4))),
     "primitive mode"),
    (lambda fb, p: gl.draw_arrays(fb, gl.State(), p, gl.TRIANGLES, 0, 6, attribs=np.zeros((3, 4))),
     "only 3 rows"),
    (lambda fb, p: gl.draw_elements(fb, gl.State(), p, gl.TRIANGLES, np.array([0, -1, 2])),
     "negative index"),
    (lambda fb, p: gl.State(depth_func=0x1234), "depth_func"),
    (lambda fb, p: gl.Program(vertex=vs_clip, fragment=fs_inputs, n_vs_out=2,
                              interpolation=(gl.FLAT,)), "2, one per fragment-input"),
    (lambda fb, p: gl.Program(vertex=lambda *a: None, fragment=fs_inputs), "not a numba"),
    (lambda fb, p: gl.Framebuffer(4, 4, colors=[np.zeros((3, 4, 4), np.uint8)]), r"expected \(4, 4"),
])
def test_user_errors(call, message):
    fb = gl.Framebuffer(4, 4)
    with pytest.raises(UserError, match=message):
        call(fb, program(0, fs_uniforms))


def test_viewport_limits_the_pixels_written():
    fb = count_fb(16)
    rows = np.array([window_to_clip(x, y, 8) for x, y in ((-40, -40), (80, -40), (-40, 80))])
    gl.draw_arrays(fb, gl.State(viewport=(4, 2, 8, 8), **COUNT_STATE), program(0, fs_uniforms),
                   gl.TRIANGLES, 0, 3, attribs=rows, uniforms=ONES)
    expected = np.zeros((16, 16), np.float32)
    expected[2:10, 4:12] = 1
    assert np.array_equal(fb.color[0][..., 0], expected)
