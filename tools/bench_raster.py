"""Benchmark: refrender.raster against Mesa llvmpipe on the same work.

    python tools/bench_raster.py [--size 800] [--repeat 5] [--cases a,b,c]

Cases (GL 4.3 features exercised in brackets):
  (a) a full-screen quad whose fragment shader samples a cube map and makes three
      trilinear 3D-texture lookups [§8.13 cube maps, §8.14.2 LINEAR on TEXTURE_3D]; the shader
      runs on eight fragments at once (Program(lanes=True), raster/engine/lanes.py); the same draw one
      fragment at a time is timed too and must give the same bytes;
  (b) a 255 x 255-quad grid (130,050 triangles) wrapped round the camera, drawn into
      the 6 faces of a size x size cube map with three colour attachments (RGBA8,
      RGBA8, RGBA32F) and a DEPTH24 buffer, 90-degree projection per face
      [§9.2.8 rendering into cube faces, §17.4.1 draw buffers, §17.3.6 depth test];
  (c) 10,000 small smooth-shaded triangles blended SRC_ALPHA, ONE_MINUS_SRC_ALPHA
      [§17.3.8].
Both pipelines do the same clears and draws from the same numpy data. Each case runs
once to warm up (numba JIT, llvmpipe shader compile), then `repeat` timed runs of each,
interleaved (so both see the same load on a shared machine); the medians are reported. llvmpipe runs end with glFinish, so its rasterizer threads'
work is inside the time. Prints ONE JSON object: per case the two times (seconds)
and ratio = refrender / llvmpipe, plus the thread counts. Timing is the point of
this script, so it uses the wall clock (time.perf_counter); nothing it measures
ends up in an image.
"""

import argparse
import json
import math
import os
import statistics
import sys
import time
from pathlib import Path

import numba
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import gltwin  # noqa: E402
from refrender import raster as gl  # noqa: E402

SEED = 2026
F1 = np.float32(1.0)
F05 = np.float32(0.5)
F2 = np.float32(2.0)


# ------------------------------------------------------------------ case (a)
@numba.njit(cache=True)
def quad_vs(attribs, vertex_id, instance_id, uniforms, textures, out):
    out[0] = attribs[vertex_id, 0]
    out[1] = attribs[vertex_id, 1]
    out[2] = np.float32(0.0)
    out[3] = F1
    out[4] = attribs[vertex_id, 0]     # the NDC position, interpolated
    out[5] = attribs[vertex_id, 1]


@numba.njit(cache=True)
def sky_fs(frag_coord, inputs, front_facing, uniforms, textures, out):
    x, y = inputs[0], inputs[1]
    sky = gl.texture_cube(textures[0], x, y, -F1)
    u = x * F05 + F05
    v = y * F05 + F05
    # three trilinear lookups at 1x, 2x, 4x frequency (a loop, as the GLSL twin: one
    # inlined copy of the sampler instead of three halves numba's compile time)
    r0 = np.float32(0.0)
    r1 = np.float32(0.0)
    r2 = np.float32(0.0)
    r3 = np.float32(0.0)
    scale = F1
    for k in range(3):
        t = gl.texture_3d(textures[1], u * scale, v * scale, np.float32(0.25) * np.float32(k + 1))
        r0 += t[0]
        r1 += t[1]
        r2 += t[2]
        r3 += t[3]
        scale = scale * F2
    third = np.float32(0.1666667)
    out[0, 0] = sky[0] * F05 + r0 * third
    out[0, 1] = sky[1] * F05 + r1 * third
    out[0, 2] = sky[2] * F05 + r2 * third
    out[0, 3] = sky[3] * F05 + r3 * third
    return True


GL_QUAD_VS = """#version 430
layout(location = 0) in vec2 position;
out vec2 v_ndc;
void main() { gl_Position = vec4(position, 0.0, 1.0); v_ndc = position; }
"""
GL_SKY_FS = """#version 430
layout(binding = 0) uniform samplerCube sky;
layout(binding = 1) uniform sampler3D volume;
in vec2 v_ndc;
layout(location = 0) out vec4 frag;
void main() {
    vec4 s = texture(sky, vec3(v_ndc, -1.0));
    vec2 uv = v_ndc * 0.5 + 0.5;
    vec4 sum = vec4(0.0);
    float scale = 1.0;
    for (int k = 0; k < 3; k++) {
        sum += texture(volume, vec3(uv * scale, 0.25 * float(k + 1)));
        scale *= 2.0;
    }
    frag = s * 0.5 + sum * 0.1666667;
}
"""
QUAD = np.array([[-1, -1], [1, -1], [-1, 1], [1, 1]], np.float32)


