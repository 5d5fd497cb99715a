"""Programs: a vertex shader, an optional geometry shader and a fragment shader
(GL 4.3 §7.3 program objects, §11.1 vertex shaders, §11.3 geometry shaders,
§15.2 fragment shaders; GLSL 4.30 §4.5 interpolation qualifiers).

Shaders are numba @njit functions with the signatures of docs/architecture.md.
`interpolation` gives one qualifier (SMOOTH, FLAT, NOPERSPECTIVE) per float the
fragment shader receives: the vertex outputs, or the geometry outputs when there
is a geometry shader. A program may instead take a declared `interface`
(raster/interface.py), from which the counts and qualifiers are derived.
"""

import numpy as np
from numba.core.registry import CPUDispatcher

from refrender.errors import UserError
from refrender.raster import constants as C


def _check_shader(fn, keyword, required):
    if fn is None and not required:
        return None
    if not isinstance(fn, CPUDispatcher):
        raise UserError(f"raster Program: {keyword}={fn!r} is not a numba @njit function "
                        "(see docs/architecture.md for the shader signatures)")
    return fn


class Program:
    """A linked program (§7.3). Attributes mirror the constructor's keywords."""

    def __init__(self, vertex, fragment, geometry=None, n_vs_out=0, n_gs_out=0,
                 gs_max_vertices=0, interpolation=None, n_outputs=1, lanes=False, interface=None):
        self.interface = interface
        if interface is not None:
            if n_vs_out or n_gs_out or gs_max_vertices or interpolation is not None or n_outputs != 1:
                raise UserError("raster Program: give either interface= or the counts "
                                "(n_vs_out, n_gs_out, gs_max_vertices, interpolation, n_outputs), not both")
            n_vs_out, n_gs_out = interface.n_vs_out, interface.n_gs_out
            gs_max_vertices, n_outputs = interface.geometry_max_vertices, interface.n_outputs
            interpolation = interface.interpolation
        self.vertex = _check_shader(vertex, "vertex", True)
        self.fragment = _check_shader(fragment, "fragment", True)
        self.geometry = _check_shader(geometry, "geometry", False)
        self.n_vs_out = int(n_vs_out)
        self.n_gs_out = int(n_gs_out)
        self.gs_max_vertices = int(gs_max_vertices)
        self.n_outputs = int(n_outputs)
        self.lanes = bool(lanes)     # shade 8 fragments at once (raster/engine/lanes.py)
        if self.n_vs_out < 0 or self.n_gs_out < 0 or self.n_outputs < 1:
            raise UserError("raster Program: n_vs_out and n_gs_out must be >= 0 and "
                            f"n_outputs >= 1 (got {n_vs_out}, {n_gs_out}, {n_outputs})")
        if self.geometry is not None and self.gs_max_vertices < 1:
            raise UserError("raster Program: a geometry shader needs gs_max_vertices >= 1 "
                            "(layout(max_vertices = N) out)")
        n_in = self.n_fs_in
        if interpolation is None:
            interpolation = (C.SMOOTH,) * n_in
        interpolation = tuple(interpolation)
        if len(interpolation) != n_in:
            raise UserError(f"raster Program: interpolation has {len(interpolation)} qualifiers; "
                            f"expected {n_in}, one per fragment-input float")
        for q in interpolation:
            if q not in (C.SMOOTH, C.FLAT, C.NOPERSPECTIVE):
                raise UserError(f"raster Program: interpolation qualifier {q!r}; expected "
                                "SMOOTH, FLAT or NOPERSPECTIVE")
        self.interpolation = np.asarray(interpolation, np.int32).reshape(n_in)

    @property
    def n_fs_in(self):
        """Floats per vertex after the last vertex-processing stage (besides gl_Position)."""
        return self.n_gs_out if self.geometry is not None else self.n_vs_out
