"""Each GLSL built-in of refrender/scene/shaders/glsl.py against Mesa llvmpipe, bit for bit.

GLSL 4.30 leaves the exact evaluation of a built-in to the implementation (§4.7.1), and
the natural formulas differ in the last bits: mix as x*(1-a) + y*a agrees with llvmpipe's
x + a*(y-x) on about 56% of random inputs, a left-to-right dot product with llvmpipe's on
about 69%. refrender evaluates each built-in as llvmpipe lowers it (the table in
docs/semantics.md, "GLSL built-ins"); this test evaluates every one over 65,536 seeded
inputs plus edge values (zeros of both signs, ones, infinities, NaN, the largest and
smallest normal floats) in a GLSL fragment shader and in numba, and demands the same bits
(NaN only as NaN: the payload is not compared). Denormals are left out, as inputs and
as results: llvmpipe flushes them to zero (DAZ/FTZ), refrender does not (docs/semantics.md,
"Not emulated").

exp, exp2, log2 and pow are not used by the scene's shaders and refrender does not
provide them: llvmpipe evaluates them with its own polynomial approximations. The last
test measures how far those are from the correctly rounded value and checks GLSL's
precision bounds, which is all a port may rely on.
"""

import numba
import numpy as np
import pytest

from refrender.scene.shaders import glsl as G

pytestmark = pytest.mark.llvmpipe

N = 256                      # N x N fragments, one input set each
F32 = np.float32
# (small magnitudes stay >= 1e-30 so that no product of two is a denormal, which llvmpipe flushes)
EDGES = np.array([0.0, -0.0, 1.0, -1.0, 0.5, -0.5, 2.0, np.inf, -np.inf, np.nan,
                  3.4e38, -3.4e38, 1e-30, -1e-30, 1e-7, 7.0], np.float32)


