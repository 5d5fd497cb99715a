"""Cross-check of attribute interpolation against Mesa llvmpipe (GL 4.3 §14.6.1
eq. 14.9 and 14.10, §13.4 flat shading and provoking vertex, GLSL 4.30 §4.5
smooth / noperspective / flat, §15.2.2 gl_FragCoord, §17.4.1 several draw buffers).

Seeded perspective triangles with strongly varying w (some clipped at the near
plane) carry one random colour per vertex, written through five draw buffers:
smooth, noperspective and flat into RGBA8, smooth again into RGBA32F (no
clamping, no rounding) and gl_FragCoord into RGBA32F. Colours must agree within
one UNORM8 step (1/255 for the float target too); coverage must be identical.
"""

import numba
import numpy as np
import pytest

import gltwin
from refrender import raster as gl

pytestmark = pytest.mark.llvmpipe

SIZE = 64
SEED = 1443
STEP = 1.0 / 255.0


def coloured_triangles(rng, n):
    """(3n, 8) rows of clip position and colour: eye-space triangles in a frustum."""
    near, far = 0.25, 30.0
    proj = np.array([[1, 0, 0, 0], [0, 1, 0, 0],
                     [0, 0, -(far + near) / (far - near), -2 * far * near / (far - near)],
                     [0, 0, -1, 0]])
    eye = np.ones((n, 3, 4))
    # one vertex near, one far: w varies up to 100x across a triangle
    eye[..., 2] = -np.stack([rng.uniform(0.1, 1.0, n), rng.uniform(2.0, 25.0, n),
                             rng.uniform(0.5, 10.0, n)], 1)
    eye[..., 0:2] = rng.uniform(-1.2, 1.2, size=(n, 3, 2)) * -eye[..., 2:3]
    clip = eye @ proj.T
    colour = rng.uniform(0.0, 1.0, size=(n, 3, 4))
    return np.concatenate([clip, colour], 2).reshape(-1, 8).astype(np.float32)


@numba.njit(cache=True)
def three_qualifier_vs(attribs, vertex_id, instance_id, uniforms, textures, out):
    for i in range(4):
        out[i] = attribs[vertex_id, i]
    for i in range(4):
        c = attribs[vertex_id, 4 + i]
        out[4 + i] = c          # smooth
        out[8 + i] = c          # noperspective
        out[12 + i] = c         # flat


@numba.njit(cache=True)
def five_outputs_fs(frag_coord, inputs, front_facing, uniforms, textures, out):
    for i in range(4):
        out[0, i] = inputs[i]
        out[1, i] = inputs[4 + i]
        out[2, i] = inputs[8 + i]
        out[3, i] = inputs[i]
        out[4, i] = frag_coord[i]
    return True


GL_VS = """#version 430
layout(location = 0) in vec4 position;
layout(location = 1) in vec4 colour;
smooth out vec4 v_smooth;
noperspective out vec4 v_linear;
flat out vec4 v_flat;
void main() {
    gl_Position = position;
    v_smooth = colour;
    v_linear = colour;
    v_flat = colour;
}
"""
GL_FS = """#version 430
smooth in vec4 v_smooth;
noperspective in vec4 v_linear;
flat in vec4 v_flat;
layout(location = 0) out vec4 o_smooth;
layout(location = 1) out vec4 o_linear;
layout(location = 2) out vec4 o_flat;
layout(location = 3) out vec4 o_smooth_float;
layout(location = 4) out vec4 o_frag_coord;
void main() {
    o_smooth = v_smooth;
    o_linear = v_linear;
    o_flat = v_flat;
    o_smooth_float = v_smooth;
    o_frag_coord = gl_FragCoord;
}
"""
COLORS = [gl.RGBA8, gl.RGBA8, gl.RGBA8, gl.RGBA32F, gl.RGBA32F]
NAMES = ["smooth RGBA8", "noperspective RGBA8", "flat RGBA8", "smooth RGBA32F"]


def draw_both(twin, state, mode, attribs, indices=None):
    ours, theirs = twin.framebuffer_pair(SIZE, SIZE, colors=COLORS)
    prog = gl.Program(vertex=three_qualifier_vs, fragment=five_outputs_fs, n_vs_out=12,
                      interpolation=(gl.SMOOTH,) * 4 + (gl.NOPERSPECTIVE,) * 4 + (gl.FLAT,) * 4,
                      n_outputs=5)
    gl_prog = twin.program(GL_VS, GL_FS)
    if indices is None:
        gl.draw_arrays(ours, state, prog, mode, 0, len(attribs), attribs=attribs)
        twin.draw_arrays(theirs, state, gl_prog, mode, 0, len(attribs), attribs=attribs)
    else:
        gl.draw_elements(ours, state, prog, mode, indices, attribs=attribs)
        twin.draw_elements(theirs, state, gl_prog, mode, indices, attribs=attribs)
    return [np.asarray(c) for c in ours.color], theirs.color