def case_a(twin, size, rng):
    cube_data = rng.integers(0, 256, size=(6, 128, 128, 4), dtype=np.uint8)
    vol_data = rng.integers(0, 256, size=(32, 32, 32, 4), dtype=np.uint8)
    linear = dict(min_filter=gl.LINEAR, mag_filter=gl.LINEAR)
    cube = gl.Texture(gl.TEXTURE_CUBE_MAP, 128, 128, data=cube_data)
    cube.set_parameters(wrap_s=gl.CLAMP_TO_EDGE, wrap_t=gl.CLAMP_TO_EDGE, **linear)
    vol = gl.Texture(gl.TEXTURE_3D, 32, 32, depth=32, data=vol_data)
    vol.set_parameters(**linear)
    textures = (cube.handle(), vol.handle())
    # sky_fs has no branch on a value, so it can shade eight fragments at once (raster/engine/lanes.py,
    # bit-identical to one at a time): the timed run uses lanes, the scalar run is reported too.
    prog = gl.Program(vertex=quad_vs, fragment=sky_fs, n_vs_out=2, lanes=True)
    prog_scalar = gl.Program(vertex=quad_vs, fragment=sky_fs, n_vs_out=2)
    fb = gl.Framebuffer(size, size, colors=[gl.RGBA8], depth=None)
    fb_scalar = gl.Framebuffer(size, size, colors=[gl.RGBA8], depth=None)

    def ours():
        fb.clear()
        gl.draw_arrays(fb, gl.State(), prog, gl.TRIANGLE_STRIP, 0, 4, attribs=QUAD,
                       textures=textures)

    def ours_scalar():
        fb_scalar.clear()
        gl.draw_arrays(fb_scalar, gl.State(), prog_scalar, gl.TRIANGLE_STRIP, 0, 4, attribs=QUAD,
                       textures=textures)

    g_textures = (twin.texture(gl.TEXTURE_CUBE_MAP, cube_data, wrap_s=gl.CLAMP_TO_EDGE,
                               wrap_t=gl.CLAMP_TO_EDGE, **linear),
                  twin.texture(gl.TEXTURE_3D, vol_data, **linear))
    g_prog = twin.program(GL_QUAD_VS, GL_SKY_FS)
    g_fb = twin.framebuffer(size, size, colors=[gl.RGBA8], depth=None)
    g_quad = twin.upload(g_prog, QUAD)

    def theirs():
        g_fb.clear()
        twin.draw_arrays(g_fb, gl.State(), g_prog, gl.TRIANGLE_STRIP, 0, 4, attribs=g_quad,
                         textures=g_textures)
        twin.finish()

    def scalar_check():
        ours()
        ours_scalar()
        return bool(np.array_equal(np.asarray(fb.color[0]), np.asarray(fb_scalar.color[0])))

    images = lambda: (np.asarray(fb.color[0]), g_fb.color[0])   # noqa: E731
    return ours, theirs, images, {"one_fragment_at_a_time": (ours_scalar, scalar_check)}


# ------------------------------------------------------------------ case (b)
def sphere_grid(quads=255, radius=10.0, rng=None):
    """A (quads+1)^2-vertex height-field grid wrapped round the origin (a bumpy sphere).

    Returns attribs (n, 8) = (x, y, z, 1, r, g, b, bump) and triangle indices.
    """
    n = quads + 1
    theta = np.linspace(0.02, math.pi - 0.02, n)[:, None]
    phi = np.linspace(0.0, 2 * math.pi, n)[None, :]
    bump = 0.3 * rng.standard_normal((n, n))
    r = radius + bump
    pos = np.stack([r * np.sin(theta) * np.cos(phi), r * np.cos(theta) * np.ones_like(phi),
                    r * np.sin(theta) * np.sin(phi)], -1).reshape(-1, 3)
    colour = rng.uniform(0, 1, size=(n * n, 3))
    attribs = np.concatenate([pos, np.ones((n * n, 1)), colour, bump.reshape(-1, 1)], 1)
    i, j = np.meshgrid(np.arange(quads), np.arange(quads), indexing="ij")
    v00 = (i * n + j).ravel()
    v01, v10, v11 = v00 + 1, v00 + n, v00 + n + 1
    tris = np.stack([v00, v10, v01, v01, v10, v11], 1).reshape(-1, 3)
    return attribs.astype(np.float32), tris.ravel().astype(np.uint32)


