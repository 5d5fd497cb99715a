"""Cross-check of the RG8 and SRGB8_ALPHA8 formats against Mesa llvmpipe, bit for bit
(GL 4.3 §8.21 base-format conversion RG -> (r, g, 0, 1), §8.24 sRGB texture decode, §17.3.9
sRGB encode with GL_FRAMEBUFFER_SRGB, §17.3.8 blending on linear values).

(a) Sampling: a full-screen quad on a 37 x 23 viewport whose fragment shader samples an RG8 or
    SRGB8_ALPHA8 texture at s = (x_pixel / 4 + 1/2) / w_t (every fourth pixel on a texel centre,
    the others a quarter, half and three quarters between two), t alike, with NEAREST and LINEAR,
    into an RGBA8 attachment; the bytes are compared. REPEAT on the 8 x 4 texture, CLAMP_TO_EDGE
    on the 5 x 3 one: NEAREST with REPEAT on a size that is not a power of two differs from
    llvmpipe on exact texel boundaries for every format, RGBA8 included (llvmpipe takes
    fract(s) * size, refrender floor(s * size) mod size: s = 1.4f on 5 texels gives texel 1 in
    llvmpipe, 2 here), a rule of the wrap modes, not of the formats, left as it is.
(b) Rendering: seeded translucent triangles drawn into an RG8 attachment and an SRGB8_ALPHA8
    attachment (GL_FRAMEBUFFER_SRGB enabled), first opaque (blending off), then blended
    SRC_ALPHA, ONE_MINUS_SRC_ALPHA over them; the stored bytes are compared. Also the decode of
    all 256 sRGB values (NEAREST at texel centres into RGBA32F, the float values compared) and the
    encode of 16,384 float values (including out-of-range ones).
All bit-identical on Mesa 22.3.6 (x86-64 with FMA; the sRGB encode uses the CPU's RSQRTPS, as
llvmpipe does, engine/approx.py).
"""

import numba
import numpy as np
import pytest

import gltwin
from refrender import raster as gl
from refrender.raster import formats
from test_llvmpipe_blend import GL_FS as GL_TWO_FS
from test_llvmpipe_blend import two_targets_fs
from shaders_for_tests import vs_clip as quad_vs       # gl_Position = the row (n_vs_out = 0)

pytestmark = pytest.mark.llvmpipe

SEED = 4242
WIDTH, HEIGHT = 37, 23
F05 = np.float32(0.5)
F025 = np.float32(0.25)

QUAD = np.array([[-1, -1, 0, 1], [1, -1, 0, 1], [-1, 1, 0, 1], [1, 1, 0, 1]], np.float32)

GL_QUAD_VS = """#version 430
layout(location = 0) in vec4 position;
void main() { gl_Position = position; }
"""
GL_SAMPLE_FS = """#version 430
layout(binding = 0) uniform sampler2D tex;
uniform float u[2];
layout(location = 0) out vec4 frag;
void main() {
    float s = ((gl_FragCoord.x - 0.5) * 0.25 + 0.5) * u[0];
    float t = ((gl_FragCoord.y - 0.5) * 0.25 + 0.5) * u[1];
    frag = texture(tex, vec2(s, t));
}
"""


@numba.njit(cache=True)
def sample_fs(frag_coord, inputs, front_facing, uniforms, textures, out):
    """The twin of GL_SAMPLE_FS: u[0], u[1] are 1 / w_t and 1 / h_t."""
    s = ((frag_coord[0] - F05) * F025 + F05) * uniforms[0]
    t = ((frag_coord[1] - F05) * F025 + F05) * uniforms[1]
    r, g, b, a = gl.texture_2d(textures[0], s, t)
    out[0, 0], out[0, 1], out[0, 2], out[0, 3] = r, g, b, a
    return True


