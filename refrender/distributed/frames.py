"""An animation as tasks: frames in chunks, each chunk rendered from the simulation state at
its first frame, the frames handed back in order.

The client steps the simulation (about half a millisecond a frame, no rendering: it needs
only the particle start buffers) and sends each chunk the ``SimState`` at its first frame
as bytes, with the config as its canonical text; the worker restores that state on its
cached Scene (refrender.distributed.worker) and renders the chunk's frames one after the
other, as the serial run does, so every frame is byte-identical to it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

CHUNK_BYTES = 64 * 2 ** 20  # RGBA frames of one chunk held at once (a worker's result)
MAX_CHUNK = 16  # frames of a task, at most
CHUNKS_PER_WORKER = 4  # at least this many chunks per worker where there are frames enough


@dataclass(frozen=True)
class FramesJob:
    """Frames start .. start+count-1 of one config and camera."""

    config_text: str
    config_digest: str
    size: int
    yaw: float
    pitch: float
    start: int
    count: int
    state: bytes  # SimState.to_bytes() at frame start
    client: dict  # the client's refrender identity (refrender.distributed.worker.identity)
    png: bool = False  # frames as RGB PNG bytes (output.window_image), else RGBA arrays


def chunk_frames(frames: int, size: int, workers: int) -> int:
    """Frames per task: at most MAX_CHUNK and CHUNK_BYTES of frames, small enough that each
    worker gets CHUNKS_PER_WORKER chunks (load balance), at least 1."""
    by_memory = CHUNK_BYTES // (4 * size * size)
    by_balance = math.ceil(frames / (CHUNKS_PER_WORKER * max(1, workers)))
    return max(1, min(MAX_CHUNK, by_memory, by_balance))


def render_chunk(job: FramesJob) -> list:
    """The task: the chunk's frames as RGBA images (row 0 = top) or their RGB PNG files, in order.
    Encoding on the worker takes the PNG encoder off the client, which otherwise bounds the
    frame rate at large sizes (about as slow as rendering)."""
    from refrender.distributed.worker import cached_scene, check_identity
    from refrender.scene.frame.animation import SimState
    from refrender.scene.output import png_bytes, window_image

    check_identity(job.client)
    scene = cached_scene(job.config_text, job.config_digest)
    scene.animation.restore(SimState.from_bytes(job.state))
    frames = (scene.render(frame=k, yaw=job.yaw, pitch=job.pitch, size=job.size)
              for k in range(job.start, job.start + job.count))
    return [png_bytes(window_image(image)) for image in frames] if job.png else list(frames)


def frame_jobs(cfg, start: int, frames: int, yaw: float, pitch: float, chunk: int, png: bool = False):
    """The jobs of frames start .. start+frames-1, made as they are asked for (the simulation
    advances one chunk at a time)."""
    from refrender.distributed.worker import identity
    from refrender.scene.config import format_config
    from refrender.scene.frame.animation import Animation
    from refrender.scene.generate.assets import Assets, particle_starts

    animation = Animation(cfg, Assets(cfg, buffers=particle_starts(cfg)))
    text, digest, me = format_config(cfg, comments=False), cfg.digest(), identity()
    for first in range(start, start + frames, chunk):
        count = min(chunk, start + frames - first)
        state = animation.state_at(first).to_bytes()
        yield FramesJob(text, digest, cfg.winSize, yaw, pitch, first, count, state, me, png)


def render_frames(executor, cfg, start: int, frames: int, yaw: float, pitch: float, keep, chunk=None,
                  png: bool = False) -> None:
    """Render the frames on the executor, handing each to keep(index, image) in order."""
    from refrender.distributed.executor import task_failure

    chunk = chunk or chunk_frames(frames, cfg.winSize, executor.workers)
    index = 0
    for done in executor.map_ordered(render_chunk, frame_jobs(cfg, start, frames, yaw, pitch, chunk, png)):
        if done.error is not None:
            job = done.job
            raise task_failure(done.error, f"frames {job.start}-{job.start + job.count - 1}")
        for image in done.value:
            keep(index, image)
            index += 1


def render_on(spec: str, args, cfg, bar, keep, png: bool = False) -> int:
    """`refrender animate --dask`: the frames of args on the executor for spec, each handed to
    keep(index, image) in order; the bar says when the workers are ready, then advances once
    a frame, as the serial run's does."""
    from refrender.distributed.executor import open_executor

    def kept(index, image):
        keep(index, image)
        bar.advance(note=f"frame {args.start + index}")

    with open_executor(spec) as executor:
        bar.note(f"{executor.workers} worker(s) ready")
        render_frames(executor, cfg, args.start, args.frames, args.yaw, args.pitch, kept, args.chunk, png)
    return cfg.winSize