def cube_face_matrices():
    """Column-major view-projection per face (docs/scene.md's cube-face table: dir, up), 90 degrees."""
    near, far = 0.1, 100.0
    proj = np.array([[1, 0, 0, 0], [0, 1, 0, 0],
                     [0, 0, -(far + near) / (far - near), -2 * far * near / (far - near)],
                     [0, 0, -1, 0]])
    faces = [((1, 0, 0), (0, -1, 0)), ((-1, 0, 0), (0, -1, 0)), ((0, 1, 0), (0, 0, 1)),
             ((0, -1, 0), (0, 0, -1)), ((0, 0, 1), (0, -1, 0)), ((0, 0, -1), (0, -1, 0))]
    mats = []
    for d, up in faces:
        f = np.array(d, float)
        s = np.cross(f, up)
        u = np.cross(s, f)
        view = np.eye(4)
        view[0, :3], view[1, :3], view[2, :3] = s, u, -f
        mats.append((proj @ view).T.astype(np.float32).ravel())     # column-major
    return mats


@numba.njit(cache=True)
def grid_vs(attribs, vertex_id, instance_id, uniforms, textures, out):
    x, y, z = attribs[vertex_id, 0], attribs[vertex_id, 1], attribs[vertex_id, 2]
    for r in range(4):      # gl_Position = u * vec4(x, y, z, 1), u column-major
        out[r] = uniforms[r] * x + uniforms[4 + r] * y + uniforms[8 + r] * z + uniforms[12 + r]
    for i in range(4):
        out[4 + i] = attribs[vertex_id, 4 + i]
    out[8] = x
    out[9] = y
    out[10] = z


@numba.njit(cache=True)
def gbuffer_fs(frag_coord, inputs, front_facing, uniforms, textures, out):
    out[0, 0], out[0, 1], out[0, 2], out[0, 3] = inputs[0], inputs[1], inputs[2], F1
    out[1, 0] = inputs[3] * F05 + F05
    out[1, 1] = frag_coord[2]
    out[1, 2] = np.float32(0.25)
    out[1, 3] = F1
    out[2, 0], out[2, 1], out[2, 2], out[2, 3] = inputs[4], inputs[5], inputs[6], frag_coord[3]
    return True


GL_GRID_VS = """#version 430
layout(location = 0) in vec4 position;
layout(location = 1) in vec4 colour_bump;
uniform mat4 u;
out vec4 v_colour_bump;
out vec3 v_world;
void main() {
    gl_Position = u * vec4(position.xyz, 1.0);
    v_colour_bump = colour_bump;
    v_world = position.xyz;
}
"""
GL_GBUFFER_FS = """#version 430
in vec4 v_colour_bump;
in vec3 v_world;
layout(location = 0) out vec4 albedo;
layout(location = 1) out vec4 material;
layout(location = 2) out vec4 world;
void main() {
    albedo = vec4(v_colour_bump.rgb, 1.0);
    material = vec4(v_colour_bump.a * 0.5 + 0.5, gl_FragCoord.z, 0.25, 1.0);
    world = vec4(v_world, gl_FragCoord.w);
}
"""


def case_b(twin, size, rng):
    attribs, indices = sphere_grid(rng=rng)
    mats = cube_face_matrices()
    state = gl.State(depth_test=True)
    formats = (gl.RGBA8, gl.RGBA8, gl.RGBA32F)
    cubes = [gl.Texture(gl.TEXTURE_CUBE_MAP, size, size, internal_format=f) for f in formats]
    fbs = [gl.Framebuffer(size, size, colors=[c.storage[face] for c in cubes],
                          depth=gl.DEPTH_COMPONENT24) for face in range(6)]
    prog = gl.Program(vertex=grid_vs, fragment=gbuffer_fs, n_vs_out=7, n_outputs=3)

    def ours():
        for face in range(6):
            fbs[face].clear(color=(0.0, 0.0, 0.0, 0.0), depth=1.0)
            gl.draw_elements(fbs[face], state, prog, gl.TRIANGLES, indices, attribs=attribs,
                             uniforms=mats[face])

    g_cubes = [twin.texture(gl.TEXTURE_CUBE_MAP, np.zeros((6, size, size, 4),
                                                          np.uint8 if f == gl.RGBA8 else np.float32))
               for f in formats]
    g_fbs = [twin.framebuffer(size, size, colors=[(c, face) for c in g_cubes])
             for face in range(6)]
    g_prog = twin.program(GL_GRID_VS, GL_GBUFFER_FS)
    g_grid = twin.upload(g_prog, attribs, indices)

    def theirs():
        for face in range(6):
            g_fbs[face].clear(color=(0.0, 0.0, 0.0, 0.0), depth=1.0)
            twin.draw_elements(g_fbs[face], state, g_prog, gl.TRIANGLES, indices,
                               attribs=g_grid, uniforms=mats[face])
        twin.finish()

    return ours, theirs, lambda: (np.asarray(fbs[0].color[0]), g_fbs[0].color[0])


