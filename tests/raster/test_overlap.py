"""Draws inside gl.overlapped() (refrender/raster/engine/overlap.py): a draw's tile stage
runs on the pool's threads while this thread sets up the next draw, and the bytes are
those of running every draw to its end before the next (GL 4.3 §2.1).

The sequence makes every hazard the module guards against matter: two blended draws into
one framebuffer (their order changes the bytes), a draw that samples as a texture what an
earlier draw rendered (render to texture), a read-back of depth and a clear of the
framebuffer a pending draw renders into, and a draw whose vertices are the pixels of the
pending draw's float target (render to vertex buffer). The expected bytes are the same calls outside
the block (each draw to its end), on one and on two threads.
"""

import threading

import numba
import numpy as np
import pytest

from refrender import raster as gl
from refrender.raster.engine import overlap

from shaders_for_tests import fs_inputs, fs_textures, program


def _triangles(rng, n):
    clip = np.concatenate([rng.uniform(-1.2, 1.2, (3 * n, 2)), rng.uniform(-0.9, 0.9, (3 * n, 1)),
                           np.ones((3 * n, 1))], 1)
    return np.concatenate([clip, rng.uniform(0, 1, (3 * n, 4))], 1).astype(np.float32)


def _run(overlapped: bool, threads: int, seen_pending: list):
    old = numba.get_num_threads()
    numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
    try:
        rng = np.random.default_rng(7)
        size = 150
        target = gl.Texture(gl.TEXTURE_2D, size, size)               # RGBA8, rendered into
        target.set_parameters(min_filter=gl.LINEAR, mag_filter=gl.LINEAR)
        cube = gl.Texture(gl.TEXTURE_CUBE_MAP, 8, 8, data=rng.integers(0, 256, (6, 8, 8, 4), dtype=np.uint8))
        vol = gl.Texture(gl.TEXTURE_3D, 4, 4, depth=4, data=rng.integers(0, 256, (4, 4, 4, 4), dtype=np.uint8))
        fb_a = gl.Framebuffer(size, size, colors=[target.storage[0]], depth=gl.DEPTH_COMPONENT24)
        fb_b = gl.Framebuffer(size, size, colors=[gl.RGBA8, gl.RGBA8], depth=gl.DEPTH_COMPONENT24)
        state = gl.State(depth_test=True, depth_func=gl.LEQUAL, blend=True, blend_src=gl.SRC_ALPHA,
                         blend_dst=gl.ONE_MINUS_SRC_ALPHA)
        colours, sampling = program(4, fs_inputs), program(4, fs_textures, n_outputs=2)
        a1, a2, b1, b2 = (_triangles(rng, 300) for _ in range(4))
        textures = (cube.handle(), vol.handle(), target.handle())

        def pending():
            seen_pending.append(overlap.pending())

        # a float target whose pixels, 8 floats a vertex, are the next draw's vertices
        fb_v = gl.Framebuffer(2 * 60, 90, colors=[gl.RGBA32F], depth=None)
        opaque = gl.State()

        block = gl.overlapped() if overlapped else _nothing()
        with block:
            fb_a.clear(color=(0.2, 0.1, 0.0, 1.0), depth=1.0)
            fb_b.clear(color=(0.0, 0.0, 0.3, 1.0), depth=1.0)
            fb_v.clear(color=(0.5, 0.5, 0.5, 1.0))
            gl.draw_arrays(fb_a, state, colours, gl.TRIANGLES, 0, len(a1), attribs=a1)
            pending()
            gl.draw_arrays(fb_b, state, sampling, gl.TRIANGLES, 0, len(b1), attribs=b1, textures=textures)
            gl.draw_arrays(fb_a, state, colours, gl.TRIANGLES, 0, len(a2), attribs=a2)    # over a1
            pending()
            depth_a = fb_a.read_depth()                   # a1 and a2's depths
            fb_a.clear(color=(0.0, 0.0, 0.0, 0.0), depth=None)
            gl.draw_arrays(fb_b, state, sampling, gl.TRIANGLES, 0, len(b2), attribs=b2, textures=textures)
            gl.draw_arrays(fb_v, opaque, colours, gl.TRIANGLES, 0, len(a1), attribs=a1)
            vertices = fb_v.color[0].reshape(-1, 8)[:5400]  # a view: render to vertex buffer
            gl.draw_arrays(fb_a, state, colours, gl.TRIANGLES, 0, len(vertices), attribs=vertices)
        assert not overlap.pending()
        return [a.copy() for a in (*fb_a.color, fb_a.depth, *fb_b.color, fb_b.depth, depth_a)]
    finally:
        numba.set_num_threads(old)


class _nothing:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


@pytest.mark.parametrize("threads", [1, 2])
def test_overlapped_draws_give_the_bytes_of_draws_run_to_their_end(threads):
    seen = []
    want = _run(False, threads, [])
    got = _run(True, threads, seen)
    assert all(np.array_equal(w, g) for w, g in zip(want, got))
    if threads > 1 and numba.config.NUMBA_NUM_THREADS > 1:
        assert all(seen)                 # a stage was left pending: the overlap was exercised
    else:
        assert not any(seen)             # one thread: each draw runs to its end


class _Recorded:
    """A stand-in for a pending stage (engine/threads.Items) that records being finished."""

    def __init__(self):
        self.joined = False

    def join(self):
        self.joined = True


def test_a_draw_reading_what_the_pending_stage_writes_finishes_it_first(monkeypatch):
    target = np.zeros((4, 8, 8, 4), np.uint8)
    for reads, finishes in (([target[1]], True), ([target[2, 3:5]], True), ([np.zeros(3)], False), ([], False)):
        stage = _Recorded()
        monkeypatch.setattr(overlap._state, "pending", stage)
        monkeypatch.setattr(overlap._state, "writes", (target[1:3],))
        overlap.finish_if_sharing(reads)
        assert stage.joined == finishes and overlap.pending() != finishes


def test_an_error_in_a_pending_stage_is_raised_by_the_call_that_finishes_it():
    old = numba.get_num_threads()
    numba.set_num_threads(min(2, numba.config.NUMBA_NUM_THREADS))
    try:
        if numba.get_num_threads() < 2:
            pytest.skip("one thread: no stage is left pending")

        def failing(counters, n):
            if threading.current_thread() is not threading.main_thread():
                counters[0] = n
                raise ValueError("a tile failed")
            return 0

        with pytest.raises(ValueError, match="a tile failed"):
            with gl.overlapped():
                overlap.run_items(failing, 4, (), ())
                assert overlap.pending()
        assert not overlap.pending()
    finally:
        numba.set_num_threads(old)


def test_each_calling_thread_has_its_own_pending_stage():
    """A stage left pending by one thread is not finished, or seen, by another's calls."""
    seen = {}

    def other():
        seen["pending"] = overlap.pending()
        with gl.overlapped():
            seen["inside"] = overlap.pending()

    stage = _Recorded()
    overlap._state.pending, overlap._state.writes = stage, ()
    try:
        t = threading.Thread(target=other)
        t.start()
        t.join()
        assert seen == {"pending": False, "inside": False} and not stage.joined and overlap.pending()
    finally:
        overlap.finish()
    assert stage.joined
