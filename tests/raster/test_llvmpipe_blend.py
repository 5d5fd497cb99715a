"""Cross-check of blending against Mesa llvmpipe (GL 4.3 §17.3.8 blending, §2.3.4
eq. 2.3 float to UNORM8, §10.5 instance-major order, §2.1 per-pixel primitive
order, §17.4.1 per-draw-buffer blend enables).

Seeded translucent triangles are drawn instanced (each instance moved and
recoloured from gl_InstanceID) with SRC_ALPHA, ONE_MINUS_SRC_ALPHA over a
coloured clear, so every pixel blends many layers in submission order. Two
draw buffers, RGBA8 and RGBA32F, both blended; then a second draw with
blending enabled on buffer 1 only (glEnablei). RGBA8 must stay within one
UNORM8 step of llvmpipe (which blends unorm8 targets in 8-bit integers), and
the float target within 1/255.
"""

import numba
import numpy as np
import pytest

import gltwin
from refrender import raster as gl

pytestmark = pytest.mark.llvmpipe

SIZE = 64
SEED = 1738
INSTANCES = 6
SHIFT = np.float32(0.125)        # clip-space x offset per instance
FADE = np.float32(0.0625)        # alpha reduction per instance


def translucent_triangles(rng, n):
    """(3n, 8) rows: clip xyzw (w = 1) and colour with alpha in [0.2, 0.9]."""
    xy = rng.uniform(-1.2, 0.6, size=(n, 1, 2)) + rng.uniform(-0.5, 0.5, size=(n, 3, 2))
    clip = np.concatenate([xy, np.zeros((n, 3, 1)), np.ones((n, 3, 1))], 2)
    rgb = rng.uniform(0.0, 1.0, size=(n, 3, 3))
    alpha = rng.uniform(0.2, 0.9, size=(n, 3, 1))
    return np.concatenate([clip, rgb, alpha], 2).reshape(-1, 8).astype(np.float32)


@numba.njit(cache=True)
def instanced_vs(attribs, vertex_id, instance_id, uniforms, textures, out):
    k = np.float32(instance_id)
    out[0] = attribs[vertex_id, 0] + k * SHIFT
    out[1] = attribs[vertex_id, 1]
    out[2] = attribs[vertex_id, 2]
    out[3] = attribs[vertex_id, 3]
    out[4] = attribs[vertex_id, 4]
    out[5] = attribs[vertex_id, 5]
    out[6] = attribs[vertex_id, 6]
    out[7] = attribs[vertex_id, 7] - k * FADE


@numba.njit(cache=True)
def two_targets_fs(frag_coord, inputs, front_facing, uniforms, textures, out):
    for i in range(4):
        out[0, i] = inputs[i]
        out[1, i] = inputs[i]
    return True


GL_VS = """#version 430
layout(location = 0) in vec4 position;
layout(location = 1) in vec4 colour;
out vec4 v_colour;
void main() {
    float k = float(gl_InstanceID);
    gl_Position = vec4(position.x + k * 0.125, position.yzw);
    v_colour = vec4(colour.rgb, colour.a - k * 0.0625);
}
"""
GL_FS = """#version 430
in vec4 v_colour;
layout(location = 0) out vec4 o_unorm;
layout(location = 1) out vec4 o_float;
void main() { o_unorm = v_colour; o_float = v_colour; }
"""
COLORS = [gl.RGBA8, gl.RGBA32F]


def blend_both(twin, attribs, draws, clear):
    """Run the draws [(State, instance_count)] in both pipelines over `clear`; return
    (our colours, GL colours, pixels blended at least once)."""
    ours, theirs = twin.framebuffer_pair(SIZE, SIZE, colors=COLORS, color=clear)
    prog = gl.Program(vertex=instanced_vs, fragment=two_targets_fs, n_vs_out=4, n_outputs=2)
    gl_prog = twin.program(GL_VS, GL_FS)
    for state, instances in draws:
        gl.draw_arrays(ours, state, prog, gl.TRIANGLES, 0, len(attribs), attribs=attribs,
                       instance_count=instances)
        twin.draw_arrays(theirs, state, gl_prog, gl.TRIANGLES, 0, len(attribs), attribs=attribs,
                         instance_count=instances)
    # how many layers were blended per pixel (llvmpipe's own count, for the printout)
    counter = twin.framebuffer(SIZE, SIZE, colors=[gl.RGBA32F], depth=None)
    counter.clear()
    count_fs = GL_FS.replace("o_unorm = v_colour; o_float = v_colour;",
                             "o_unorm = vec4(1.0); o_float = vec4(1.0);")
    twin.draw_arrays(counter, gl.State(blend=True, blend_src=gl.ONE, blend_dst=gl.ONE),
                     twin.program(GL_VS, count_fs), gl.TRIANGLES, 0, len(attribs),
                     attribs=attribs, instance_count=max(n for _, n in draws))
    layers = counter.color[0][..., 0]
    print(f"blend: up to {int(layers.max())} layers per pixel, mean {float(layers.mean()):.1f}")
    return [np.asarray(c) for c in ours.color], theirs.color, layers > 0


