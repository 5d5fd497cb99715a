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
def triangle_coefficients(attrs_t, base, d0, d1):
    """Per-triangle set-up: base = f2, d0 = f0 - f2, d1 = f1 - f2 for every float
    of attrs_t (3, 2 + nv) = (z_w, 1/w_c, outputs...)."""
    for c in range(attrs_t.shape[1]):
        f2 = attrs_t[2, c]
        base[c] = f2
        d0[c] = attrs_t[0, c] - f2
        d1[c] = attrs_t[1, c] - f2


@njit(cache=True)
def interpolate_fragment(e0, e1, inv_area, attrs_t, interp, base, d0, d1, px, py,
                         frag_coord, inputs):
    """Fill frag_coord (x+0.5, y+0.5, z_w, 1/w_c) and the fragment inputs for the
    pixel (px, py) whose unbiased edge values for vertices 0 and 1 are e0, e1."""
    b0 = np.float32(e0) * inv_area
    b1 = np.float32(e1) * inv_area
    b2 = F1 - b0 - b1
    p0 = b0 * attrs_t[0, 1]
    p1 = b1 * attrs_t[1, 1]
    p2 = b2 * attrs_t[2, 1]
    s = p0 + p1 + p2
    rs = F1 / s
    q0 = p0 * rs
    q1 = p1 * rs
    frag_coord[0] = np.float32(px) + F05
    frag_coord[1] = np.float32(py) + F05
    frag_coord[2] = b0 * d0[0] + b1 * d1[0] + base[0]
    frag_coord[3] = s
    for c in range(inputs.shape[0]):
        q = interp[c]
        k = 2 + c
        if q == SMOOTH:
            inputs[c] = q0 * d0[k] + q1 * d1[k] + base[k]
        elif q == FLAT:
            inputs[c] = base[k]
        else:
            inputs[c] = b0 * d0[k] + b1 * d1[k] + base[k]
