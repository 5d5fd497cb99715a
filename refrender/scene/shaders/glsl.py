"""GLSL built-ins the scene's shaders use, as float32 numba functions (GLSL 4.30 §8).

Every argument and result is float32, so a shader body reads like the GLSL it
mirrors and never drifts into float64 (a bare Python ``0.5`` would promote it).
Vectors are tuples; matrices live in a shader's uniform array, column-major as
glUniformMatrix4fv receives them.

Every function works on one fragment's float32 values and, unchanged, on eight
fragments' f32x8 lanes (a shader compiled with Program(lanes=True)): the choices are made
with select (engine/masks.py), which picks, per lane, the value the scalar branch takes.
Shaders branch on values the same way: `select`, `any_`, `all_`, `not_` are re-exported here.

Each built-in is evaluated **operation for operation as Mesa llvmpipe evaluates
it** (GLSL leaves the exact evaluation to the implementation, §4.7.1), so that a
GLSL port on llvmpipe reproduces refrender's bits: docs/semantics.md, "GLSL
built-ins", has the table and tests/scene/test_llvmpipe_builtins.py checks each one
over seeded and edge inputs. Every operation is IEEE float32, none fused (llvmpipe
fuses only where a shader writes fma()).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from refrender.raster.engine.masks import all_, any_, floor, not_, select, sqrt  # noqa: F401 (shader API)

# Shaders and built-ins divide as GLSL does (x / 0 is +-inf or NaN, §4.7.1), not as Python
# (ZeroDivisionError): numba's "numpy" error model. Every scene shader uses this decorator.
glsl_function = njit(cache=True, error_model="numpy")
# Built-ins and shader helpers: compiled once, inlined by LLVM into every shader that calls
# them (alwaysinline), which costs neither a call nor a re-typing per shader.
glsl_inline = njit(cache=True, error_model="numpy", forceinline=True)
# A shader's body that returns its named intermediates (shaders/final.py final_terms): inlined
# by numba into the shader before typing, so the compiler sees the shader's own single body,
# the values it does not use dead from the start; called from Python it is an ordinary
# function (the pixel history's).
glsl_body = njit(cache=True, error_model="numpy", inline="always")

F0 = np.float32(0.0)
F05 = np.float32(0.5)
F1 = np.float32(1.0)
F2 = np.float32(2.0)
F3 = np.float32(3.0)


@glsl_inline
def fmin(x, y):
    """min(x, y) (§8.3): y when x is NaN (llvmpipe's min returns the other operand)."""
    return select((x < y) | (y != y), x, y)


@glsl_inline
def fmax(x, y):
    """max(x, y) (§8.3): y when x is NaN."""
    return select((x > y) | (y != y), x, y)


@glsl_inline
def clamp(x, lo, hi):
    """clamp(x, lo, hi) = min(max(x, lo), hi) (§8.3)."""
    return fmin(fmax(x, lo), hi)


@glsl_inline
def saturate(x):
    """clamp(x, 0, 1) as llvmpipe lowers it (NIR fsat): NaN gives 0."""
    return select(x != x, F0, fmin(fmax(x, F0), F1))


@glsl_inline
def mix(x, y, a):
    """mix(x, y, a) (§8.3) = x + a * (y - x), unfused: llvmpipe's lowering of NIR flrp
    (the spec's x * (1 - a) + y * a agrees with it on only ~56% of random inputs)."""
    return x + a * (y - x)


@glsl_inline
def step(edge, x):
    """step(edge, x) (§8.3) = x >= edge ? 1 : 0, so a NaN operand gives 0."""
    return select(x >= edge, F1, F0)


@glsl_inline
def smoothstep(e0, e1, x):
    """smoothstep(e0, e1, x) (§8.3): t = clamp((x - e0) / (e1 - e0), 0, 1) with a true
    division and NaN -> 0, then t * (t * (3 - 2 t)) in that grouping (llvmpipe's)."""
    t = saturate((x - e0) / (e1 - e0))
    return t * (t * (F3 - F2 * t))


@glsl_inline
def fract(x):
    """fract(x) = x - floor(x) (§8.3); floor keeps the sign of zero, so fract(-0.0) = +0.0."""
    return x - floor(x)


@glsl_inline
def dot3(a, b):
    """dot(a, b) (§8.5) = a.x*b.x + (a.y*b.y + a.z*b.z): llvmpipe sums the products
    from the last one (NIR's fdot reduction), not left to right."""
    return a[0] * b[0] + (a[1] * b[1] + a[2] * b[2])


@glsl_inline
def dot4(a, b):
    """dot(a, b) for vec4 = a.x*b.x + (a.y*b.y + (a.z*b.z + a.w*b.w))."""
    return a[0] * b[0] + (a[1] * b[1] + (a[2] * b[2] + a[3] * b[3]))


@glsl_inline
def length3(a):
    """length(a) (§8.5) = sqrt(dot(a, a)), a correctly rounded square root."""
    return sqrt(dot3(a, a))


@glsl_inline
def distance3(a, b):
    """distance(a, b) = length(a - b)."""
    return length3((a[0] - b[0], a[1] - b[1], a[2] - b[2]))


@glsl_inline
def normalize3(a):
    """normalize(a) (§8.5) = a * inversesqrt(dot(a, a)), inversesqrt = 1 / sqrt (a true
    division: llvmpipe does not use the CPU's approximate reciprocal square root)."""
    inv = F1 / sqrt(dot3(a, a))
    return (a[0] * inv, a[1] * inv, a[2] * inv)


@glsl_inline
def normalize4(a):
    """normalize(a) for vec4."""
    inv = F1 / sqrt(dot4(a, a))
    return (a[0] * inv, a[1] * inv, a[2] * inv, a[3] * inv)


@glsl_inline
def mat4_vec4(u, off, x, y, z, w):
    """mat4 (16 floats at uniforms[off:], column-major) times vec4(x, y, z, w):
    m[0] * x + m[1] * y + m[2] * z + m[3] * w, summed left to right (GLSL's own
    lowering of a matrix product, which llvmpipe keeps)."""
    return (
        u[off + 0] * x + u[off + 4] * y + u[off + 8] * z + u[off + 12] * w,
        u[off + 1] * x + u[off + 5] * y + u[off + 9] * z + u[off + 13] * w,
        u[off + 2] * x + u[off + 6] * y + u[off + 10] * z + u[off + 14] * w,
        u[off + 3] * x + u[off + 7] * y + u[off + 11] * z + u[off + 15] * w,
    )


@glsl_inline
def vec3_at(u, off):
    """vec3 uniform at uniforms[off:off+3]."""
    return (u[off], u[off + 1], u[off + 2])


def pack_mat4(m) -> np.ndarray:
    """A 4x4 (row-major numpy, column-vector convention) as 16 column-major float32, like GL."""
    return np.asarray(m, dtype=np.float32).T.reshape(16)
