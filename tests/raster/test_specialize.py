"""The per-program kernel cache (refrender/raster/engine/specialize.py) and the thread pool
(refrender/raster/engine/threads.py): same results as calling the kernel directly, disk-cached
across processes, and every item run exactly once whatever the thread count."""

import subprocess
import sys
import textwrap
from pathlib import Path

import numba
import numpy as np
import pytest
from numba import njit

import kernels_for_tests as K
from refrender.raster.engine.specialize import bind
from refrender.raster.engine.threads import parallel_chunks

HERE = Path(__file__).resolve().parent


def test_bound_kernel_equals_the_kernel_with_its_shader():
    values = np.arange(10, dtype=np.float32)
    direct, bound = np.zeros_like(values), np.zeros_like(values)
    K.scale_rows(K.triple, 0, 10, values, direct)
    bind(K.scale_rows, K.triple)(0, 10, values, bound)
    assert np.array_equal(direct, bound) and bound[3] == 9.0


def test_shader_that_cannot_be_imported_still_works():
    @njit
    def plus_one(x):
        return x + np.float32(1)

    values = np.arange(5, dtype=np.float32)
    out = np.zeros_like(values)
    bind(K.scale_rows, plus_one)(0, 5, values, out)
    assert np.array_equal(out, values + 1)


def test_second_process_loads_the_program_from_the_disk_cache(tmp_path):
    script = textwrap.dedent(f"""
        import sys, numpy as np
        sys.path.insert(0, {str(HERE)!r})
        import kernels_for_tests as K
        from refrender.raster.engine.specialize import bind
        run = bind(K.scale_rows, K.triple)
        out = np.zeros(4, np.float32)
        run(0, 4, np.arange(4, dtype=np.float32), out)
        print(sum(run.stats.cache_hits.values()), out.tolist())
    """)
    env = {"REFRENDER_CACHE_DIR": str(tmp_path), "PATH": "/usr/bin:/bin"}
    env.pop("NUMBA_CACHE_DIR", None)
    first, second = (subprocess.run([sys.executable, "-c", script], env=env, capture_output=True,
                                    text=True, check=True).stdout.split(maxsplit=1) for _ in range(2))
    assert first[0] == "0" and second[0] == "1"  # compiled, then loaded
    assert first[1] == second[1] == "[0.0, 3.0, 6.0, 9.0]\n"


@pytest.mark.parametrize("n", [0, 1, 7, 100, 1000])
@pytest.mark.parametrize("threads", [1, 2])
def test_parallel_chunks_runs_every_item_once(n, threads):
    seen = np.zeros(n, np.int64)

    def kernel(lo, hi, arr):
        for i in range(lo, hi):
            arr[i] += 1

    old = numba.get_num_threads()
    numba.set_num_threads(threads)
    try:
        parallel_chunks(kernel, n, seen)
    finally:
        numba.set_num_threads(old)
    assert np.all(seen == 1)


def test_texture_handle_sees_its_storage_and_keeps_it_alive():
    """Handles carry the storage's address, not a counted reference (sampling.TextureHandle):
    a write to the storage shows in the next lookup, and the handle keeps the storage alive
    after its Texture is gone."""
    import gc

    from refrender import raster as gl

    tex = gl.Texture(gl.TEXTURE_2D, 2, 2).set_parameters(min_filter=gl.NEAREST, mag_filter=gl.NEAREST)
    h = tex.handle()
    tex.storage[0, 1, 0] = (255, 0, 51, 255)          # texel (i=0, j=1)
    del tex
    gc.collect()
    _ = [np.full((2, 2, 1, 4), 7, np.uint8) for _ in range(100)]   # reuse freed memory, if any
    got = gl.sample(h, np.array([[0.25, 0.75]], np.float32))[0]
    inv255 = np.float32(1.0 / 255.0)                   # eq. 2.1 the llvmpipe way: c * (1/255)
    expected = np.array([255, 0, 51, 255], np.float32) * inv255
    assert np.array_equal(got, expected)
