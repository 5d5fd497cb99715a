"""Cross-check of clipped primitives at sizes and viewports where rounding differs
(GL 4.3 §13.5 clipping, §13.6.1 viewport transform, §14.6.1 rasterization and
interpolation, §17.3.6 depth, §11.3 geometry shaders), demanding **bit-identical**
results against Mesa llvmpipe.

Why these sizes: the viewport transform is x_w = (p_x / 2) x_d + o_x. When p_x / 2 is
a power of two the product is exact, so a fused and an unfused multiply-add give the
same float32; at 48, 80, 96, 100, 333 x 47 or 800 px (and off-centre viewports) they
do not, and a pipeline that transforms a vertex the wrong way differs in the last
bits of x_w, y_w, z_w, hence of depth, of every interpolated output and sometimes of
coverage. llvmpipe fuses the vertex shader's own vertices (draw_llvm.c), keeps them
for the original corners of a clipped polygon, and uses a separate multiply and add
for the vertices its clipper makes and for geometry-shader output (docs/semantics.md,
"Clipping, divide, viewport"). The 64 px cross-checks elsewhere cannot see any of this.

Each case draws triangles clipped by each of the six planes alone, by pairs and
triples of planes (edges and corners of the frustum), and triangles with vertices
lying exactly on a clip plane, with smooth, noperspective and flat outputs and
gl_FragCoord written to RGBA32F targets (every bit visible), one smooth output to
RGBA8, and a DEPTH24 or DEPTH32F buffer with the depth test on. Every attachment and
the depth buffer must be identical to llvmpipe's, byte for byte. The geometry-shader
case expands points into quads that cross the planes.
"""

import itertools

import numba
import numpy as np
import pytest

import gltwin
from refrender import raster as gl

pytestmark = pytest.mark.llvmpipe

SEED = 8080
# (framebuffer width, height, viewport or None for the whole framebuffer)
SIZES = [(48, 48, None), (80, 80, None), (96, 96, None), (100, 100, None), (333, 47, None),
         (800, 800, None), (100, 100, (7, 13, 61, 45))]
SIZE_IDS = [f"{w}x{h}" + ("" if vp is None else "-viewport" + "_".join(map(str, vp)))
            for w, h, vp in SIZES]
DEPTHS = {"DEPTH24": gl.DEPTH_COMPONENT24, "DEPTH32F": gl.DEPTH_COMPONENT32F}
# clip planes as (axis, sign): x > w is (0, +1), x < -w is (0, -1), ...
PLANES = [(axis, sign) for axis in range(3) for sign in (1, -1)]


def clipped_triangles(rng, per_set=24):
    """(3n, 16) float32 rows: clip position, then 12 output floats per vertex.

    Sets: every plane alone, every pair of planes on different axes (frustum edges),
    every triple (corners), none (inside), and triangles with corners exactly on a plane."""
    sets = [()] + [(p,) for p in PLANES]
    sets += [c for c in itertools.combinations(PLANES, 2) if c[0][0] != c[1][0]]
    sets += [c for c in itertools.combinations(PLANES, 3) if len({p[0] for p in c}) == 3]
    tris = []
    for planes in sets:
        w = rng.uniform(0.5, 3.0, size=(per_set, 3))
        xyz = rng.uniform(-0.9, 0.9, size=(per_set, 3, 3))
        for axis, sign in planes:
            # one or two corners beyond this plane, by up to 1.5 w
            for t in range(per_set):
                out = rng.permutation(3)[:rng.integers(1, 3)]
                xyz[t, out, axis] = sign * rng.uniform(1.02, 2.5, size=len(out))
        tris.append(np.concatenate([xyz * w[..., None], w[..., None]], axis=2))
    # corners exactly on a plane (|x| = w, as the scene's sand vertices on the cube-face
    # borders): inside, so kept as original corners while the polygon is clipped elsewhere
    w = rng.uniform(0.5, 3.0, size=(per_set * 2, 3))
    xyz = rng.uniform(-1.6, 1.6, size=(per_set * 2, 3, 3))
    for t in range(per_set * 2):
        axis, sign = PLANES[t % 6]
        xyz[t, t % 3, axis] = sign
    tris.append(np.concatenate([xyz * w[..., None], w[..., None]], axis=2))
    clip = np.concatenate(tris).astype(np.float32)
    outputs = rng.uniform(-2.0, 2.0, size=(len(clip), 3, 12)).astype(np.float32)
    return np.concatenate([clip, outputs], axis=2).reshape(-1, 16)


@numba.njit(cache=True)
def qualifiers_vs(attribs, vertex_id, instance_id, uniforms, textures, out):
    for i in range(16):
        out[i] = attribs[vertex_id, i]


