"""`refrender compare DIR DIR ... [--dask]`: many port runs judged as cases on the executor.

Each case (a port's run folder) is one task: refrender renders its side of the run's stages
(and the raster variants its profile asks for) on a worker, which keeps one Scene per config
(refrender.port.run.scene_for), judges them against the port's arrays sent with the task,
and hands back the summary `refrender compare --report` writes as JSON. The folders are
all read and checked before the first case runs; the cases come back in order.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class CompareJob:
    run: object  # refrender.port.layout.Run: the port's run.json and arrays
    profile: object  # refrender.port.profiles.Profile
    stage_names: tuple
    client: dict  # the client's refrender identity


def compare_case(job: CompareJob) -> dict:
    """The task: refrender.port.compare.Outcome.summary() of one run."""
    from refrender.distributed.worker import check_identity
    from refrender.port.compare import compare_run
    from refrender.port.layout import STAGES

    check_identity(job.client)
    return compare_run(job.run, job.profile, [STAGES[n] for n in job.stage_names]).summary()


def compare_jobs(folders, selections, profile):
    """The jobs, each run read as it is asked for (memory: the runs in flight)."""
    from refrender.distributed.worker import identity
    from refrender.port.layout import read_run

    me = identity()
    for folder, select in zip(folders, selections):
        yield CompareJob(read_run(folder, select), profile, tuple(s.name for s in select), me)


def compare_cases(executor, folders, selections, profile, advance=lambda note="": None) -> list:
    """(folder, summary or error text) per case, in order."""
    from refrender.port.layout import read_run

    for folder, select in zip(folders, selections):  # every folder whole before any work
        read_run(folder, select)
    results = []
    for folder, done in zip(folders, executor.map_ordered(compare_case, compare_jobs(folders, selections, profile))):
        if done.error is not None:
            results.append((folder, f"{type(done.error).__name__}: {done.error}"))
        else:
            results.append((folder, done.value))
        advance(str(folder))
    return results


def print_cases(results, profile, quiet: bool) -> int:
    """One line a case, then the verdict; the exit status (0 all pass, 1 some fail)."""
    bad = 0
    for folder, summary in results:
        if isinstance(summary, str):
            bad += 1
            print(f"ERROR {folder}: {summary}")
            continue
        n, failing = len(summary["stages"]), summary["failing_stages"]
        if failing:
            bad += 1
            print(f"FAIL  {folder}: {len(failing)} of {n} stages outside: {', '.join(failing)}")
        elif not quiet:
            print(f"PASS  {folder}: {n} of {n} stages")
    verdict = "PASS" if not bad else "FAIL"
    print(f"{verdict}: {len(results) - bad} of {len(results)} runs within profile '{profile.name}'")
    return 1 if bad else 0
