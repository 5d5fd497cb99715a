"""The word on stderr while numba compiles (refrender/compile_notice.py): only on a cache
miss, once, with a count of programs."""

import io
import types

from numba import njit

from refrender.compile_notice import MESSAGE, compile_notice


def test_a_compile_is_announced_once_and_a_warm_call_says_nothing():
    @njit                                   # a new function: numba must compile it
    def twice(x):
        return x + x

    out = io.StringIO()
    with compile_notice(programs=2, stream=out):
        twice(1)
        twice(2)                            # compiled already
    assert out.getvalue() == f"{MESSAGE}: 0/2 programs\n"
    out = io.StringIO()
    with compile_notice(programs=2, stream=out):
        twice(3)
    assert out.getvalue() == ""


def test_each_tile_kernel_counts_one_program_and_the_count_stops_at_the_total():
    out = io.StringIO()
    with compile_notice(programs=2, stream=out) as counter:
        def kernel(module):
            return types.SimpleNamespace(py_func=types.SimpleNamespace(__module__=module))
        counter.started()
        counter.ended(kernel("refrender.raster.clip"))                     # not a program
        counter.ended(kernel("refrender_kernels.shade_vertex_rows_ab12"))  # a program's vertex stage
        counter.ended(kernel("refrender_kernels.shade_tiles_cd34"))
        counter.ended(kernel("refrender_kernels.shade_tiles_ef56"))
        counter.ended(kernel("refrender_kernels.shade_tiles_0789"))        # beyond the total
    assert out.getvalue().splitlines() == [f"{MESSAGE}: {k}/2 programs" for k in (0, 1, 2)]


def test_quiet_says_nothing():
    @njit
    def thrice(x):
        return 3 * x

    with compile_notice(enabled=False) as counter:
        thrice(1)
    assert counter is None


def test_the_notice_counts_the_scenes_programs():
    """compile_notice.SCENE_PROGRAMS is written out so that the notice and the compile helper
    need not import the scene; it must stay the scene's count."""
    from refrender.compile_notice import SCENE_PROGRAMS
    from refrender.scene.shaders.programs import SCENE_PROGRAMS as programs

    assert SCENE_PROGRAMS == len(programs)
