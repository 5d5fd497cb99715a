"""Where tasks run: in this process (``SerialExecutor``) or on Dask distributed (``DaskExecutor``).

    with open_executor("local:2") as ex:          # or "tcp://scheduler:8786", or None: serial
        for done in ex.map_ordered(fn, jobs):     # results in the order of jobs
            done.value if done.error is None else ...

``map_ordered`` keeps at most ``window`` tasks in flight (submitted, not yet handed back),
so memory stays bounded whatever the number of jobs, and yields each result as soon as
it and every earlier one are done. A task's exception comes back in ``Done.error`` (the
caller decides whether one failure stops the rest), except a worker that runs another
refrender (``WorkerMismatch``), which is raised. Dask imports only when a Dask executor is
opened: without the ``dask`` extra, refrender works serially and ``--dask`` is a UserError
naming the extra.

Dask retries a task whose worker dies (up to the scheduler's
``distributed.scheduler.allowed-failures``, 3 by default): the tasks are pure functions of
their job, so a retry gives the same bytes. Nothing waits on the cluster unboundedly
(docs/distributed.md, "Faults"): a LocalCluster that cannot start (a worker process died
while starting) is a UserError at once; a worker lost while the workers are checked or
warmed is skipped (its replacement checks itself in every task); a result is awaited only
while the cluster has a worker, or had one less than CONNECT_TIMEOUT_S ago; stopping the
cluster takes at most CLOSE_TIMEOUT_S.
"""

from __future__ import annotations

import re
import time
from collections import deque
from contextlib import contextmanager
from dataclasses import dataclass

from refrender.distributed.worker import WorkerMismatch, identity, mismatch, warm
from refrender.errors import Terminated, UserError, shown

MAX_LOCAL_WORKERS = 256
CONNECT_TIMEOUT_S = 30  # to reach a scheduler, for it to have a worker, and to get one back
WARM_TIMEOUT_S = 300  # warming is an optimisation: past this, the tasks wait on the compile instead
CLOSE_TIMEOUT_S = 30  # for the client and a LocalCluster to stop
POLL_S = 0.25  # how often the warming looks at the cluster's workers
RESULT_POLL_S = 1.0  # how often a wait for a result does
EXTRA = "pip install 'refrender[dask]' (or pip install 'dask[distributed]')"
_ADDRESS = re.compile(r"(tcp|tls)://[^\s/]+:[0-9]{1,5}")


class NoWorkers(UserError):
    """The cluster lost every worker and got none back in time: no task can finish."""


@dataclass
class Done:
    job: object
    value: object = None
    error: BaseException | None = None


def check_spec(spec: str | None, option: str = "--dask") -> None:
    """UserError for a --dask value that is neither local:N nor tcp://HOST:PORT (or tls://),
    or when Dask is not installed; found before any rendering."""
    if spec is None:
        return
    m = re.fullmatch(r"local:([0-9]{1,4})", spec)
    if m:
        if not 1 <= int(m.group(1)) <= MAX_LOCAL_WORKERS:
            raise UserError(f"{option} {shown(spec)}: expected local:N with N from 1 to {MAX_LOCAL_WORKERS} "
                            "worker processes")
    elif not _ADDRESS.fullmatch(spec):
        raise UserError(f"{option} {shown(spec)}: expected local:N (N worker processes on this machine) or "
                        "a scheduler's address, tcp://HOST:PORT")
    _distributed(option)


def _distributed(option: str = "--dask"):
    try:
        import distributed
    except ImportError:
        raise UserError(f"{option}: Dask distributed is not installed; {EXTRA}") from None
    return distributed


