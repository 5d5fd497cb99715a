"""Determinism (house rule; GL 4.3 §2.1 per-pixel primitive order): the same draw
gives the same bytes with NUMBA_NUM_THREADS=1 and 2 and in separate processes.

The scene spans many 64x64 tiles, overlaps heavily (depth test, blending, three
draw buffers including RGBA32F) and crosses the near plane, so any thread-order
dependence in binning or per-tile shading would show up in the hash.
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
    from shaders_for_tests import fs_inputs, program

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
    digest = hashlib.sha256()
    for array in fb.color + [fb.depth]:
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
