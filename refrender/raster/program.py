"""Programs: a vertex shader, an optional geometry shader and a fragment shader
(GL 4.3 §7.3 program objects, §11.1 vertex shaders, §11.3 geometry shaders,
§15.2 fragment shaders; GLSL 4.30 §4.5 interpolation qualifiers).

Shaders are numba @njit functions with the signatures of docs/architecture.md.
`interpolation` gives one qualifier (SMOOTH, FLAT, NOPERSPECTIVE) per float the
fragment shader receives: the vertex outputs, or the geometry outputs when there
is a geometry shader. A program may instead take a declared `interface`
(raster/interface.py), from which the counts and qualifiers are derived.

Points (§14.4, GLSL 4.30 §7.1): `point_size` is the index, among the vertex shader's outputs
after gl_Position, of the float it writes as gl_PointSize (-1: it writes none); with
`point_coord` the fragment shader reads gl_PointCoord as its last two inputs, after the
varyings (interpolated as POINT_COORD_QUALIFIER; zero for triangles, where GL leaves it undefined).

Instanced attributes (§10.3.4, §10.5): with `n_instance_in` = k > 0 the vertex shader is
`vs(attribs, instance_in, vertex_id, instance_id, uniforms, textures, out)`, where instance_in
is float32[k], the draw's instance_attribs rows fetched for this vertex (raster/vertex.py).
"""

import inspect

import numpy as np
from numba.core.registry import CPUDispatcher

from refrender.errors import UserError
from refrender.raster import constants as C

# gl_PointCoord is a perspective-corrected input in llvmpipe (its GLSL variable has no qualifier,
# so NIR and TGSI give it INTERP_MODE_NONE, perspective; lp_setup_point.c texcoord_coef then
# multiplies its plane by 1/w_c): refrender's SMOOTH
POINT_COORD_QUALIFIER = C.SMOOTH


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
                 gs_max_vertices=0, interpolation=None, n_outputs=1, lanes=False, interface=None,
                 point_size=-1, point_coord=False, n_instance_in=0):
        self.interface = interface
        if interface is not None:
            if (n_vs_out or n_gs_out or gs_max_vertices or interpolation is not None or n_outputs != 1
                    or point_size != -1 or point_coord or n_instance_in):
                raise UserError("raster Program: give either interface= or the counts (n_vs_out, n_gs_out, "
                                "gs_max_vertices, interpolation, n_outputs, point_size, point_coord, "
                                "n_instance_in), not both")
            n_vs_out, n_gs_out = interface.n_vs_out, interface.n_gs_out
            n_instance_in = interface.n_instance_floats
            gs_max_vertices, n_outputs = interface.geometry_max_vertices, interface.n_outputs
            interpolation = interface.interpolation
            point_size, point_coord = interface.point_size_output, interface.reads_point_coord
        self.vertex = _check_shader(vertex, "vertex", True)
        self.fragment = _check_shader(fragment, "fragment", True)
        self.geometry = _check_shader(geometry, "geometry", False)
        self.n_vs_out = int(n_vs_out)
        self.n_gs_out = int(n_gs_out)
        self.gs_max_vertices = int(gs_max_vertices)
        self.n_outputs = int(n_outputs)
        self.n_instance_in = int(n_instance_in)   # floats of the per-instance row (0: none, 6 arguments)
        if self.n_instance_in < 0:
            raise UserError(f"raster Program: n_instance_in={n_instance_in!r}; expected >= 0")
        arguments = len(inspect.signature(self.vertex.py_func).parameters)
        if arguments != (7 if self.n_instance_in else 6):
            raise UserError(f"raster Program: vertex shader {self.vertex.__name__!r} takes {arguments} arguments; "
                            f"expected {'7, (attribs, instance_in, ...)' if self.n_instance_in else '6'} with "
                            f"n_instance_in={self.n_instance_in} (see docs/architecture.md)")
        self.lanes = bool(lanes)     # shade 8 fragments at once (raster/engine/lanes.py)
        if self.n_vs_out < 0 or self.n_gs_out < 0 or self.n_outputs < 1:
            raise UserError("raster Program: n_vs_out and n_gs_out must be >= 0 and "
                            f"n_outputs >= 1 (got {n_vs_out}, {n_gs_out}, {n_outputs})")
        if self.geometry is not None and self.gs_max_vertices < 1:
            raise UserError("raster Program: a geometry shader needs gs_max_vertices >= 1 "
                            "(layout(max_vertices = N) out)")
        self.point_size = int(point_size)
        self.point_coord = bool(point_coord)
        if not -1 <= self.point_size < self.n_vs_out:
            raise UserError(f"raster Program: point_size={point_size!r} is not one of the vertex shader's "
                            f"{self.n_vs_out} outputs (or -1)")
        n_in = self.n_fs_in - (2 if self.point_coord else 0)
        if interpolation is None:
            interpolation = (C.SMOOTH,) * n_in
        interpolation = tuple(interpolation)
        if len(interpolation) != n_in:
            raise UserError(f"raster Program: interpolation has {len(interpolation)} qualifiers; "
                            f"expected {n_in}, one per fragment-input float")
        if self.point_coord:
            interpolation += (POINT_COORD_QUALIFIER,) * 2
        for q in interpolation:
            if q not in (C.SMOOTH, C.FLAT, C.NOPERSPECTIVE):
                raise UserError(f"raster Program: interpolation qualifier {q!r}; expected "
                                "SMOOTH, FLAT or NOPERSPECTIVE")
        self.interpolation = np.asarray(interpolation, np.int32).reshape(self.n_fs_in)

    @property
    def n_fs_in(self):
        """The fragment shader's input floats: those of the last vertex-processing stage (besides
        gl_Position), then gl_PointCoord's two when the program reads it."""
        n = self.n_gs_out if self.geometry is not None else self.n_vs_out
        return n + (2 if self.point_coord else 0)