@numba.njit(cache=True)
def qualifiers_fs(frag_coord, inputs, front_facing, uniforms, textures, out):
    for i in range(4):
        out[0, i] = inputs[i]          # smooth
        out[1, i] = inputs[4 + i]      # noperspective
        out[2, i] = inputs[8 + i]      # flat
        out[3, i] = frag_coord[i]
        out[4, i] = inputs[i] * np.float32(0.25) + np.float32(0.5)   # smooth, into RGBA8
    return True


GL_VS = """#version 430
layout(location = 0) in vec4 position;
layout(location = 1) in vec4 a_smooth;
layout(location = 2) in vec4 a_linear;
layout(location = 3) in vec4 a_flat;
smooth out vec4 v_smooth;
noperspective out vec4 v_linear;
flat out vec4 v_flat;
void main() { gl_Position = position; v_smooth = a_smooth; v_linear = a_linear; v_flat = a_flat; }
"""
GL_FS = """#version 430
smooth in vec4 v_smooth;
noperspective in vec4 v_linear;
flat in vec4 v_flat;
layout(location = 0) out vec4 o_smooth;
layout(location = 1) out vec4 o_linear;
layout(location = 2) out vec4 o_flat;
layout(location = 3) out vec4 o_frag_coord;
layout(location = 4) out vec4 o_unorm;
void main() {
    o_smooth = v_smooth; o_linear = v_linear; o_flat = v_flat; o_frag_coord = gl_FragCoord;
    o_unorm = v_smooth * 0.25 + 0.5;
}
"""
COLORS = [gl.RGBA32F, gl.RGBA32F, gl.RGBA32F, gl.RGBA32F, gl.RGBA8]
NAMES = ["smooth RGBA32F", "noperspective RGBA32F", "flat RGBA32F", "gl_FragCoord RGBA32F",
         "smooth RGBA8"]


def assert_identical(label, ours_fb, theirs_fb, names):
    """Every colour attachment and the depth buffer identical byte for byte (shares printed)."""
    failures = []
    pairs = list(zip(names, ours_fb.color, theirs_fb.color)) + [("depth", ours_fb.depth, theirs_fb.depth)]
    for name, ours, theirs in pairs:
        ours, theirs = np.ascontiguousarray(ours), np.ascontiguousarray(theirs)
        same = ours.view(np.uint8).reshape(ours.shape[0], ours.shape[1], -1) == \
            theirs.view(np.uint8).reshape(theirs.shape[0], theirs.shape[1], -1)
        per_pixel = same.all(axis=-1)
        share = float(per_pixel.mean())
        print(f"{label}: {name}: {100 * share:.3f}% of pixels bit-identical")
        if share < 1.0:
            y, x = np.argwhere(~per_pixel)[0]
            failures.append(f"{name}: {int((~per_pixel).sum())} pixels differ, first at window "
                            f"({x}, {y}): refrender {ours[y, x]!r} vs llvmpipe {theirs[y, x]!r}")
    assert not failures, f"{label}: " + "; ".join(failures)


@pytest.mark.parametrize("depth_name", list(DEPTHS))
@pytest.mark.parametrize("width,height,viewport", SIZES, ids=SIZE_IDS)
def test_clipped_triangles_bit_identical(twin, width, height, viewport, depth_name):
    attribs = clipped_triangles(np.random.default_rng(SEED))
    ours, theirs = twin.framebuffer_pair(width, height, colors=COLORS, depth=DEPTHS[depth_name])
    state = gl.State(viewport=viewport, depth_test=True, depth_func=gl.LESS)
    prog = gl.Program(qualifiers_vs, qualifiers_fs, n_vs_out=12,
                      interpolation=(gl.SMOOTH,) * 4 + (gl.NOPERSPECTIVE,) * 4 + (gl.FLAT,) * 4,
                      n_outputs=5)
    gl.draw_arrays(ours, state, prog, gl.TRIANGLES, 0, len(attribs), attribs=attribs)
    twin.draw_arrays(theirs, state, twin.program(GL_VS, GL_FS), gl.TRIANGLES, 0, len(attribs),
                     attribs=attribs)
    drawn = np.count_nonzero(theirs.color[3][..., 3] > 0)
    assert drawn > 0.2 * width * height, "the case must cover a good part of the target"
    assert_identical(f"{width}x{height} {viewport} {depth_name}", ours, theirs, NAMES)


# --- geometry shader: points expanded into quads that cross the clip planes -------------

F1 = np.float32(1.0)
F05 = np.float32(0.5)


@numba.njit(cache=True)
def point_vs(attribs, vertex_id, instance_id, uniforms, textures, out):
    for i in range(9):
        out[i] = attribs[vertex_id, i]


