"""The scene's golden suite rendered as tasks on the executor (pytest ``--golden-dask SPEC``).

Each case of refrender.scene.golden_cases is one task: a worker renders it with its cached
Scene of the config (refrender.distributed.worker.cached_scene: assets and static pass
built once per worker) and hands back the image and arrays; the client checks them
against tests/golden with the golden store, as a serial run does, so update modes,
reports and review pages work the same. The cases come back in order.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class GoldenJob:
    case: object  # refrender.scene.golden_cases.GoldenCase
    config_text: str
    config_digest: str
    client: dict  # the client's refrender identity


def render_golden(job: GoldenJob) -> dict:
    """The task: render_case() of one case on this worker."""
    from refrender.distributed.worker import cached_scene, check_identity
    from refrender.scene.golden_cases import render_case

    check_identity(job.client)
    return render_case(cached_scene(job.config_text, job.config_digest), job.case)


def render_goldens(executor, cfg, cases) -> dict:
    """{case id: render_case() output} of every case, rendered on the executor; a task's
    error is raised, naming its case (refrender.distributed.executor.task_failure)."""
    from refrender.distributed.executor import task_failure
    from refrender.distributed.worker import identity
    from refrender.scene.config import format_config

    text, me = format_config(cfg, comments=False), identity()
    jobs = (GoldenJob(case, text, cfg.digest(), me) for case in cases)
    out = {}
    for done in executor.map_ordered(render_golden, jobs):
        if done.error is not None:
            raise task_failure(done.error, f"golden case {done.job.case.id}") from done.error
        out[done.job.case.id] = done.value
    return out