def sample_both(twin, fmt, storage, filt, wrap):
    """The RGBA8 bytes of the sampling quad in both pipelines."""
    height, width = storage.shape[1:3]
    params = dict(min_filter=filt, mag_filter=filt, wrap_s=wrap, wrap_t=wrap)
    tex = gl.Texture(gl.TEXTURE_2D, width, height, internal_format=fmt, data=storage).set_parameters(**params)
    uniforms = np.array([np.float32(1) / np.float32(width), np.float32(1) / np.float32(height)], np.float32)
    ours, theirs = twin.framebuffer_pair(WIDTH, HEIGHT, colors=[gl.RGBA8])
    prog = gl.Program(vertex=quad_vs, fragment=sample_fs, n_vs_out=0, n_outputs=1)
    gl.draw_arrays(ours, gl.State(), prog, gl.TRIANGLE_STRIP, 0, 4, attribs=QUAD, uniforms=uniforms,
                   textures=(tex.handle(),))
    gl_tex = twin.texture(gl.TEXTURE_2D, storage, internal_format=fmt, **params)
    twin.draw_arrays(theirs, gl.State(), twin.program(GL_QUAD_VS, GL_SAMPLE_FS), gl.TRIANGLE_STRIP, 0, 4,
                     attribs=QUAD, uniforms=uniforms, textures=(gl_tex,))
    gl_tex.tex.release()
    return np.asarray(ours.color[0]), theirs.color[0]


CASES_A = [(fmt, filt, size) for fmt in ("RG8", "SRGB8_ALPHA8") for filt in (gl.NEAREST, gl.LINEAR)
           for size in ((8, 4), (5, 3))]


@pytest.mark.parametrize("fmt,filt,size", CASES_A)
def test_sampling_matches_llvmpipe(twin, fmt, filt, size):
    rng = np.random.default_rng([SEED, CASES_A.index((fmt, filt, size))])
    f = formats.BY_ENUM[getattr(gl, fmt)]
    storage = rng.integers(0, 256, (1, size[1], size[0], f.channels), dtype=np.uint8)
    wrap = gl.REPEAT if size == (8, 4) else gl.CLAMP_TO_EDGE
    mine, theirs = sample_both(twin, f.gl_enum, storage, filt, wrap)
    exact, total, worst, _ = gltwin.compare(f"sample {fmt} filter {filt:#x} {size}", mine, theirs)
    assert exact == total, f"{fmt}: {total - exact} pixels differ from llvmpipe, worst {worst} steps"
    if fmt == "RG8":
        assert np.all(mine[..., 2] == 0) and np.all(mine[..., 3] == 255)     # (r, g, 0, 1)


def test_srgb_decode_table_matches_llvmpipe(twin):
    """All 256 sRGB values at texel centres (NEAREST) into RGBA32F: formats.SRGB8_TO_LINEAR exactly."""
    from gltwin_textures import gl_sample
    storage = np.zeros((1, 1, 256, 4), np.uint8)
    storage[0, 0, :, 0] = np.arange(256)
    storage[0, 0, :, 1] = np.arange(256)[::-1]
    storage[0, 0, :, 2] = np.arange(256)
    storage[0, 0, :, 3] = np.arange(256)
    coords = np.stack([(np.arange(256) + 0.5) / 256, np.full(256, 0.5)], 1).astype(np.float32)
    params = dict(min_filter=gl.NEAREST, mag_filter=gl.NEAREST)
    theirs = gl_sample(twin, gl.TEXTURE_2D, storage, params, coords, internal_format=gl.SRGB8_ALPHA8)
    tex = gl.Texture(gl.TEXTURE_2D, 256, 1, internal_format=gl.SRGB8_ALPHA8, data=storage).set_parameters(**params)
    mine = gl.sample(tex, coords)
    assert np.array_equal(theirs[:, 0], formats.SRGB8_TO_LINEAR)
    assert np.array_equal(mine, theirs)


GL_COPY_FS = """#version 430
layout(binding = 0) uniform sampler2D values;
layout(location = 0) out vec4 frag;
void main() { frag = texelFetch(values, ivec2(gl_FragCoord.xy), 0); }
"""


@numba.njit(cache=True)
def copy_fs(frag_coord, inputs, front_facing, uniforms, textures, out):
    """The twin of GL_COPY_FS: the RGBA32F texel under the pixel, unchanged."""
    r, g, b, a = gl.texel_fetch_2d(textures[0], np.int64(frag_coord[0]), np.int64(frag_coord[1]))
    out[0, 0], out[0, 1], out[0, 2], out[0, 3] = r, g, b, a
    return True


