"""Fixed-function pipeline state for one draw call (GL 4.3 §13.6.1, §14.6.1, §17.3).

Initial values are GL's own (§13.6.1 viewport and depth range, table 23.x state
tables): depth test off with LESS, depth writes on, culling off with BACK,
front face CCW, last-vertex provoking convention, blending off with ONE/ZERO
and FUNC_ADD, FRAMEBUFFER_SRGB disabled (§17.3.9); points (§14.4): PROGRAM_POINT_SIZE
disabled, point size 1.0, POINT_SPRITE_COORD_ORIGIN UPPER_LEFT (table 23.9).
"""

from refrender.errors import UserError
from refrender.raster import constants as C

DEPTH_FUNCS = (C.NEVER, C.LESS, C.EQUAL, C.LEQUAL, C.GREATER, C.NOTEQUAL, C.GEQUAL, C.ALWAYS)
BLEND_FACTORS = (C.ZERO, C.ONE, C.SRC_COLOR, C.ONE_MINUS_SRC_COLOR, C.SRC_ALPHA,
                 C.ONE_MINUS_SRC_ALPHA, C.DST_ALPHA, C.ONE_MINUS_DST_ALPHA,
                 C.DST_COLOR, C.ONE_MINUS_DST_COLOR)
BLEND_EQUATIONS = (C.FUNC_ADD, C.FUNC_SUBTRACT, C.FUNC_REVERSE_SUBTRACT, C.MIN, C.MAX)


def _check(value, allowed, keyword):
    if value not in allowed:
        raise UserError(f"raster State: {keyword}={value!r} is not one of "
                        f"{', '.join(hex(a) for a in allowed)}")
    return value


class State:
    """The state a draw reads: viewport, depth, culling, provoking vertex, blending.

    `blend` is a bool (every draw buffer) or a list with one bool per draw buffer
    (glEnablei(GL_BLEND, i), §17.3.8). `framebuffer_srgb` is glEnable(GL_FRAMEBUFFER_SRGB).
    """

    def __init__(self, viewport=None, depth_range=(0.0, 1.0),
                 depth_test=False, depth_func=C.LESS, depth_mask=True,
                 cull_face=False, cull_mode=C.BACK, front_face=C.CCW,
                 provoking_vertex=C.LAST_VERTEX_CONVENTION,
                 blend=False, blend_src=C.ONE, blend_dst=C.ZERO, blend_equation=C.FUNC_ADD,
                 coverage_offset=0.0, framebuffer_srgb=False, program_point_size=False, point_size=1.0,
                 point_sprite_coord_origin=C.UPPER_LEFT):
        if viewport is not None:
            if len(viewport) != 4 or int(viewport[2]) <= 0 or int(viewport[3]) <= 0:
                raise UserError(f"raster State: viewport={viewport!r}, expected (x, y, w, h) "
                                "with w > 0 and h > 0")
            viewport = tuple(int(v) for v in viewport)
        self.viewport = viewport
        if len(depth_range) != 2:
            raise UserError(f"raster State: depth_range={depth_range!r}, expected (near, far)")
        # §13.6.1: near and far are clamped to [0, 1] when they are specified.
        self.depth_range = tuple(min(max(float(v), 0.0), 1.0) for v in depth_range)
        self.depth_test = bool(depth_test)
        self.depth_func = _check(depth_func, DEPTH_FUNCS, "depth_func")
        self.depth_mask = bool(depth_mask)
        self.cull_face = bool(cull_face)
        self.cull_mode = _check(cull_mode, (C.FRONT, C.BACK, C.FRONT_AND_BACK), "cull_mode")
        self.front_face = _check(front_face, (C.CW, C.CCW), "front_face")
        self.provoking_vertex = _check(provoking_vertex, (C.FIRST_VERTEX_CONVENTION,
                                                          C.LAST_VERTEX_CONVENTION),
                                       "provoking_vertex")
        if isinstance(blend, (list, tuple)):
            self.blend = [bool(b) for b in blend]
        else:
            self.blend = bool(blend)
        self.blend_src = _check(blend_src, BLEND_FACTORS, "blend_src")
        self.blend_dst = _check(blend_dst, BLEND_FACTORS, "blend_dst")
        self.blend_equation = _check(blend_equation, BLEND_EQUATIONS, "blend_equation")
        # glEnable(GL_FRAMEBUFFER_SRGB) (§17.3.9): writes to SRGB8_ALPHA8 attachments are
        # encoded linear -> sRGB, and blending on them is done on decoded (linear) values
        self.framebuffer_srgb = bool(framebuffer_srgb)
        # §14.4: glEnable(GL_PROGRAM_POINT_SIZE) (the size is the vertex shader's gl_PointSize),
        # glPointSize (GL_INVALID_VALUE for size <= 0: a UserError here) and
        # glPointParameteri(GL_POINT_SPRITE_COORD_ORIGIN) (§14.4.1); raster/points.py reads them
        self.program_point_size = bool(program_point_size)
        self.point_size = float(point_size)
        if not self.point_size > 0.0:
            raise UserError(f"raster State: point_size={point_size!r}, expected a size > 0")
        self.point_sprite_coord_origin = _check(point_sprite_coord_origin, (C.LOWER_LEFT, C.UPPER_LEFT),
                                                "point_sprite_coord_origin")
        # Not GL 4.3 state: refrender's conservative rasterization for the port judge
        # (refrender.port.variants), after NV_conservative_raster_dilate. A pixel centre is
        # covered when it lies inside the triangle grown (> 0) or shrunk (< 0) by this many
        # pixels along every edge's normal. 0, the default, is GL's rule (rasterize.py).
        self.coverage_offset = float(coverage_offset)
        if not abs(self.coverage_offset) <= 1.0:
            raise UserError(f"raster State: coverage_offset={coverage_offset!r}, expected -1 to 1 pixel")

    def blend_enabled(self, i):
        """Whether blending is on for draw buffer i."""
        if isinstance(self.blend, list):
            return self.blend[i] if i < len(self.blend) else False
        return self.blend