def check(label, ours, theirs):
    covered = theirs[4][..., 3] > 0      # gl_FragCoord.w = 1/w_c > 0 where drawn
    assert np.array_equal(covered, ours[4][..., 3] > 0), f"{label}: coverage differs"
    print(f"{label}: {int(covered.sum())} pixels drawn")
    failures = []
    for i, name in enumerate(NAMES):
        scale = 1.0 if ours[i].dtype == np.uint8 else 255.0   # compare in UNORM8 steps
        _, total, worst, within = gltwin.compare(f"{label}: {name} (UNORM8 steps)",
                                                 ours[i][covered][:, None] * scale,
                                                 theirs[i][covered][:, None] * scale, 1)
        if within != total:
            failures.append(f"{name} differs by up to {worst} UNORM8 steps")
    frag_ours, frag_gl = ours[4][covered], theirs[4][covered]
    gltwin.compare(f"{label}: gl_FragCoord.xy", frag_ours[:, None, :2], frag_gl[:, None, :2])
    gltwin.compare(f"{label}: gl_FragCoord.z", frag_ours[:, 2], frag_gl[:, 2], 1e-6)
    rel_w = np.abs(frag_ours[:, 3] - frag_gl[:, 3]) / frag_gl[:, 3]
    print(f"{label}: gl_FragCoord.w worst relative difference {float(rel_w.max()):.3g}")
    assert not failures, f"{label}: " + "; ".join(failures)
    assert np.array_equal(frag_ours[:, :2], frag_gl[:, :2]), "gl_FragCoord.xy differs"


def test_smooth_noperspective_flat_triangles(twin):
    rng = np.random.default_rng(SEED)
    ours, theirs = draw_both(twin, gl.State(), gl.TRIANGLES, coloured_triangles(rng, 160))
    check("triangles, last vertex", ours, theirs)


def test_indexed_strip_first_vertex_convention(twin):
    """A strip with the first-vertex convention: flat values come from vertex i of
    triangle i (table 13.2), the odd triangles' order is (i+1, i, i+2) (§10.1.6)."""
    rng = np.random.default_rng(SEED + 1)
    attribs = coloured_triangles(rng, 40)
    indices = rng.permutation(len(attribs))[:90].astype(np.uint32)
    state = gl.State(provoking_vertex=gl.FIRST_VERTEX_CONVENTION)
    ours, theirs = draw_both(twin, state, gl.TRIANGLE_STRIP, attribs, indices)
    check("indexed strip, first vertex", ours, theirs)


@numba.njit(cache=True)
def facing_discard_fs(frag_coord, inputs, front_facing, uniforms, textures, out):
    # discard every third pixel on a diagonal pattern (§15.2: discard drops the fragment)
    if (np.int64(frag_coord[0]) + np.int64(frag_coord[1])) % 3 == 0:
        return False
    out[0, 0] = np.float32(1.0) if front_facing else np.float32(0.0)
    out[0, 1] = inputs[0]
    out[0, 2] = np.float32(0.0) if front_facing else np.float32(1.0)
    out[0, 3] = np.float32(1.0)
    return True


GL_FACING_FS = """#version 430
smooth in vec4 v_colour;
layout(location = 0) out vec4 frag;
void main() {
    if ((int(gl_FragCoord.x) + int(gl_FragCoord.y)) % 3 == 0)
        discard;
    frag = vec4(gl_FrontFacing ? 1.0 : 0.0, v_colour.r, gl_FrontFacing ? 0.0 : 1.0, 1.0);
}
"""


@pytest.mark.parametrize("front_face", [gl.CCW, gl.CW])
def test_front_facing_and_discard(twin, front_face):
    """gl_FrontFacing from the snapped signed area and glFrontFace (§14.6.1, eq. 14.8),
    for both windings, some triangles clipped; plus discard."""
    rng = np.random.default_rng(SEED + 2)
    attribs = coloured_triangles(rng, 120)
    state = gl.State(front_face=front_face)
    ours, theirs = twin.framebuffer_pair(SIZE, SIZE)
    prog = gl.Program(vertex=gltwin.pass_through_vs, fragment=facing_discard_fs, n_vs_out=4)
    gl.draw_arrays(ours, state, prog, gl.TRIANGLES, 0, len(attribs), attribs=attribs)
    twin.draw_arrays(theirs, state, twin.program(gltwin.pass_through_glsl()[0], GL_FACING_FS),
                     gl.TRIANGLES, 0, len(attribs), attribs=attribs)
    our_img, gl_img = np.asarray(ours.color[0]), theirs.color[0]
    drawn = gl_img[..., 3] > 0
    label = f"front face {'CCW' if front_face == gl.CCW else 'CW'}"
    print(f"{label}: {int(drawn.sum())} pixels drawn, {int((gl_img[..., 0] == 255).sum())} "
          "front-facing in llvmpipe")
    assert np.array_equal(drawn, our_img[..., 3] > 0), f"{label}: drawn/discarded pixels differ"
    _, total, worst, within = gltwin.compare(f"{label}: facing + smooth RGBA8",
                                             our_img[drawn][:, None], gl_img[drawn][:, None], 1)
    assert np.array_equal(our_img[..., 0], gl_img[..., 0]), f"{label}: gl_FrontFacing differs"
    assert within == total, f"{label}: colours differ by {worst} steps"