def test_srgb_encode_matches_llvmpipe(twin):
    """16,384 float values, from -0.1 to 1.1 and a ramp over [0, 1], written to SRGB8_ALPHA8 with
    FRAMEBUFFER_SRGB (no blending): the same bytes (fragment_ops.linear_to_srgb8), and the stored
    byte's distance from 255 times the exact curve (eq. 17.1), rounding included, stays within
    0.65 (measured 0.641; llvmpipe's source states 0.6)."""
    rng = np.random.default_rng([SEED, 1])
    w, h = 256, 64
    n = w * h
    ramp = np.linspace(0, 1, n // 2, dtype=np.float32)
    values = np.concatenate([ramp, rng.uniform(-0.1, 1.1, n - n // 2).astype(np.float32)])
    src = np.stack([values, values[::-1], rng.uniform(0, 1, n), rng.uniform(0, 1, n)], 1).astype(np.float32)
    storage = src.reshape(1, h, w, 4)
    state = gl.State(framebuffer_srgb=True)
    ours, theirs = twin.framebuffer_pair(w, h, colors=[gl.SRGB8_ALPHA8])
    tex = gl.Texture(gl.TEXTURE_2D, w, h, internal_format=gl.RGBA32F, data=storage)
    tex.set_parameters(min_filter=gl.NEAREST, mag_filter=gl.NEAREST)
    gl.draw_arrays(ours, state, gl.Program(vertex=quad_vs, fragment=copy_fs, n_vs_out=0, n_outputs=1),
                   gl.TRIANGLE_STRIP, 0, 4, attribs=QUAD, textures=(tex.handle(),))
    gl_tex = twin.texture(gl.TEXTURE_2D, storage, min_filter=gl.NEAREST, mag_filter=gl.NEAREST)
    twin.draw_arrays(theirs, state, twin.program(GL_QUAD_VS, GL_COPY_FS), gl.TRIANGLE_STRIP, 0, 4,
                     attribs=QUAD, textures=(gl_tex,))
    mine = np.asarray(ours.color[0])
    exact, total, worst, _ = gltwin.compare("sRGB encode", mine, theirs.color[0])
    assert exact == total, f"sRGB encode: {total - exact} pixels differ from llvmpipe, worst {worst}"
    c = np.clip(ramp.astype(np.float64), 0, 1)
    curve = np.where(c < 0.0031308, 12.92 * c, 1.055 * c ** (1 / 2.4) - 0.055) * 255
    error = np.abs(mine.reshape(-1, 4)[: n // 2, 0] - curve).max()
    print(f"sRGB encode: worst {error:.3f} steps from the exact curve (eq. 17.1)")
    assert error <= 0.65


# ---- (b) rendering into RG8 and SRGB8_ALPHA8 ----

# the vertex shader is gltwin.pass_through_vs (position, colour), the fragment shader the blend
# cross-check's, writing the colour to outputs 0 and 1
GL_TRI_VS = gltwin.pass_through_glsl()[0].replace("smooth out vec4 v_colour", "out vec4 v_colour")


def triangles(rng, n, alpha):
    """(3n, 8) rows: clip xyzw and a colour (r, g, b in [-0.1, 1.1], alpha in `alpha`)."""
    xy = rng.uniform(-1.2, 0.8, size=(n, 1, 2)) + rng.uniform(-0.6, 0.6, size=(n, 3, 2))
    clip = np.concatenate([xy, np.zeros((n, 3, 1)), np.ones((n, 3, 1))], 2)
    rgb = rng.uniform(-0.1, 1.1, size=(n, 3, 3))
    a = rng.uniform(*alpha, size=(n, 3, 1))
    return np.concatenate([clip, rgb, a], 2).reshape(-1, 8).astype(np.float32)


@pytest.mark.parametrize("colors", [[gl.SRGB8_ALPHA8, gl.RG8], [gl.RG8, gl.SRGB8_ALPHA8]])
def test_rendering_matches_llvmpipe(twin, colors):
    """RG8 takes R and G; SRGB8_ALPHA8 with FRAMEBUFFER_SRGB encodes, and blends on linear values."""
    rng = np.random.default_rng([SEED, 2, colors[0]])
    clear = (0.3, 0.6, 0.1, 0.5)
    ours, theirs = twin.framebuffer_pair(WIDTH, HEIGHT, colors=colors, color=clear, framebuffer_srgb=True)
    prog = gl.Program(vertex=gltwin.pass_through_vs, fragment=two_targets_fs, n_vs_out=4, n_outputs=2)
    gl_prog = twin.program(GL_TRI_VS, GL_TWO_FS)
    over = dict(blend_src=gl.SRC_ALPHA, blend_dst=gl.ONE_MINUS_SRC_ALPHA)
    draws = [("opaque", gl.State(framebuffer_srgb=True), triangles(rng, 12, (0.0, 1.0))),
             ("blended", gl.State(framebuffer_srgb=True, blend=True, **over), triangles(rng, 40, (0.2, 0.9)))]
    for label, state, attribs in draws:
        gl.draw_arrays(ours, state, prog, gl.TRIANGLES, 0, len(attribs), attribs=attribs)
        twin.draw_arrays(theirs, state, gl_prog, gl.TRIANGLES, 0, len(attribs), attribs=attribs)
        for i, fmt in enumerate(colors):
            mine, gl_bytes = np.asarray(ours.color[i]), theirs.color[i]
            name = formats.BY_ENUM[fmt].name
            exact, total, worst, _ = gltwin.compare(f"after the {label} draw: {name}", mine, gl_bytes)
            assert exact == total, f"{label} {name}: {total - exact} pixels differ from llvmpipe, worst {worst}"


def test_srgb_attachment_without_framebuffer_srgb_is_rgba8(twin):
    """FRAMEBUFFER_SRGB disabled: an SRGB8_ALPHA8 attachment takes the bytes an RGBA8 one would
    (no encode, 8-bit blending), as GL says (§17.3.9) and llvmpipe does."""
    rng = np.random.default_rng([SEED, 3])
    ours, theirs = twin.framebuffer_pair(WIDTH, HEIGHT, colors=[gl.SRGB8_ALPHA8, gl.RGBA8], color=(0.3, 0.6, 0.1, 0.5))
    attribs = triangles(rng, 30, (0.2, 0.9))
    state = gl.State(blend=True, blend_src=gl.SRC_ALPHA, blend_dst=gl.ONE_MINUS_SRC_ALPHA)
    gl.draw_arrays(ours, state, gl.Program(vertex=gltwin.pass_through_vs, fragment=two_targets_fs, n_vs_out=4, n_outputs=2),
                   gl.TRIANGLES, 0, len(attribs), attribs=attribs)
    twin.draw_arrays(theirs, state, twin.program(GL_TRI_VS, GL_TWO_FS), gl.TRIANGLES, 0, len(attribs),
                     attribs=attribs)
    assert np.array_equal(ours.color[0], ours.color[1])
    exact, total, worst, _ = gltwin.compare("SRGB8_ALPHA8 without FRAMEBUFFER_SRGB", np.asarray(ours.color[0]),
                                            theirs.color[0])
    assert exact == total


def test_srgb_clear_matches_llvmpipe(twin):
    """glClear of an SRGB8_ALPHA8 attachment with FRAMEBUFFER_SRGB: llvmpipe encodes the clear
    colour on the CPU (Mesa's util_format_linear_float_to_srgb_8unorm, formats.clear_srgb8), not
    with the shader's encode; 2,048 values over every bucket of its table, and out-of-range ones."""
    rng = np.random.default_rng([SEED, 4])
    values = np.concatenate([np.geomspace(2.0 ** -14, 1.0, 1536), rng.uniform(-0.2, 1.2, 512)]).astype(np.float32)
    ours, theirs = twin.framebuffer_pair(1, 1, colors=[gl.SRGB8_ALPHA8])
    mine, gl_bytes = [], []
    for r, g in zip(values[::2], values[1::2]):
        for fb in (ours, theirs):
            fb.clear(color=(float(r), float(g), 0.5, float(r)), framebuffer_srgb=True)
        mine.append(np.asarray(ours.color[0])[0, 0].copy())
        gl_bytes.append(theirs.color[0][0, 0])
    exact, total, worst, _ = gltwin.compare("sRGB clears", np.array(mine)[:, None], np.array(gl_bytes)[:, None])
    assert exact == total
