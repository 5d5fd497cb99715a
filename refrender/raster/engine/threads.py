"""Running a stage's kernel on several threads without changing a byte of its output.

The stages that call user shaders (vertex, geometry, tiles) split their work into
independent items (vertices, points, 64x64 tiles: disjoint outputs, §2.1 order
kept within each) and run ``kernel(lo, hi, ...)`` over chunks of items on a pool
of Python threads; the kernels are numba ``nogil`` functions, so the threads run
in parallel. Unlike numba's ``prange`` this lets the kernels be disk-cached
(refrender/raster/engine/specialize.py) and compiles several times faster. The thread
count is numba's (``NUMBA_NUM_THREADS``, ``numba.set_num_threads``).
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import itertools

import numba
import numpy as np

_POOL: ThreadPoolExecutor | None = None
_POOL_SIZE = 0


def _pool(n: int) -> ThreadPoolExecutor:
    global _POOL, _POOL_SIZE
    if _POOL is None or _POOL_SIZE < n:
        _POOL = ThreadPoolExecutor(max_workers=n, thread_name_prefix="refrender")
        _POOL_SIZE = n
    return _POOL


def parallel_chunks(kernel, n_items: int, *args, min_chunk: int = 1,
                    chunks_per_thread: int = 8) -> None:
    """kernel(lo, hi, *args) over [0, n_items) in chunks; returns when all are done.

    Chunks are independent by the caller's contract, so the result does not depend
    on how many threads run them or in which order they finish. Each thread, this one and
    (threads - 1) of the pool's, takes the next chunk not yet taken. Every thread gets the
    same arguments: texture handles hold no reference count (sampling.TextureHandle), so
    sharing them costs nothing. This thread waits only for pool threads that have started:
    one that starts later (the pool busy with a tile stage left running, engine/overlap.py)
    finds every chunk taken.
    """
    if n_items <= 0:
        return
    threads = numba.get_num_threads()
    n_chunks = min(max(1, n_items // max(min_chunk, 1)), threads * chunks_per_thread)
    if threads <= 1 or n_chunks <= 1:
        kernel(0, n_items, *args)
        return
    threads = min(threads, n_chunks)
    # An empty call on this thread first: it compiles the kernel for these argument types
    # here, instead of in a worker while the others wait on numba's compiler lock (at
    # 800 px that wait cost 45 s of a cold render).
    kernel(0, 0, *args)
    bounds = [n_items * k // n_chunks for k in range(n_chunks + 1)]

    next_chunk = itertools.count()  # next() on it is atomic under the GIL: dynamic scheduling

    def work():
        for k in iter(lambda: next(next_chunk), None):
            if k >= n_chunks:
                return
            kernel(bounds[k], bounds[k + 1], *args)

    pool = _pool(threads - 1)
    futures = [pool.submit(work) for _ in range(threads - 1)]
    try:
        work()
    finally:        # every chunk is taken: wait for those still being run
        _settle(futures, wait=True)


def _settle(futures, wait: bool) -> None:
    """Cancel the pool tasks that have not started (they could take no work now); with wait,
    wait for those that did, raising their errors."""
    for f in futures:
        if not f.cancel() and wait:
            f.result()


def parallel_items(kernel, n_items: int, *args) -> None:
    """kernel(counters, n_items, *args) on this thread and on up to (threads - 1) pool threads
    at once; returns when all n_items items are done.

    The kernel takes its items one at a time with ``k = fetch_add(counters, 0, 1)``
    (engine/atomic.py) until k >= n_items, adds 1 to ``counters[1]`` after each item it
    finishes and returns ``fetch_add(counters, 1, 0)``, the items done so far. Every thread
    makes one call, so a draw pays numba's dispatcher (about 15 us for a tile kernel's
    arguments) once a thread, not once a chunk, and this thread works too instead of waking
    two pool threads and waiting for them: on this machine a small draw's tiles took ten
    times longer on two threads than on one (0.39 against 0.04 ms, the bubbles), the pool's
    hand-off being the difference. This thread waits for the pool only while items are
    unfinished; otherwise the pool tasks not started yet (they would find nothing to take)
    are cancelled. Items are independent by the caller's contract, so which thread
    does which does not change a byte.
    """
    start_items(kernel, n_items, *args).join()


class Items:
    """Items under way on the pool (start_items); join() takes part and waits for the rest."""

    def __init__(self, kernel, n_items, args, counters, futures):
        self.kernel, self.n_items, self.args = kernel, n_items, args
        self.counters, self.futures = counters, futures

    def join(self) -> None:
        """Take the items left on this thread, then wait while any is unfinished (on an error
        too: no thread is still writing when this returns or raises)."""
        if self.n_items <= 0:
            return
        done = 0
        try:
            done = self.kernel(self.counters, self.n_items, *self.args)
        finally:
            if done < self.n_items:         # a pool task is on an item, or failed
                for f in self.futures:
                    f.result()
            else:                           # nothing left to take for a task not yet started
                _settle(self.futures, wait=False)
        self.n_items = 0


def start_items(kernel, n_items: int, *args) -> Items:
    """parallel_items's first half: up to (threads - 1) pool threads start taking items, and
    this thread goes on; Items.join() is the second half."""
    counters = np.zeros(2, np.int64)           # [next item to take, items done]
    helpers = min(numba.get_num_threads(), n_items) - 1 if n_items > 0 else 0
    pool = _pool(helpers) if helpers > 0 else None
    futures = [pool.submit(kernel, counters, n_items, *args) for _ in range(helpers)]
    return Items(kernel, n_items, args, counters, futures)
