"""Cross-check of point rasterization against Mesa llvmpipe, bit for bit (GL 4.3 core §14.4,
§14.4.1, §13.5 points' clipping; GLSL 4.30 §7.1 gl_PointSize, gl_PointCoord).

Seeded points at random sub-pixel positions, some outside the clip volume (discarded whole) and
some with their square across the viewport's or the framebuffer's edge, with w_c from 0.5 to 3
(so that the perspective-corrected gl_PointCoord and varyings are not trivially exact), sizes
integer and not (1.5, 2.3, 7.9, 16, below 1, above 255), plus points whose snapped position is
an exact half of 1/256 pixel (util_iround's ties). Two passes on each pipeline: depth test (LESS,
DEPTH24) with SRC_ALPHA / ONE_MINUS_SRC_ALPHA blending into the RGBA8 target and gl_PointCoord
into an RGBA32F one; then ONE + ONE into both without a depth test, so that every fragment of
every point counts. RGBA8 bytes, RGBA32F bits and the depth buffer must be identical.
"""

import numpy as np
import pytest

import gltwin
from refrender import raster as gl
from shaders_for_tests import POINT_GLSL_FS, POINT_GLSL_VS, point_program

pytestmark = pytest.mark.llvmpipe

SEED = 1451
SPECIAL_SIZES = (1.0, 1.5, 2.3, 7.9, 16.0, 0.3, 0.75, 2.0, 300.0, 255.5, 4.0 + 1 / 512)


def random_points(rng, n, vp_w, vp_h):
    """(n, 9) rows: clip position (w_c in [0.5, 3], x, y up to 1.15 w_c, z up to 1.05 w_c),
    colour, size."""
    w = rng.uniform(0.5, 3.0, n)
    xy = rng.uniform(-1.15, 1.15, size=(n, 2)) * w[:, None]
    z = rng.uniform(-1.05, 1.05, n) * w
    colour = rng.uniform(0.0, 1.0, size=(n, 4))
    kind = rng.integers(0, 3, n)
    size = np.where(kind == 0, rng.integers(1, 21, n).astype(np.float64),
                    np.where(kind == 1, rng.choice(SPECIAL_SIZES, n), rng.uniform(0.1, 24.0, n)))
    return np.concatenate([xy, z[:, None], w[:, None], colour, size[:, None]], 1).astype(np.float32)


def tie_points(rng, n, vp_w, vp_h):
    """Points (w_c = 1) whose 256 (x_w - 1/2) and 256 (y_w - 1/2) end in exactly 1/2, so that
    util_iround's rounding of halves (away from zero) decides their squares."""
    k = rng.integers(256, 256 * (min(vp_w, vp_h) - 1), size=(n, 2))
    window = (k + 0.5) / 256 + 0.5                      # viewport-relative window x, y
    xd = (window[:, 0] - vp_w / 2) / (vp_w / 2)
    yd = (window[:, 1] - vp_h / 2) / (vp_h / 2)
    rows = np.zeros((n, 9))
    rows[:, 0], rows[:, 1], rows[:, 2], rows[:, 3] = xd, yd, rng.uniform(-0.9, 0.9, n), 1.0
    rows[:, 4:8] = rng.uniform(0.0, 1.0, size=(n, 4))
    rows[:, 8] = rng.choice((1.0, 2.0, 3.0, 2.5, 1.5 + 1 / 256), n)
    return rows.astype(np.float32)


CASES = [  # (framebuffer width, height, viewport, origin, program_point_size, sizes above 24)
    (64, 64, None, gl.UPPER_LEFT, True, True),
    (37, 29, None, gl.LOWER_LEFT, True, True),
    (64, 64, (5, 7, 37, 29), gl.UPPER_LEFT, True, True),
    (37, 29, (-6, 3, 40, 32), gl.LOWER_LEFT, True, True),
    (64, 64, (0, 0, 64, 64), gl.UPPER_LEFT, False, True),
    (64, 64, None, gl.LOWER_LEFT, True, False),     # no point covers the framebuffer: small ones show
    (37, 29, (3, -2, 37, 29), gl.UPPER_LEFT, True, False),
]


@pytest.mark.parametrize("width, height, viewport, origin, program_size, huge", CASES)
def test_points_bit_identical(twin, width, height, viewport, origin, program_size, huge):
    rng = np.random.default_rng([SEED, width, height, len(viewport or ()), huge])
    vp_w, vp_h = (viewport[2], viewport[3]) if viewport else (width, height)
    attribs = np.concatenate([random_points(rng, 400, vp_w, vp_h), tie_points(rng, 60, vp_w, vp_h)])
    if not huge:
        big = attribs[:, 8] > 24.0
        attribs[big, 8] = rng.uniform(0.1, 6.0, np.count_nonzero(big))
    common = dict(viewport=viewport, point_sprite_coord_origin=origin, program_point_size=program_size,
                  point_size=2.3 if program_size is False else 1.0)
    passes = [gl.State(depth_test=True, blend=[True, False], blend_src=gl.SRC_ALPHA,
                       blend_dst=gl.ONE_MINUS_SRC_ALPHA, **common),
              gl.State(blend=True, blend_src=gl.ONE, blend_dst=gl.ONE, **common)]
    prog, gl_prog = point_program(), twin.program(POINT_GLSL_VS, POINT_GLSL_FS)
    name = f"points {width}x{height} viewport {viewport} origin {origin:#x} program size {program_size}"
    for k, state in enumerate(passes):
        ours, theirs = twin.framebuffer_pair(width, height, colors=(gl.RGBA8, gl.RGBA32F),
                                             depth=gl.DEPTH_COMPONENT24, color=(0.1, 0.2, 0.3, 0.4))
        gl.draw_arrays(ours, state, prog, gl.POINTS, 0, len(attribs), attribs=attribs)
        twin.draw_arrays(theirs, state, gl_prog, gl.POINTS, 0, len(attribs), attribs=attribs)
        drawn = np.count_nonzero(theirs.color[1][..., 3] != np.float32(0.4))     # the clear's alpha
        print(f"{name} pass {k}: {drawn} of {width * height} pixels drawn")
        exact8, total8, _, _ = gltwin.compare(f"{name} pass {k} RGBA8", ours.color[0], theirs.color[0])
        bits = [c.view(np.uint32) for c in (np.asarray(ours.color[1]), theirs.color[1])]
        exactf, totalf, _, _ = gltwin.compare(f"{name} pass {k} RGBA32F bits", *bits)
        exactd, totald, _, _ = gltwin.compare(f"{name} pass {k} depth", ours.depth, theirs.depth)
        assert drawn > 0
        assert (exact8, exactf, exactd) == (total8, totalf, totald), (
            f"differ at {np.argwhere(np.any(bits[0] != bits[1], axis=-1))[:8][:, ::-1].tolist()} (x, y)")
