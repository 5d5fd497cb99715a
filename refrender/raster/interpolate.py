"""Attribute interpolation at a fragment centre (GL 4.3 §14.6.1 eqs. 14.9 and 14.10,
§13.4 flat shading, GLSL 4.30 §4.5 interpolation qualifiers, §15.2.2 gl_FragCoord).

Formulation (implementation-defined, docs/semantics.md): barycentrics come from
the exact integer edge values of the snapped triangle (as dEQP does):
    b0 = float32(E0) * (1 / float32(area)),  b1 likewise,  b2 = 1 - b0 - b1.
Every interpolated quantity is written relative to vertex 2,
    f = a0 (f0 - f2) + a1 (f1 - f2) + f2,
so a value equal at the three vertices comes out exactly (constant depth planes
stay bit-exact, which LEQUAL/EQUAL multi-pass relies on). The weights a are
- window-space barycentrics b for depth (eq. 14.10) and noperspective outputs;
- perspective-correct ones for smooth outputs (eq. 14.9):
    p_i = b_i / w_i (b_i times the stored 1/w_i),  s = p0 + p1 + p2,  a_i = p_i * (1 / s).
s is also gl_FragCoord.w (1/w_c interpolated linearly in window space).
Flat outputs were copied from the provoking vertex before clipping; they read f2.
"""

import numpy as np
from numba import njit

F1 = np.float32(1.0)
F05 = np.float32(0.5)
SMOOTH = 0
FLAT = 1


@njit(cache=True)
def weights(e0, e1, inv_area, iw0, iw1, iw2):
    """Barycentrics of a pixel from its unbiased edge values e0, e1 (int64) and the
    vertices' 1/w_c. Returns (b0, b1, s, q0, q1): window-space weights b, the
    interpolated 1/w_c s (gl_FragCoord.w), perspective-correct weights q."""
    b0 = np.float32(e0) * inv_area
    b1 = np.float32(e1) * inv_area
    b2 = F1 - b0 - b1
    p0 = b0 * iw0
    p1 = b1 * iw1
    p2 = b2 * iw2
    s = p0 + p1 + p2
    rs = F1 / s
    return b0, b1, s, p0 * rs, p1 * rs


@njit(cache=True)
def interpolate(qualifier, b0, b1, q0, q1, d0, d1, f2):
    """One fragment input from d0 = f0 - f2, d1 = f1 - f2 and f2."""
    if qualifier == SMOOTH:
        return q0 * d0 + q1 * d1 + f2
    if qualifier == FLAT:
        return f2
    return b0 * d0 + b1 * d1 + f2       # NOPERSPECTIVE (and depth, eq. 14.10)
