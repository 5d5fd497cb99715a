"""Frames per second of `refrender animate` serially and on Dask LocalClusters; prints JSON.

    PYTHONPATH=. python tools/bench_dask.py [--size 64] [--frames 48] [--workers 1,2]

In one run, on one machine: the serial render (this process, the pipeline on all cores),
then a LocalCluster of each worker count (each worker's pipeline on cores / workers
threads, as `--dask local:N` runs it). For each: startup_s (cluster start, workers
importing refrender and loading the kernels from numba's disk cache: paid once per
cluster) and render_s (every frame, from the first task to the last frame handed back in
order, the per-worker Scene build included), fps = frames / render_s; then the same
frames again with the Scenes cached (render_scene_cached_s, fps_scene_cached: what each
further frame costs); and whether the frames are byte-identical to the serial run's.
The load average is read at the start and the end: other work on the machine shows
there. The numba cache is warmed first, in this process. On a machine with few cores
the serial run already uses them all (the pipeline's threads): the workers add no
cores there, only overhead (docs/distributed.md, "What it costs").
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import platform
import time


def serial(cfg, frames: int):
    """(seconds with the Scene build, seconds of the frames alone, digest of the frames)."""
    from refrender.scene.render import Scene

    start = time.perf_counter()
    scene = Scene(cfg)
    first = _digest(scene.render(frame=k) for k in range(frames))
    built = time.perf_counter()
    again = _digest(scene.render(frame=k) for k in range(frames))
    assert again == first
    return built - start, time.perf_counter() - built, first


def _digest(images) -> str:
    h = hashlib.sha256()
    for image in images:
        h.update(image.tobytes())
    return h.hexdigest()


def on_dask(cfg, frames: int, workers: int, chunk):
    """(startup seconds, seconds with the workers' Scene builds, seconds again with their Scenes
    cached, digest of the frames, the workers' pipeline thread counts)."""
    from refrender.distributed.executor import DaskExecutor
    from refrender.distributed.frames import render_frames

    start = time.perf_counter()
    executor = DaskExecutor(f"local:{workers}")
    try:
        executor.prepare()
        threads = sorted({i["pipeline_threads"] for i in executor.client.run(_identity).values()})
        times, digests = [time.perf_counter()], []
        for _ in range(2):
            h = hashlib.sha256()
            render_frames(executor, cfg, 0, frames, 0.0, 0.0, lambda i, image: h.update(image.tobytes()), chunk)
            times.append(time.perf_counter())
            digests.append(h.hexdigest())
    finally:
        executor.close()
    assert digests[0] == digests[1]
    return times[0] - start, times[1] - times[0], times[2] - times[1], digests[0], threads


def _identity():
    from refrender.distributed.worker import identity

    return identity()


def _figures(frames: int, first: float, again: float) -> dict:
    return {"render_s": round(first, 3), "fps": round(frames / first, 3),
            "render_scene_cached_s": round(again, 3), "fps_scene_cached": round(frames / again, 3)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--size", type=int, default=64, help="frame size in pixels (default 64)")
    parser.add_argument("--frames", type=int, default=48, help="frames per run (default 48)")
    parser.add_argument("--workers", default="1,2", help="worker counts, comma-separated (default 1,2)")
    parser.add_argument("--chunk", type=int, help="frames per task (default: refrender's choice)")
    args = parser.parse_args()
    load_start = os.getloadavg()

    import numba

    from refrender.distributed.worker import warm
    from refrender.scene.config import load_config

    warm()
    cfg = load_config().replace(winSize=args.size)
    first, again, serial_digest = serial(cfg, args.frames)
    runs = [{"workers": 0, "what": "serial, this process", "pipeline_threads": numba.get_num_threads(),
             **_figures(args.frames, first, again)}]
    for n in (int(w) for w in args.workers.split(",")):
        startup, first_n, again_n, digest, threads = on_dask(cfg, args.frames, n, args.chunk)
        runs.append({"workers": n, "what": f"--dask local:{n}", "pipeline_threads": threads,
                     "startup_s": round(startup, 3), **_figures(args.frames, first_n, again_n),
                     "speedup": round(first / first_n, 3), "speedup_scene_cached": round(again / again_n, 3),
                     "identical": digest == serial_digest})
    print(json.dumps({"size": args.size, "frames": args.frames, "cores": os.cpu_count(),
                      "machine": platform.machine(), "python": platform.python_version(),
                      "load_average_start": [round(x, 2) for x in load_start],
                      "load_average_end": [round(x, 2) for x in os.getloadavg()], "runs": runs}, indent=1))


if __name__ == "__main__":
    main()
