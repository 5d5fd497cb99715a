"""Cross-check of the geometry stage against Mesa llvmpipe (GL 4.3 §11.3 geometry
shaders, points in and triangle_strip out with max_vertices; §10.1.6 strip
decomposition with the A/B vertex order; EmitVertex / EndPrimitive).

Seeded points (w from 1 to 3) each become a 4-vertex quad strip with a
different colour per corner, EndPrimitive, then a 3-vertex strip above it. The
corners are offset in clip space by size * w, so quads keep their pixel size
under perspective. Back faces are culled, so the strip's winding matters. Coverage must be identical and colours within one UNORM8 step.
"""

import numba
import numpy as np
import pytest

import gltwin
from refrender import raster as gl

pytestmark = pytest.mark.llvmpipe

SIZE = 64
SEED = 1103
F1 = np.float32(1.0)
F2 = np.float32(2.0)
F3 = np.float32(3.0)


def points(rng, n):
    """(n, 9) rows: clip position (w in [1, 3]), colour, half-size in NDC units."""
    w = rng.uniform(1.0, 3.0, n)
    xy = rng.uniform(-1.1, 1.1, size=(n, 2)) * w[:, None]
    z = rng.uniform(-0.5, 0.5, n) * w
    colour = rng.uniform(0.0, 1.0, size=(n, 4))
    size = rng.uniform(1.0, 10.0, n) / SIZE      # 0.5 to 5 pixels
    return np.concatenate([xy, z[:, None], w[:, None], colour, size[:, None]], 1).astype(np.float32)


@numba.njit(cache=True)
def point_vs(attribs, vertex_id, instance_id, uniforms, textures, out):
    for i in range(9):
        out[i] = attribs[vertex_id, i]


@numba.njit(cache=True)
def _emit(out, k, inp, dx, dy, r, g, b, a):
    out[k, 0] = inp[0] + dx
    out[k, 1] = inp[1] + dy
    out[k, 2] = inp[2]
    out[k, 3] = inp[3]
    out[k, 4], out[k, 5], out[k, 6], out[k, 7] = r, g, b, a


@numba.njit(cache=True)
def quad_and_triangle_gs(inp, uniforms, textures, out, ends):
    s = inp[8] * inp[3]
    r, g, b, a = inp[4], inp[5], inp[6], inp[7]
    _emit(out, 0, inp, -s, -s, r, g, b, a)
    _emit(out, 1, inp, s, -s, g, b, r, a)
    _emit(out, 2, inp, -s, s, b, r, g, a)
    _emit(out, 3, inp, s, s, F1 - r, F1 - g, F1 - b, F1 - a)
    ends[3] = True                                    # EndPrimitive()
    _emit(out, 4, inp, np.float32(0.0), F2 * s, a, a, a, a)
    _emit(out, 5, inp, s, F3 * s, a, a, a, a)
    _emit(out, 6, inp, -s, F3 * s, a, a, a, a)
    return 7


GL_VS = """#version 430
layout(location = 0) in vec4 position;
layout(location = 1) in vec4 colour;
layout(location = 2) in float half_size;
out vec4 v_colour;
out float v_size;
void main() { gl_Position = position; v_colour = colour; v_size = half_size; }
"""
GL_GS = """#version 430
layout(points) in;
layout(triangle_strip, max_vertices = 7) out;
in vec4 v_colour[];
in float v_size[];
out vec4 g_colour;
void emit(vec2 d, vec4 c) {
    vec4 p = gl_in[0].gl_Position;
    gl_Position = vec4(p.x + d.x, p.y + d.y, p.z, p.w);
    g_colour = c;
    EmitVertex();
}
void main() {
    float s = v_size[0] * gl_in[0].gl_Position.w;
    vec4 c = v_colour[0];
    emit(vec2(-s, -s), c);
    emit(vec2(s, -s), c.gbra);
    emit(vec2(-s, s), c.brga);
    emit(vec2(s, s), 1.0 - c);
    EndPrimitive();
    emit(vec2(0.0, 2.0 * s), c.aaaa);
    emit(vec2(s, 3.0 * s), c.aaaa);
    emit(vec2(-s, 3.0 * s), c.aaaa);
}
"""
GL_FS = """#version 430
in vec4 g_colour;
layout(location = 0) out vec4 frag;
void main() { frag = g_colour; }
"""


def test_points_to_strips(twin):
    rng = np.random.default_rng(SEED)
    attribs = points(rng, 150)
    # back faces culled: with the spec's A/B order every strip triangle here is
    # counter-clockwise, so a wrong decomposition would lose the odd triangles
    state = gl.State(cull_face=True)
    ours, theirs = twin.framebuffer_pair(SIZE, SIZE)
    prog = gl.Program(vertex=point_vs, geometry=quad_and_triangle_gs, fragment=gltwin.colour_fs,
                      n_vs_out=5, n_gs_out=4, gs_max_vertices=7)
    gl.draw_arrays(ours, state, prog, gl.POINTS, 0, len(attribs), attribs=attribs)
    gl_prog = twin.program(GL_VS, GL_FS, geometry=GL_GS)
    twin.draw_arrays(theirs, state, gl_prog, gl.POINTS, 0, len(attribs), attribs=attribs)

    our_img, gl_img = np.asarray(ours.color[0]), theirs.color[0]
    # (0, 0, 0, 0) is a possible colour too, so coverage comes from a second pass
    drawn_ours, drawn_gl = _coverage(twin, prog, gl_prog, attribs)
    assert np.array_equal(drawn_ours, drawn_gl), (
        f"coverage differs at {np.argwhere(drawn_ours != drawn_gl)[:8][:, ::-1].tolist()} (x, y)")
    print(f"geometry: {int(drawn_gl.sum())} pixels drawn")
    _, total, worst, within = gltwin.compare("geometry strips RGBA8 (UNORM8 steps)",
                                             our_img[drawn_gl][:, None], gl_img[drawn_gl][:, None], 1)
    assert within == total, f"colours differ by {worst} steps"


def _coverage(twin, prog, gl_prog, attribs):
    """Which pixels the strips cover: the same draw, every colour 0.5 (so every corner
    expression is 0.5 too), summed with ONE, ONE."""
    ones = attribs.copy()
    ones[:, 4:8] = 0.5
    state = gl.State(cull_face=True, blend=True, blend_src=gl.ONE, blend_dst=gl.ONE)
    ours, theirs = twin.framebuffer_pair(SIZE, SIZE)
    gl.draw_arrays(ours, state, prog, gl.POINTS, 0, len(ones), attribs=ones)
    twin.draw_arrays(theirs, state, gl_prog, gl.POINTS, 0, len(ones), attribs=ones)
    return np.asarray(ours.color[0])[..., 1] > 0, theirs.color[0][..., 1] > 0
