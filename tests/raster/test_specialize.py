"""The per-program kernel cache (refrender/raster/engine/specialize.py) and the thread pool
(refrender/raster/engine/threads.py, engine/atomic.py): same results as calling the kernel
directly, disk-cached across processes, and every item run exactly once whatever the thread
count."""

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
from refrender.raster.engine.atomic import fetch_add
from refrender.raster.engine.threads import parallel_chunks, parallel_items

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


def test_parallel_chunks_does_not_wait_for_a_pool_thread_busy_elsewhere():
    """With every pool thread busy (a tile stage left running, engine/overlap.py), this thread
    runs all the chunks and returns, instead of waiting for a pool thread to come free."""
    import threading
    import time

    from refrender.raster.engine import threads as T

    old = numba.get_num_threads()
    numba.set_num_threads(min(2, numba.config.NUMBA_NUM_THREADS))
    try:
        if numba.get_num_threads() < 2:
            pytest.skip("one thread: no pool")
        pool = T._pool(1)
        release = threading.Event()
        blockers = [pool.submit(release.wait, 10) for _ in range(T._POOL_SIZE)]
        seen = np.zeros(50, np.int64)

        def kernel(lo, hi, arr):
            arr[lo:hi] += 1

        start = time.perf_counter()
        parallel_chunks(kernel, 50, seen)
        elapsed = time.perf_counter() - start
        release.set()
        for b in blockers:
            b.result()
        assert np.all(seen == 1) and elapsed < 5
    finally:
        numba.set_num_threads(old)


@njit(nogil=True)
def _take_items(counters, n, seen, spin):
    """A parallel_items kernel: each item marked once, with a little work so threads overlap."""
    while True:
        k = fetch_add(counters, 0, 1)
        if k >= n:
            break
        acc = 0
        for i in range(spin):
            acc += i ^ k
        seen[k] += 1 + (acc & 0)
        fetch_add(counters, 1, 1)
    return fetch_add(counters, 1, 0)


def test_fetch_add_returns_the_old_value():
    @njit
    def twice(c):
        return fetch_add(c, 1, 5), fetch_add(c, 1, np.int32(-2)), c[1]

    assert twice(np.array([7, 10], np.int64)) == (10, 15, 13)


@pytest.mark.parametrize("n", [0, 1, 2, 7, 100, 5000])
@pytest.mark.parametrize("threads", [1, 2, 3])
def test_parallel_items_runs_every_item_once(n, threads):
    """Every item taken by exactly one thread (an item taken twice would show as 2), with the
    calling thread working and pool threads that may start after the last item is gone."""
    old = numba.get_num_threads()
    numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
    try:
        for spin in (0, 2000):
            seen = np.zeros(n, np.int64)
            parallel_items(_take_items, n, seen, spin)
            assert np.all(seen == 1)
    finally:
        numba.set_num_threads(old)


def test_parallel_items_waits_for_a_pool_thread_still_on_an_item_and_raises_its_error():
    import threading
    import time

    lock, taken = threading.Lock(), threading.Event()

    def slow(counters, n, out):        # a Python stand-in for a kernel: the pool thread is slow
        if threading.current_thread() is threading.main_thread():
            taken.wait(10)             # the pool thread takes the first item
        with lock:
            k = counters[0]
            counters[0] += 1
        taken.set()
        if k < n:
            if threading.current_thread() is threading.main_thread():
                time.sleep(0.1)
            else:
                time.sleep(0.5)
                out[k] = 1             # the pool thread's item, written late
            with lock:
                counters[1] += 1
        return counters[1]

    old = numba.get_num_threads()
    numba.set_num_threads(min(2, numba.config.NUMBA_NUM_THREADS))
    try:
        if numba.get_num_threads() < 2:
            pytest.skip("one thread: no pool thread to wait for")
        for _ in range(3):
            out = np.zeros(2, np.int64)
            taken.clear()
            parallel_items(slow, 2, out)
            assert out.sum() == 1      # the pool thread's item, written before parallel_items returned

        def failing(counters, n):
            if threading.current_thread() is not threading.main_thread():
                counters[0] = n
                raise ValueError("a pool thread failed")
            time.sleep(0.2)
            return 0                   # nothing done: parallel_items must look at the pool thread

        with pytest.raises(ValueError, match="pool thread failed"):
            parallel_items(failing, 3)
    finally:
        numba.set_num_threads(old)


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
