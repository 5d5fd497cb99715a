"""GLSL built-ins the scene's shaders use, as float32 numba functions (GLSL 4.30 §8).

Every argument and result is float32, so a shader body reads like the GLSL it
mirrors and never drifts into float64 (a bare Python ``0.5`` would promote it).
Vectors are tuples; matrices live in a shader's uniform array, column-major as
glUniformMatrix4fv receives them.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

F0 = np.float32(0.0)
F05 = np.float32(0.5)
F1 = np.float32(1.0)
F2 = np.float32(2.0)


@njit(cache=True)
def clamp(x, lo, hi):
    return min(max(x, lo), hi)


@njit(cache=True)
def mix(x, y, a):
    """x * (1 - a) + y * a (GLSL 4.30 §8.3)."""
    return x * (F1 - a) + y * a


@njit(cache=True)
def mix3(x, y, a):
    return (mix(x[0], y[0], a), mix(x[1], y[1], a), mix(x[2], y[2], a))


@njit(cache=True)
def smoothstep(e0, e1, x):
    t = clamp((x - e0) / (e1 - e0), F0, F1)
    return t * t * (np.float32(3.0) - F2 * t)


@njit(cache=True)
def fract(x):
    return x - np.floor(x)


@njit(cache=True)
def dot3(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@njit(cache=True)
def length3(a):
    return math.sqrt(dot3(a, a))


@njit(cache=True)
def normalize3(a):
    inv = F1 / length3(a)
    return (a[0] * inv, a[1] * inv, a[2] * inv)


@njit(cache=True)
def mat4_vec4(u, off, x, y, z, w):
    """mat4 (16 floats at uniforms[off:], column-major) times vec4(x, y, z, w)."""
    return (
        u[off + 0] * x + u[off + 4] * y + u[off + 8] * z + u[off + 12] * w,
        u[off + 1] * x + u[off + 5] * y + u[off + 9] * z + u[off + 13] * w,
        u[off + 2] * x + u[off + 6] * y + u[off + 10] * z + u[off + 14] * w,
        u[off + 3] * x + u[off + 7] * y + u[off + 11] * z + u[off + 15] * w,
    )


@njit(cache=True)
def vec3_at(u, off):
    """vec3 uniform at uniforms[off:off+3]."""
    return (u[off], u[off + 1], u[off + 2])


def pack_mat4(m) -> np.ndarray:
    """A 4x4 (row-major numpy, column-vector convention) as 16 column-major float32, like GL."""
    return np.asarray(m, dtype=np.float32).T.reshape(16)