@contextmanager
def _sigint_ignored():
    """SIGINT ignored while local workers start, so that they inherit that: a Ctrl-C on the
    terminal reaches every process of the group, and the workers would print tracebacks
    while the client cancels the tasks and stops them."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)


def pipeline_threads(workers: int) -> int:
    """The pipeline's threads in each of N local workers (NUMBA_NUM_THREADS): the cores shared
    out, so that N workers do not run N times as many threads as there are cores."""
    import os

    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
    return max(1, cores // workers)


def interrupt_behind(exc: BaseException):
    """The KeyboardInterrupt or Terminated (SIGINT, SIGTERM: refrender.signals) that ``exc``
    stands for, or None. A signal that arrives while numba's dispatcher runs is raised
    inside it, and the dispatcher reports it as a SystemError ("returned a result with an
    exception set") whose cause is the signal's exception: an item that failed so was
    interrupted, and the command must stop as interrupted (130, 143), not go on."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, (KeyboardInterrupt, Terminated)):
            return exc
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return None


class SerialExecutor:
    """Every task in this process, one after the other."""

    workers = 1
    where = "this process"

    def map_ordered(self, fn, jobs, window: int | None = None):
        for job in jobs:
            try:
                yield Done(job, fn(job))
            except WorkerMismatch:
                raise
            except Exception as exc:  # noqa: BLE001 (the caller reports it)
                signal = interrupt_behind(exc)
                if signal is not None:   # the command was interrupted, not the item
                    raise signal from None
                yield Done(job, error=exc)

    def close(self) -> None:
        pass


class DaskExecutor:
    """Tasks on a Dask cluster: a LocalCluster of N processes, or a scheduler's address."""

    def __init__(self, spec: str):
        distributed = _distributed()
        self.spec = spec
        self.cluster = None
        if spec.startswith("local:"):
            n = int(spec[6:])
            try:
                with _sigint_ignored():  # the workers inherit it: Ctrl-C is the client's to handle
                    self.cluster = distributed.LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                                            dashboard_address=":0",  # any free port
                                                            silence_logs=50,
                                                            env={"NUMBA_NUM_THREADS": str(pipeline_threads(n))})
            except Exception as exc:  # noqa: BLE001 (whatever a dying start raised; the cluster closed itself)
                raise UserError(f"--dask {spec}: the local cluster did not start ({_cause(exc)}; was a worker "
                                "process killed?); run it again") from None
            self.client = distributed.Client(self.cluster)
            self.where = f"{n} local worker process(es)"
        else:
            try:
                self.client = distributed.Client(spec, timeout=CONNECT_TIMEOUT_S)
            except (OSError, TimeoutError) as exc:
                raise UserError(f"--dask {spec}: cannot reach the scheduler ({exc})") from None
            self.where = spec
        self.identity = identity()

    def _addresses(self) -> set:
        return set(self.client.scheduler_info(n_workers=-1)["workers"])

    @property
    def workers(self) -> int:
        return max(1, len(self._addresses()))

    def prepare(self) -> None:
        """Wait for a worker, refuse workers that run another refrender, warm every worker."""
        try:
            self.client.wait_for_workers(1, timeout=CONNECT_TIMEOUT_S)
        except TimeoutError:
            raise UserError(f"--dask {self.spec}: the scheduler has no worker (waited {CONNECT_TIMEOUT_S} s)") from None
        checked = []
        for address, theirs in self.client.run(identity, on_error="return").items():
            if isinstance(theirs, (OSError, TimeoutError)):  # lost meanwhile; a replacement checks in its tasks
                continue
            if isinstance(theirs, BaseException):  # e.g. a refrender without this module
                raise WorkerMismatch(f"worker {address} cannot tell which refrender it runs ({type(theirs).__name__}: "
                                     f"{theirs}); install the client's refrender {self.identity['refrender']} there")
            problem = mismatch(address, theirs, self.identity)
            if problem:
                raise WorkerMismatch(problem)
            checked.append(address)
        self._warm(checked)

    def _warm(self, addresses) -> None:
        """Warm each worker (a task pinned to it), waiting at most WARM_TIMEOUT_S and never on a
        worker that is gone: its pinned task would wait for it for ever."""
        pending = {self.client.submit(warm, workers=[a], allow_other_workers=False, pure=False): a
                   for a in addresses}
        deadline = time.monotonic() + WARM_TIMEOUT_S
        try:
            while pending and time.monotonic() < deadline:
                time.sleep(POLL_S)
                live = self._addresses()
                for future, address in list(pending.items()):
                    if future.status == "error":
                        future.result()  # raises the worker's error
                    if future.done() or address not in live:
                        del pending[future]
        finally:
            self.client.cancel(list(pending))

    def _result(self, future):
        """The future's result, waited for while the cluster has a worker (or lost its last one
        less than CONNECT_TIMEOUT_S ago: a nanny or a job queue may bring one back)."""
        distributed = _distributed()
        lost_since = None
        while True:
            try:
                distributed.wait([future], timeout=RESULT_POLL_S)
                return future.result()
            except TimeoutError:
                if future.done():  # the task's own TimeoutError
                    raise
            if self._addresses():
                lost_since = None
            elif lost_since is None:
                lost_since = time.monotonic()
            elif time.monotonic() - lost_since > CONNECT_TIMEOUT_S:
                raise NoWorkers(f"--dask {self.spec}: the cluster has had no worker for {CONNECT_TIMEOUT_S} s "
                                "(they died or left); start workers and run it again") from None

    def map_ordered(self, fn, jobs, window: int | None = None):
        window = max(1, window or 2 * self.workers)
        pending = deque()
        jobs = iter(jobs)
        try:
            while True:
                while len(pending) < window:
                    job = next(jobs, None)
                    if job is None:
                        break
                    pending.append((job, self.client.submit(fn, job, pure=False)))
                if not pending:
                    return
                job, future = pending.popleft()
                yield self._collect(job, future)
        finally:
            self.client.cancel([f for _, f in pending])

    def _collect(self, job, future) -> Done:
        try:
            return Done(job, self._result(future))
        except (WorkerMismatch, NoWorkers):
            raise
        except Exception as exc:  # noqa: BLE001 (the caller reports it; KilledWorker after the retries)
            return Done(job, error=exc)
        finally:
            future.release()

    def close(self) -> None:
        """Stop the client and a LocalCluster, each within CLOSE_TIMEOUT_S; the outputs are written
        by then, so a worker lost while stopping changes nothing."""
        for part in (self.client, self.cluster):
            try:
                if part is not None:
                    part.close(timeout=CLOSE_TIMEOUT_S)
            except (OSError, TimeoutError, RuntimeError):
                pass


def _cause(exc: BaseException) -> str:
    """The innermost cause of a cluster's failure, as "Type: message"."""
    while exc.__cause__ is not None:
        exc = exc.__cause__
    return f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__


def task_failure(error: BaseException, what: str) -> BaseException:
    """The error to raise for a task that failed: a UserError where the cluster is the cause
    (its workers died on the task too often; a worker without refrender's modules), else the
    task's own exception."""
    if type(error).__name__ == "KilledWorker":  # the scheduler's allowed-failures, plus the last one
        deaths = getattr(error, "allowed_failures", None)
        times = "repeatedly" if deaths is None else f"{deaths + 1} times"
        return UserError(f"{what}: the workers running it died {times} (out of memory? docs/distributed.md, "
                         "'Faults')")
    if isinstance(error, ImportError):
        return UserError(f"{what}: a worker cannot import refrender's task ({error}); install the client's "
                         "refrender on every worker")
    return error


@contextmanager
def open_executor(spec: str | None):
    """A prepared executor for a --dask value (None: serial), closed on leaving."""
    if spec is None:
        yield SerialExecutor()
        return
    check_spec(spec)
    executor = DaskExecutor(spec)
    try:
        executor.prepare()
        yield executor
    finally:
        executor.close()