# ------------------------------------------------------------------ case (c)
def case_c(twin, size, rng, n=10_000):
    centre = rng.uniform(-1, 1, size=(n, 1, 2))
    radius = 6.0 / size        # a few pixels across
    xy = centre + rng.uniform(-radius, radius, size=(n, 3, 2)) * 2
    clip = np.concatenate([xy, rng.uniform(-0.5, 0.5, size=(n, 3, 1)), np.ones((n, 3, 1))], 2)
    colour = np.concatenate([rng.uniform(0, 1, size=(n, 3, 3)), rng.uniform(0.2, 0.8, (n, 3, 1))], 2)
    attribs = np.concatenate([clip, colour], 2).reshape(-1, 8).astype(np.float32)
    state = gl.State(blend=True, blend_src=gl.SRC_ALPHA, blend_dst=gl.ONE_MINUS_SRC_ALPHA)
    prog = gl.Program(vertex=gltwin.pass_through_vs, fragment=gltwin.colour_fs, n_vs_out=4)
    fb = gl.Framebuffer(size, size, colors=[gl.RGBA8], depth=None)

    def ours():
        fb.clear(color=(0.1, 0.2, 0.3, 1.0))
        gl.draw_arrays(fb, state, prog, gl.TRIANGLES, 0, len(attribs), attribs=attribs)

    g_prog = twin.program(*gltwin.pass_through_glsl())
    g_fb = twin.framebuffer(size, size, colors=[gl.RGBA8], depth=None)
    g_tris = twin.upload(g_prog, attribs)

    def theirs():
        g_fb.clear(color=(0.1, 0.2, 0.3, 1.0))
        twin.draw_arrays(g_fb, state, g_prog, gl.TRIANGLES, 0, len(attribs), attribs=g_tris)
        twin.finish()

    return ours, theirs, lambda: (np.asarray(fb.color[0]), g_fb.color[0])


CASES = {
    "a_cube_and_3d_textures_fullscreen": case_a,
    "b_grid_130k_into_cube_6_faces_3_targets": case_b,
    "c_10k_small_blended_triangles": case_c,
}


def median_times(ours, theirs, repeat):
    """Median run time of each, the runs interleaved so both see the same machine load."""
    times = ([], [])
    for _ in range(repeat):
        for fn, out in zip((ours, theirs), times):
            start = time.perf_counter()
            fn()
            out.append(time.perf_counter() - start)
    return statistics.median(times[0]), statistics.median(times[1])


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, default=800, help="target width = height (800)")
    parser.add_argument("--repeat", type=int, default=5, help="timed runs per case (median)")
    parser.add_argument("--cases", default="a,b,c", help="comma-separated subset of a,b,c")
    args = parser.parse_args(argv)
    twin = gltwin.GLTwin()
    wanted = {c.strip() for c in args.cases.split(",")}
    result = {"size": args.size, "repeat": args.repeat,
              "numba_num_threads": numba.get_num_threads(),
              "NUMBA_NUM_THREADS": os.environ.get("NUMBA_NUM_THREADS"),
              "llvmpipe_threads": os.environ.get("LP_NUM_THREADS", f"default ({os.cpu_count()} CPUs)"),
              "gl_renderer": twin.renderer,
              # the machine may be shared: other work inflates either side's times
              "load_average_1min_at_start": round(os.getloadavg()[0], 2), "cases": {}}
    for name, make in CASES.items():
        if name[0] not in wanted:
            continue
        rng = np.random.default_rng(SEED)
        ours, theirs, images, *more = make(twin, args.size, rng)
        start = time.perf_counter()
        ours()                      # JIT warm-up
        warm = time.perf_counter() - start
        theirs()
        t_ours, t_gl = median_times(ours, theirs, args.repeat)
        a, b = images()
        diff = np.abs(a.astype(np.float64) - b.astype(np.float64))
        entry = result["cases"][name] = {
            "refrender_s": round(t_ours, 4), "llvmpipe_s": round(t_gl, 4),
            "ratio": round(t_ours / t_gl, 2), "refrender_first_call_s": round(warm, 2),
            "image_pixels_within_1": round(float(np.mean(diff.max(-1) <= 1.0)), 4),
        }
        for variant, (run, same_bytes) in (more[0] if more else {}).items():
            run()                   # JIT warm-up
            t_variant, t_gl2 = median_times(run, theirs, args.repeat)
            entry[variant] = {"refrender_s": round(t_variant, 4), "llvmpipe_s": round(t_gl2, 4),
                              "ratio": round(t_variant / t_gl2, 2),
                              "same_bytes_as_timed_run": same_bytes()}
    result["load_average_1min_at_end"] = round(os.getloadavg()[0], 2)
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