@numba.njit(cache=True)
def quad_gs(inp, uniforms, textures, out, ends):
    """A quad of half-size inp[8] * w around the point, corners BL, BR, TL, TR."""
    s = inp[8] * inp[3]
    k = 0
    for cy in (-F1, F1):
        for cx in (-F1, F1):
            out[k, 0] = inp[0] + cx * s
            out[k, 1] = inp[1] + cy * s
            out[k, 2] = inp[2]
            out[k, 3] = inp[3]
            out[k, 4] = (cx + F1) * F05
            out[k, 5] = (cy + F1) * F05
            out[k, 6] = inp[4]
            out[k, 7] = inp[5]
            k += 1
    ends[3] = True
    return 4


@numba.njit(cache=True)
def quad_fs(frag_coord, inputs, front_facing, uniforms, textures, out):
    for i in range(4):
        out[0, i] = inputs[i]
        out[1, i] = frag_coord[i]
    out[2, 0], out[2, 1], out[2, 2], out[2, 3] = inputs[0], inputs[1], inputs[2], F1
    return True


GS_VS = """#version 430
layout(location = 0) in vec4 position;
layout(location = 1) in vec4 colour;
layout(location = 2) in float half_size;
out vec4 v_colour;
out float v_size;
void main() { gl_Position = position; v_colour = colour; v_size = half_size; }
"""
GS_GS = """#version 430
layout(points) in;
layout(triangle_strip, max_vertices = 4) out;
in vec4 v_colour[];
in float v_size[];
out vec2 g_uv;
flat out vec2 g_flat;
void main() {
    float s = v_size[0] * gl_in[0].gl_Position.w;
    for (int j = 0; j < 2; j++) {
        for (int i = 0; i < 2; i++) {
            float cx = i == 0 ? -1.0 : 1.0, cy = j == 0 ? -1.0 : 1.0;
            gl_Position = gl_in[0].gl_Position + vec4(cx * s, cy * s, 0.0, 0.0);
            g_uv = vec2((cx + 1.0) * 0.5, (cy + 1.0) * 0.5);
            g_flat = v_colour[0].xy;
            EmitVertex();
        }
    }
    EndPrimitive();
}
"""
GS_FS = """#version 430
in vec2 g_uv;
flat in vec2 g_flat;
layout(location = 0) out vec4 o_varyings;
layout(location = 1) out vec4 o_frag_coord;
layout(location = 2) out vec4 o_unorm;
void main() { o_varyings = vec4(g_uv, g_flat); o_frag_coord = gl_FragCoord; o_unorm = vec4(g_uv, g_flat.x, 1.0); }
"""


def crossing_points(rng, n=600):
    """(n, 9): clip position (some beyond every plane, by up to 0.4 w), colour, half-size."""
    w = rng.uniform(0.5, 3.0, n)
    xy = rng.uniform(-1.4, 1.4, size=(n, 2)) * w[:, None]
    z = rng.uniform(-1.3, 1.3, n) * w
    colour = rng.uniform(0.0, 1.0, size=(n, 4))
    half = rng.uniform(0.01, 0.3, n)
    return np.concatenate([xy, z[:, None], w[:, None], colour, half[:, None]], 1).astype(np.float32)


@pytest.mark.parametrize("depth_name", list(DEPTHS))
@pytest.mark.parametrize("width,height,viewport", SIZES, ids=SIZE_IDS)
def test_geometry_shader_quads_bit_identical(twin, width, height, viewport, depth_name):
    points = crossing_points(np.random.default_rng(SEED + 1))
    ours, theirs = twin.framebuffer_pair(width, height, colors=[gl.RGBA32F, gl.RGBA32F, gl.RGBA8],
                                         depth=DEPTHS[depth_name])
    state = gl.State(viewport=viewport, depth_test=True, depth_func=gl.LESS)
    prog = gl.Program(point_vs, quad_fs, geometry=quad_gs, n_vs_out=5, n_gs_out=4, gs_max_vertices=4,
                      interpolation=(gl.SMOOTH, gl.SMOOTH, gl.FLAT, gl.FLAT), n_outputs=3)
    gl.draw_arrays(ours, state, prog, gl.POINTS, 0, len(points), attribs=points)
    twin.draw_arrays(theirs, state, twin.program(GS_VS, GS_FS, GS_GS), gl.POINTS, 0, len(points),
                     attribs=points)
    assert_identical(f"GS {width}x{height} {viewport} {depth_name}", ours, theirs,
                     ["uv + flat RGBA32F", "gl_FragCoord RGBA32F", "RGBA8"])
