"""Micro-benchmark of refrender's texture lookups (docs/semantics.md, Textures: Measured).

    NUMBA_NUM_THREADS=1 python tools/bench_lookups.py

Times 640,000 lookups (an 800 x 800 grid of coordinates) in a jitted loop, after a warm-up
call, for the fixed-point path (RGBA8 trilinear 3D, bilinear cube) and the float path
(RGBA32F, CLAMP_TO_BORDER). refrender only: llvmpipe cannot be timed per lookup; the
comparison with it is tools/bench_raster.py case (a). Prints one line per case.
"""
import sys
import time
from pathlib import Path

import numba
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from refrender import raster as gl  # noqa: E402
rng = np.random.default_rng(1)
n = 800
g = np.linspace(-1, 1, n, dtype=np.float32)
F05 = np.float32(0.5)
def tex(target, shape, fmt, wrap):
    dt = np.uint8 if fmt == gl.RGBA8 else np.float32
    data = rng.integers(0, 256, shape, dtype=np.uint8) if dt == np.uint8 else rng.random(shape).astype(np.float32)
    t = gl.Texture(target, shape[2], shape[1], depth=shape[0] if target == gl.TEXTURE_3D else 1, internal_format=fmt, data=data)
    return t.set_parameters(min_filter=gl.LINEAR, mag_filter=gl.LINEAR, wrap_s=wrap, wrap_t=wrap, wrap_r=wrap).handle()
@numba.njit
def cube(h, g, out):
    for j in range(g.shape[0]):
        for i in range(g.shape[0]):
            out[j, i, 0], out[j, i, 1], out[j, i, 2], out[j, i, 3] = gl.texture_cube(h, g[i], g[j], np.float32(-1))
@numba.njit
def vol(h, g, out):
    for j in range(g.shape[0]):
        for i in range(g.shape[0]):
            out[j, i, 0], out[j, i, 1], out[j, i, 2], out[j, i, 3] = gl.texture_3d(h, g[i] * F05 + F05, g[j] * F05 + F05, np.float32(0.25))
out = np.zeros((n, n, 4), np.float32)
cases = [("trilinear 3D RGBA8 REPEAT 32^3", vol, tex(gl.TEXTURE_3D, (32, 32, 32, 4), gl.RGBA8, gl.REPEAT)),
         ("bilinear cube RGBA8 CLAMP_TO_EDGE 128^2", cube, tex(gl.TEXTURE_CUBE_MAP, (6, 128, 128, 4), gl.RGBA8, gl.CLAMP_TO_EDGE)),
         ("trilinear 3D RGBA32F REPEAT (float path)", vol, tex(gl.TEXTURE_3D, (32, 32, 32, 4), gl.RGBA32F, gl.REPEAT)),
         ("trilinear 3D RGBA8 CLAMP_TO_BORDER (float path)", vol, tex(gl.TEXTURE_3D, (32, 32, 32, 4), gl.RGBA8, gl.CLAMP_TO_BORDER))]
for name, f, h in cases:
    t0 = time.perf_counter(); f(h, g, out); first = time.perf_counter() - t0
    ts = []
    for _ in range(7):
        t0 = time.perf_counter(); f(h, g, out); ts.append(time.perf_counter() - t0)
    print(f"{name}: {min(ts)*1e3:.1f} ms, {min(ts)/n/n*1e9:.1f} ns a lookup (first call {first:.1f} s)")