def inputs(seed=8):
    """(2N, N, 4) float32: two vec4 per fragment (A at row y, B at row y + N)."""
    rng = np.random.default_rng(seed)
    a = rng.uniform(-4.0, 4.0, size=(2 * N, N, 4)).astype(np.float32)
    a[:, :, 3] = rng.uniform(-0.25, 1.25, size=(2 * N, N))      # mix/smoothstep weights near [0, 1]
    # the first rows: every combination of edge values in the channels the built-ins read
    k = len(EDGES)
    idx = np.arange(N * 16)
    for c in range(4):
        a[:16, :, c].flat[:] = EDGES[(idx // k ** (c % 3)) % k]
        a[N:N + 16, :, c].flat[:] = EDGES[(idx // k ** ((c + 1) % 3)) % k]
    return a


FS_BODY = """
    o0 = vec4(mix(A.x, B.x, A.w), smoothstep(A.y, B.y, B.z), clamp(A.z, B.w, B.w + 1.0), step(A.x, B.x));
    o1 = vec4(fract(A.x), dot(A.xyz, B.xyz), dot(A, B), length(A.xyz));
    o2 = vec4(normalize(A.xyz), distance(A.xyz, B.xyz));
    o3 = normalize(A);
    o4 = vec4(min(A.x, B.x), max(A.x, B.x), clamp(A.y, 0.0, 1.0), mix(B.z, A.z, B.w));
"""


@numba.njit(cache=True)
def builtins_reference(a, b, out):
    """The same expressions as FS_BODY through refrender's built-ins, per fragment."""
    for y in range(a.shape[0]):
        for x in range(a.shape[1]):
            A, B = a[y, x], b[y, x]
            A3, B3 = (A[0], A[1], A[2]), (B[0], B[1], B[2])
            o = out[y, x]
            o[0, 0] = G.mix(A[0], B[0], A[3])
            o[0, 1] = G.smoothstep(A[1], B[1], B[2])
            o[0, 2] = G.clamp(A[2], B[3], B[3] + G.F1)
            o[0, 3] = G.step(A[0], B[0])
            o[1, 0] = G.fract(A[0])
            o[1, 1] = G.dot3(A3, B3)
            o[1, 2] = G.dot4((A[0], A[1], A[2], A[3]), (B[0], B[1], B[2], B[3]))
            o[1, 3] = G.length3(A3)
            n3 = G.normalize3(A3)
            o[2, 0], o[2, 1], o[2, 2] = n3
            o[2, 3] = G.distance3(A3, B3)
            n4 = G.normalize4((A[0], A[1], A[2], A[3]))
            o[3, 0], o[3, 1], o[3, 2], o[3, 3] = n4
            o[4, 0] = G.fmin(A[0], B[0])
            o[4, 1] = G.fmax(A[0], B[0])
            o[4, 2] = G.clamp(A[1], G.F0, G.F1)
            o[4, 3] = G.mix(B[2], A[2], B[3])


NAMES = [["mix", "smoothstep", "clamp", "step"], ["fract", "dot vec3", "dot vec4", "length vec3"],
         ["normalize vec3 .x", "normalize vec3 .y", "normalize vec3 .z", "distance vec3"],
         ["normalize vec4 .x", "normalize vec4 .y", "normalize vec4 .z", "normalize vec4 .w"],
         ["min", "max", "clamp(x, 0, 1)", "mix (reversed operands)"]]


def run_glsl(twin, body, data, n_out):
    """Evaluate `body` (which reads vec4 A, B and writes o0..o{n_out-1}) per fragment."""
    from refrender import raster as gl

    outs = "\n".join(f"layout(location = {i}) out vec4 o{i};" for i in range(n_out))
    fs = f"""#version 430
layout(binding = 0) uniform sampler2D inputs;
{outs}
void main() {{
    ivec2 c = ivec2(gl_FragCoord.xy);
    vec4 A = texelFetch(inputs, c, 0);
    vec4 B = texelFetch(inputs, c + ivec2(0, {N}), 0);
{body}
}}"""
    vs = "#version 430\nlayout(location = 0) in vec2 p;\nvoid main() { gl_Position = vec4(p, 0.0, 1.0); }\n"
    tex = twin.texture(gl.TEXTURE_2D, data[None], min_filter=gl.NEAREST, mag_filter=gl.NEAREST)
    fb = twin.framebuffer(N, N, colors=[gl.RGBA32F] * n_out, depth=None)
    quad = np.array([[-1, -1], [3, -1], [-1, 3]], np.float32)
    twin.draw_arrays(fb, gl.State(), twin.program(vs, fs), gl.TRIANGLES, 0, 3, attribs=quad, textures=(tex,))
    return np.stack([fb.read_color(i) for i in range(n_out)], axis=2)      # (N, N, n_out, 4)


def same_bits(ours, theirs):
    """Same float32 bits, or both NaN; a denormal result of refrender's counts as agreeing
    with llvmpipe's flushed zero of the same sign (FTZ, module doc)."""
    both_nan = np.isnan(ours) & np.isnan(theirs)
    flushed = (np.abs(ours) < np.finfo(np.float32).tiny) & (theirs == 0) & \
        (np.signbit(ours) == np.signbit(theirs))
    return (ours.view(np.uint32) == theirs.view(np.uint32)) | both_nan | flushed


def test_builtins_bit_identical_to_llvmpipe(twin):
    data = inputs()
    theirs = run_glsl(twin, FS_BODY, data, 5)
    ours = np.zeros_like(theirs)
    builtins_reference(data[:N], data[N:], ours)
    failures = []
    for o in range(5):
        for c in range(4):
            same = same_bits(ours[:, :, o, c], theirs[:, :, o, c])
            share = float(same.mean())
            print(f"{NAMES[o][c]:24s} {100 * share:8.4f}% bit-identical")
            if share < 1.0:
                y, x = np.argwhere(~same)[0]
                failures.append(f"{NAMES[o][c]}: A={data[y, x]!r} B={data[N + y, x]!r}: refrender "
                                f"{ours[y, x, o, c]!r}, llvmpipe {theirs[y, x, o, c]!r}")
    assert not failures, "\n".join(failures)


def test_the_obvious_formulas_do_differ(twin):
    """The rules are not vacuous: the spec-text forms of mix and dot are measurably different."""
    data = inputs()
    theirs = run_glsl(twin, "    o0 = vec4(mix(A.x, B.x, A.w), dot(A.xyz, B.xyz), 0.0, 0.0);", data, 1)[:, :, 0]
    a, b = data[:N], data[N:]
    with np.errstate(all="ignore"):
        spec_mix = a[..., 0] * (F32(1) - a[..., 3]) + b[..., 0] * a[..., 3]
        left_dot = (a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1]) + a[..., 2] * b[..., 2]
    assert same_bits(spec_mix, theirs[..., 0]).mean() < 0.8
    assert same_bits(left_dot, theirs[..., 1]).mean() < 0.9


def ulps(x, y):
    """Distance in units in the last place between float32 arrays (finite values)."""
    def ordered(v):
        i = v.view(np.int32).astype(np.int64)
        return np.where(i < 0, -(i & 0x7FFFFFFF), i)
    return np.abs(ordered(x) - ordered(y))


def test_transcendentals_within_glsl_precision(twin):
    """exp, exp2, log2, pow on llvmpipe against correctly rounded float64 results, with
    GLSL 4.30 §4.7.1's bounds: exp/exp2 (3 + 2|x|) ULP, log2 3 ULP outside [0.5, 2] and an
    absolute error below 2^-21 inside, pow inherited from exp2(y * log2(x))."""
    rng = np.random.default_rng(9)
    data = rng.uniform(0.05, 8.0, size=(2 * N, N, 4)).astype(np.float32)
    data[..., 1] = rng.uniform(-6.0, 6.0, size=(2 * N, N))
    got = run_glsl(twin, "    o0 = vec4(exp(A.y), exp2(A.y), log2(A.x), pow(A.x, A.z * 0.5));", data, 1)[:, :, 0]
    x, y, z = (data[:N, :, i].astype(np.float64) for i in range(3))
    exact = [np.exp(y), np.exp2(y), np.log2(x), x ** (z.astype(np.float32) * np.float32(0.5)).astype(np.float64)]
    names = ["exp", "exp2", "log2", "pow"]
    for i, name in enumerate(names):
        ref = exact[i].astype(np.float32)
        d = ulps(got[..., i], ref)
        print(f"{name}: {100 * float((d == 0).mean()):.1f}% correctly rounded, worst {int(d.max())} ULP")
    assert (ulps(got[..., 0], exact[0].astype(np.float32)) <= 3 + 2 * np.abs(y)).all()
    assert (ulps(got[..., 1], exact[1].astype(np.float32)) <= 3 + 2 * np.abs(y)).all()
    inside = (x >= 0.5) & (x <= 2.0)
    assert (np.abs(got[..., 2] - exact[2])[inside] < 2.0 ** -21).all()
    assert (ulps(got[..., 2], exact[2].astype(np.float32))[~inside] <= 3).all()