def check_within_one_step(label, our_colors, gl_colors, drawn):
    _, total, worst8, within8 = gltwin.compare(f"{label} RGBA8 (UNORM8 steps)",
                                               our_colors[0][drawn][:, None],
                                               gl_colors[0][drawn][:, None], 1)
    _, _, worst32, within32 = gltwin.compare(f"{label} RGBA32F (UNORM8 steps)",
                                             our_colors[1][drawn][:, None] * 255.0,
                                             gl_colors[1][drawn][:, None] * 255.0, 1)
    assert within8 == total, f"{label}: RGBA8 blend differs by {worst8} steps"
    assert within32 == total, f"{label}: RGBA32F blend differs by {worst32 / 255.0}"


def test_alpha_blend_layers_and_instances(twin):
    rng = np.random.default_rng(SEED)
    attribs = translucent_triangles(rng, 60)
    over = dict(blend_src=gl.SRC_ALPHA, blend_dst=gl.ONE_MINUS_SRC_ALPHA)
    draws = [(gl.State(blend=True, **over), INSTANCES),
             (gl.State(blend=[False, True], **over), 2)]
    ours, theirs, drawn = blend_both(twin, attribs, draws, (0.2, 0.3, 0.5, 1.0))
    check_within_one_step("blend", ours, theirs, drawn)


# Other factors and equations of tables 17.1 / 17.2 (the scene needs only the first kind;
# these keep refrender's 8-bit path honest for the rest).
OTHER_BLENDS = {
    "ONE, ONE_MINUS_SRC_ALPHA": (gl.ONE, gl.ONE_MINUS_SRC_ALPHA, gl.FUNC_ADD),
    "DST_COLOR, ZERO": (gl.DST_COLOR, gl.ZERO, gl.FUNC_ADD),
    "SRC_COLOR, ONE_MINUS_SRC_COLOR": (gl.SRC_COLOR, gl.ONE_MINUS_SRC_COLOR, gl.FUNC_ADD),
    "DST_ALPHA, ONE_MINUS_DST_ALPHA": (gl.DST_ALPHA, gl.ONE_MINUS_DST_ALPHA, gl.FUNC_ADD),
    "ONE_MINUS_DST_COLOR, ONE": (gl.ONE_MINUS_DST_COLOR, gl.ONE, gl.FUNC_ADD),
    "SRC_ALPHA, ONE, FUNC_SUBTRACT": (gl.SRC_ALPHA, gl.ONE, gl.FUNC_SUBTRACT),
    "ONE, SRC_ALPHA, FUNC_REVERSE_SUBTRACT": (gl.ONE, gl.SRC_ALPHA, gl.FUNC_REVERSE_SUBTRACT),
    "MIN": (gl.ONE, gl.ONE, gl.MIN),
    "MAX": (gl.ONE, gl.ONE, gl.MAX),
}


@pytest.mark.parametrize("case", list(OTHER_BLENDS))
def test_other_blend_functions(twin, case):
    src, dst, equation = OTHER_BLENDS[case]
    rng = np.random.default_rng(SEED + 1)
    attribs = translucent_triangles(rng, 40)
    state = gl.State(blend=True, blend_src=src, blend_dst=dst, blend_equation=equation)
    ours, theirs, drawn = blend_both(twin, attribs, [(state, 3)], (0.2, 0.3, 0.5, 0.6))
    check_within_one_step(case, ours, theirs, drawn)
