"""draw_elements(primitives=...): a subset of the draw's triangles, for speed only (the caller
certifies that the others are wholly outside one clip plane, raster/engine/cull.py); the
triangles drawn keep the whole draw's primitive and instance ids, and their order."""

import numpy as np
import pytest

from refrender import raster as gl
from refrender.errors import UserError
from shaders_for_tests import program

QUAD = np.array([[-1, -1, 0, 1, 1, 0, 0, 1], [1, -1, 0, 1, 0, 1, 0, 1],
                 [1, 1, 0, 1, 0, 0, 1, 1], [-1, 1, 0, 1, 1, 1, 1, 1]], np.float32)
INDICES = np.array([0, 1, 2, 0, 2, 3], np.uint32)     # triangle 1 covers the upper-left half


def _draw(fb, **kw):
    return gl.draw_elements(fb, gl.State(), program(4), gl.TRIANGLES, INDICES, attribs=QUAD, trace=(1, 6), **kw)


@pytest.mark.parametrize("instances, primitives, ids", [(1, [1], [(1, 0)]), (2, [1, 3], [(1, 0), (1, 1)]),
                                                        (2, [3], [(1, 1)])])
def test_selected_triangles_keep_their_ids(instances, primitives, ids):
    fb = gl.Framebuffer(8, 8, colors=[gl.RGBA8], depth=None)
    rows = _draw(fb, instance_count=instances, primitives=np.array(primitives))
    assert [(r["primitive"], r["instance"]) for r in rows] == ids
    whole = gl.Framebuffer(8, 8, colors=[gl.RGBA8], depth=None)
    _draw(whole, instance_count=instances)
    assert np.array_equal(fb.color[0][4:, :4], whole.color[0][4:, :4])   # triangle 1's corner


@pytest.mark.parametrize("primitives", [[1, 0], [2], [-1]])
def test_primitives_must_be_increasing_and_in_range(primitives):
    fb = gl.Framebuffer(8, 8, colors=[gl.RGBA8], depth=None)
    with pytest.raises(UserError):
        _draw(fb, primitives=np.array(primitives))
