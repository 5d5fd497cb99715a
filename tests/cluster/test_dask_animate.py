"""`refrender animate --dask`: byte-identical to the serial run, a killed worker's task retried,
workers with another refrender refused, bad --dask values refused before any work."""

import os
import signal
import threading
import time

import pytest
from cluster.cluster_helpers import needs_dask, register_by_value

from refrender.cli import main

pytestmark = pytest.mark.slow  # local Dask clusters

distributed = needs_dask()
register_by_value(__name__)


def animate(tmp_path, name, *extra, frames=10, size=16):
    out = tmp_path / name
    assert main(["animate", "-q", "--size", str(size), "--frames", str(frames), "-o", str(out), *extra]) == 0
    return out


def same_folders(a, b):
    names = sorted(p.name for p in a.iterdir())
    assert names == sorted(p.name for p in b.iterdir()) and names
    for name in names:
        assert (a / name).read_bytes() == (b / name).read_bytes(), name


@pytest.mark.parametrize("output,args,chunking", [
    ("frames", [], ["--chunk", "3"]),                   # 4 chunks, the last one short
    ("swim.gif", ["--start", "7", "--yaw", "40"], []),  # chunks start from a sent SimState
    ("swim.webp", ["--pitch", "-20"], ["--chunk", "1"]),
    ("local", ["--frames", "3", "--size", "8"], ["--dask", "local:1"]),  # a cluster of its own
])
def test_animate_on_dask_is_byte_identical_to_the_serial_run(tmp_path, address, output, args, chunking):
    serial = animate(tmp_path, f"serial-{output}", *args)
    at = [] if "--dask" in chunking else ["--dask", address]
    on_dask = animate(tmp_path, f"dask-{output}", *args, *chunking, *at)
    if serial.is_dir():
        same_folders(serial, on_dask)
    else:
        assert serial.read_bytes() == on_dask.read_bytes()


def test_a_worker_killed_mid_task_has_its_task_retried_and_the_output_is_complete(tmp_path, cluster, address):
    """SIGKILL one worker process while it renders a chunk: the nanny restarts it, the scheduler
    gives its tasks to a worker, and the folder is whole and identical to the serial run."""
    _, client = cluster
    args = ["--frames", "16", "--size", "40"]
    serial = tmp_path / "serial"
    assert main(["animate", "-q", *args, "-o", str(serial)]) == 0
    pids = client.run(os.getpid)
    result = {}
    job = threading.Thread(target=lambda: result.update(rc=main(
        ["animate", "-q", *args, "--chunk", "2", "--dask", address, "-o", str(tmp_path / "dask")])))
    job.start()
    victim = None
    while job.is_alive() and victim is None:  # the first worker seen running a chunk
        running = client.processing()
        victim = next((w for w, keys in running.items() if any("render_chunk" in str(k) for k in keys)), None)
        time.sleep(0.005)
    assert victim is not None, "the job ended before a worker could be killed"
    os.kill(pids[victim], signal.SIGKILL)
    job.join(timeout=300)
    assert result == {"rc": 0}
    same_folders(serial, tmp_path / "dask")
    assert victim not in client.scheduler_info(n_workers=-1)["workers"]  # it did die


def _pretend_version(version):
    import refrender

    old, refrender.__version__ = refrender.__version__, version
    return old


def test_a_worker_with_another_refrender_is_refused(tmp_path, cluster, address, capsys):
    _, client = cluster
    victim = sorted(client.scheduler_info(n_workers=-1)["workers"])[0]
    old = client.run(_pretend_version, "9.9.9", workers=[victim])[victim]
    try:
        rc = main(["animate", "-q", "--frames", "2", "--size", "8", "--dask", address, "-o", str(tmp_path / "x")])
    finally:
        client.run(_pretend_version, old, workers=[victim])
    err = capsys.readouterr().err
    assert rc == 2 and "Traceback" not in err and err.count("\n") == 1, err
    assert f"worker {victim} runs refrender 9.9.9 (source digest " in err and f"the client refrender {old} (" in err
    assert ": refrender differ; install the same on every worker" in err
    assert not (tmp_path / "x").exists()


def test_a_task_on_a_worker_with_other_sources_is_refused():
    """A worker that joined after the check: every task compares identities itself."""
    from refrender.distributed.worker import WorkerMismatch, check_identity, identity

    theirs = dict(identity(), source_digest="0" * 64)
    with pytest.raises(WorkerMismatch, match=r"runs refrender \S+ \(source digest [0-9a-f]{12}, .*\), the client "
                                             r"refrender \S+ \(source digest 000000000000, .*: source_digest differ"):
        check_identity(theirs)


@pytest.mark.parametrize("library", ["numpy", "numba", "pillow", "zlib"])
def test_a_worker_with_other_libraries_is_refused(library):
    """The pixels come from numpy and numba, the PNG bytes from pillow and zlib."""
    from refrender.distributed.worker import identity, mismatch

    me = identity()
    said = mismatch("tcp://w:1", dict(me, **{library: "0.0"}), me)
    assert said.startswith("worker tcp://w:1 runs refrender ") and f"{library} 0.0" in said
    assert f": {library} differ; install the same on every worker" in said
    assert mismatch("tcp://w:1", dict(me, pid=1, numba_cache="elsewhere"), me) is None


@pytest.mark.parametrize("argv,said", [
    (["--dask", "local:0"], "--dask 'local:0': expected local:N with N from 1 to 256"),
    (["--dask", "localhost:8786"], "expected local:N (N worker processes on this machine) or a scheduler's "
                                   "address, tcp://HOST:PORT"),
    (["--chunk", "4"], "--chunk 4: only with --dask"),
    (["--dask", "local:2", "--chunk", "0"], "--chunk 0: expected 1 to 1000 frames per task"),
    (["--dask", "local:2", "--chunk", "100", "--size", "2048"], "--chunk 100: 100 frames of 2048x2048 are "
                                                                "1,677,721,600 bytes in one task's result, "
                                                                "expected at most 1,073,741,824; give at most 64"),
])
def test_bad_dask_options_are_refused_before_any_work(tmp_path, capsys, argv, said):
    rc = main(["animate", "-q", "--frames", "2", "--size", "8", "-o", str(tmp_path / "x"), *argv])
    err = capsys.readouterr().err
    assert rc == 2 and said in err and err.count("\n") == 1, err


def test_dask_not_installed_names_the_extra(tmp_path, capsys, monkeypatch):
    import builtins

    real = builtins.__import__

    def without_dask(name, *args, **kwargs):
        if name.split(".")[0] in ("dask", "distributed"):
            raise ImportError(f"No module named {name!r}")
        return real(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", without_dask)
    rc = main(["animate", "-q", "--frames", "2", "--size", "8", "-o", str(tmp_path / "x"), "--dask", "local:2"])
    err = capsys.readouterr().err
    assert rc == 2 and "Dask distributed is not installed; pip install 'refrender[dask]'" in err, err


def test_a_task_whose_workers_keep_dying_is_one_line():
    """After distributed.scheduler.allowed-failures deaths the scheduler gives up on a task
    (KilledWorker): the cluster is the cause, so the command says so in one line."""
    from refrender.distributed.executor import task_failure
    from refrender.errors import UserError

    error = task_failure(distributed.KilledWorker("render_chunk-1", "tcp://w:1", 3), "frames 0-3")
    assert isinstance(error, UserError)
    assert str(error) == "frames 0-3: the workers running it died 4 times (out of memory? docs/distributed.md, " \
                         "'Faults')"
    bug = ZeroDivisionError("a bug")
    assert task_failure(bug, "frames 0-3") is bug  # a bug keeps its traceback
