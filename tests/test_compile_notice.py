"""The word on stderr while numba compiles (refrender/compile_notice.py): only on a cache
miss, with a count of programs (less those cached), of functions and the seconds since the
first, again at each program and while other functions go on compiling. The clock is a fake
one: tests never time anything."""

import io
import types

import pytest
from numba import njit

from refrender import compile_notice as notice
from refrender.compile_notice import MESSAGE, UPDATE_S, compile_notice


class Clock:
    def __init__(self):
        self.now = 0.0

    def __call__(self):
        return self.now


def kernel(module):
    """A stand-in for a numba dispatcher whose function is defined in module."""
    return types.SimpleNamespace(py_func=types.SimpleNamespace(__module__=module))


@pytest.fixture(autouse=True)
def empty_cache(tile_kernels):
    """No tile kernel cached (cached_tile_kernels reads NUMBA_CACHE_DIR: conftest.py)."""
    return tile_kernels


def test_a_compile_is_announced_once_and_a_warm_call_says_nothing():
    @njit                                   # a new function: numba must compile it
    def twice(x):
        return x + x

    out = io.StringIO()
    with compile_notice(programs=2, stream=out, clock=Clock()):
        twice(1)
        twice(2)                            # compiled already
    assert out.getvalue() == f"{MESSAGE}: 0/2 programs, 0 functions, 0 s\n"
    out = io.StringIO()
    with compile_notice(programs=2, stream=out, clock=Clock()):
        twice(3)
    assert out.getvalue() == ""


def test_each_tile_kernel_counts_one_program_and_the_count_stops_at_the_total():
    out, clock = io.StringIO(), Clock()
    with compile_notice(programs=2, stream=out, clock=clock) as counter:
        counter.started()
        counter.ended(kernel("refrender.raster.clip"))                     # not a program
        counter.ended(kernel("refrender_kernels.shade_vertex_rows_ab12"))  # a program's vertex stage
        clock.now = 3.0
        counter.ended(kernel("refrender_kernels.shade_tiles_cd34"))
        counter.ended(kernel("refrender_kernels.shade_tiles_ef56"))
        counter.ended(kernel("refrender_kernels.shade_tiles_0789"))        # beyond the total: a function
    assert out.getvalue().splitlines() == [f"{MESSAGE}: 0/2 programs, 0 functions, 0 s",
                                           f"{MESSAGE}: 1/2 programs, 3 functions, 3 s",
                                           f"{MESSAGE}: 2/2 programs, 4 functions, 3 s"]
    assert counter.functions == 5


def test_the_line_comes_again_while_other_functions_compile():
    """Not stuck at '0/7 programs' while the asset generators and the shared stages compile."""
    out, clock = io.StringIO(), Clock()
    with compile_notice(programs=7, stream=out, clock=clock) as counter:
        for t in (0.0, 1.0, UPDATE_S - 1, UPDATE_S + 1, UPDATE_S + 2, 2 * UPDATE_S + 1):
            clock.now = t
            counter.ended(kernel("refrender.scene.generate.noise"))
    assert out.getvalue().splitlines() == [f"{MESSAGE}: 0/7 programs, 0 functions, 0 s",
                                           f"{MESSAGE}: 0/7 programs, 4 functions, {UPDATE_S + 1:.0f} s",
                                           f"{MESSAGE}: 0/7 programs, 6 functions, {2 * UPDATE_S + 1:.0f} s"]


def test_programs_in_the_cache_are_not_counted(empty_cache):
    """A cache that holds some tile kernels: the rest are counted; one that holds them all (a
    new install path with a warm cache, which compiles refrender's own functions again, not
    the generated kernels) gives the functions and seconds alone. A tile kernel of an older
    version (its module binds a unit since edited: one program's shaders) is not cached."""
    for k in range(5):
        empty_cache.add(f"shade_tiles_{k:024x}")
    empty_cache.add(f"shade_tiles_{5:024x}", current=False)
    assert notice.cached_tile_kernels() == 5
    out = io.StringIO()
    with compile_notice(programs=7, stream=out, clock=Clock()) as counter:
        counter.ended(kernel("refrender_kernels.shade_tiles_cd34"))
    assert out.getvalue().splitlines()[-1] == f"{MESSAGE}: 1/2 programs, 1 function, 0 s"
    for k in range(5, 7):
        empty_cache.add(f"shade_tiles_{k:024x}")
    out = io.StringIO()
    with compile_notice(programs=7, stream=out, clock=Clock()) as counter:
        counter.ended(kernel("refrender.raster.clip"))
    assert out.getvalue().splitlines() == [f"{MESSAGE}: 0 functions, 0 s"]


def test_quiet_says_nothing():
    @njit
    def thrice(x):
        return 3 * x

    with compile_notice(enabled=False) as counter:
        thrice(1)
    assert counter is None


def test_the_notice_counts_the_scenes_programs():
    """The CLI's count is the draw table's programs (of one pass for `refrender gbuffer`),
    read at the first compile: nothing before it imports the scene."""
    from refrender.cli import scene_programs
    from refrender.scene.shaders.programs import SCENE_PROGRAMS as programs

    assert scene_programs() == len(programs) == 9
    assert scene_programs("static") == 3 and scene_programs("animated") == 5


def test_a_count_given_as_a_function_is_read_at_the_first_compile():
    @njit
    def five(x):
        return 5 * x

    calls = []
    out = io.StringIO()
    with compile_notice(programs=lambda: calls.append(1) or 4, stream=out, clock=Clock()):
        assert calls == []
        five(1)
    assert calls == [1] and "0/4 programs" in out.getvalue()
