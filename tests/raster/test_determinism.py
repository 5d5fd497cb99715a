"""Determinism (house rule; GL 4.3 §2.1 per-pixel primitive order): the same draw
gives the same bytes with NUMBA_NUM_THREADS=1 and 2 and in separate processes.

The scene spans many 64x64 tiles, overlaps heavily (depth test, blending, three
draw buffers including RGBA32F) and crosses the near plane, so any thread-order
dependence in binning or per-tile shading would show up in the hash. A second draw
samples textures by both filter paths (the threads share the texture handles), a third
shades eight fragments at once (lanes), and a fourth draws wide points.
"""

import hashlib
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from refrender import raster as gl

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]


def render_hash():
    sys.path.insert(0, str(HERE))
    from shaders_for_tests import fs_inputs, fs_lanes_mix, fs_textures, point_program, program

    rng = np.random.default_rng(99)
    n = 400
    clip = np.concatenate([rng.uniform(-1.3, 1.3, (3 * n, 2)), rng.uniform(-1.2, 1.0, (3 * n, 1)),
                           rng.uniform(0.2, 1.5, (3 * n, 1))], 1)
    clip[:, :3] *= clip[:, 3:4]
    clip[::7, 3] *= -1                      # some vertices behind the eye
    colours = rng.uniform(0, 1, (3 * n, 4))
    attribs = np.concatenate([clip, colours], 1).astype(np.float32)
    fb = gl.Framebuffer(200, 150, colors=[gl.RGBA8, gl.RGBA8, gl.RGBA32F],
                        depth=gl.DEPTH_COMPONENT24)
    fb.clear(color=(0.1, 0.2, 0.3, 1.0), depth=1.0)
    state = gl.State(depth_test=True, depth_func=gl.LEQUAL, blend=[True, False, True],
                     blend_src=gl.SRC_ALPHA, blend_dst=gl.ONE_MINUS_SRC_ALPHA)
    gl.draw_arrays(fb, state, program(4, fs_inputs, n_outputs=3), gl.TRIANGLES, 0, 3 * n,
                   attribs=attribs)
    # A second draw through the texture paths: fixed-point cube and trilinear 3D lookups
    # (RGBA8 LINEAR) and a float-path 2D one (RGBA32F, CLAMP_TO_BORDER), blended on top.
    cube = gl.Texture(gl.TEXTURE_CUBE_MAP, 16, 16, data=rng.integers(0, 256, (6, 16, 16, 4), dtype=np.uint8))
    vol = gl.Texture(gl.TEXTURE_3D, 8, 6, depth=5, data=rng.integers(0, 256, (5, 6, 8, 4), dtype=np.uint8))
    flat = gl.Texture(gl.TEXTURE_2D, 7, 5, internal_format=gl.RGBA32F,
                      data=rng.random((1, 5, 7, 4)).astype(np.float32))
    for tex, wrap in ((cube, gl.CLAMP_TO_EDGE), (vol, gl.REPEAT), (flat, gl.CLAMP_TO_BORDER)):
        tex.set_parameters(min_filter=gl.LINEAR, mag_filter=gl.LINEAR, wrap_s=wrap, wrap_t=wrap, wrap_r=wrap,
                           border_color=(0.5, 0.25, 1.0, 0.75))
    gl.draw_arrays(fb, state, program(4, fs_textures, n_outputs=2), gl.TRIANGLES, 0, 3 * n,
                   attribs=attribs, textures=(cube.handle(), vol.handle(), flat.handle()))
    # and a third through lanes shading (eight fragments at once, raster/engine/lanes.py)
    gl.draw_arrays(fb, state, program(4, fs_lanes_mix, n_outputs=2, lanes=True), gl.TRIANGLES, 0, 3 * n,
                   attribs=attribs[::-1].copy(), uniforms=np.array([0.75], np.float32),
                   textures=(cube.handle(), vol.handle(), flat.handle()))
    # and points (raster/points.py), wide and overlapping, across many tiles
    sizes = rng.uniform(0.5, 40.0, (3 * n, 1))
    points_fb = gl.Framebuffer(200, 150, colors=[gl.RGBA8, gl.RGBA32F], depth=gl.DEPTH_COMPONENT24)
    points_fb.clear(color=(0.1, 0.2, 0.3, 1.0), depth=1.0)
    gl.draw_arrays(points_fb, gl.State(depth_test=True, blend=True, blend_src=gl.SRC_ALPHA,
                                       blend_dst=gl.ONE_MINUS_SRC_ALPHA, program_point_size=True),
                   point_program(), gl.POINTS, 0, 3 * n, attribs=np.concatenate([attribs, sizes], 1).astype(np.float32))
    digest = hashlib.sha256()
    for array in fb.color + [fb.depth] + points_fb.color + [points_fb.depth]:
        digest.update(np.ascontiguousarray(array).tobytes())
    return digest.hexdigest()


def run_in_process(threads):
    env = dict(os.environ, NUMBA_NUM_THREADS=str(threads),
               PYTHONPATH=os.pathsep.join([str(ROOT), str(HERE), os.environ.get("PYTHONPATH", "")]))
    code = "import test_determinism as t; print(t.render_hash())"
    out = subprocess.run([sys.executable, "-c", code], env=env, cwd=str(HERE), check=True,
                         capture_output=True, text=True, timeout=600)
    return out.stdout.strip().splitlines()[-1]


def test_same_bytes_for_one_and_two_threads_and_across_processes():
    here = render_hash()
    assert run_in_process(1) == here
    assert run_in_process(2) == here
