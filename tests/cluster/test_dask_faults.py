"""A worker lost at any moment ends in the same bytes or one clear line, in bounded time
(docs/distributed.md, "Faults"): while the workers are warmed, while a LocalCluster starts,
while it stops, and with no worker left at all. (A worker killed mid-task:
test_dask_animate.py.)"""

import os
import signal
import subprocess
import sys
import time
from types import SimpleNamespace

import psutil
import pytest
from cluster.cluster_helpers import needs_dask, register_by_value

from refrender.cli import main

pytestmark = pytest.mark.slow  # local Dask clusters, workers killed

distributed = needs_dask()
register_by_value(__name__)

DEADLINE_S = 420  # a run's bound here: the cluster's start, the workers' warming, the frames


def dying_warm(victim: str):
    """A stand-in for worker.warm: the victim worker dies (SIGKILL) while it warms, the others warm."""
    def warm():
        from distributed import get_worker

        from refrender.distributed.worker import warm as real

        if get_worker().address == victim:
            os.kill(os.getpid(), signal.SIGKILL)
        return real()
    return warm


def same_folders(a, b):
    names = sorted(p.name for p in a.iterdir())
    assert names == sorted(p.name for p in b.iterdir()) and names
    for name in names:
        assert (a / name).read_bytes() == (b / name).read_bytes(), name


def test_a_worker_lost_while_warming_is_skipped(tmp_path, cluster, address, monkeypatch):
    """Its warming task was pinned to it: waiting for that task waited for ever (the run hung
    at 'animate: 0/N'). Now the lost worker is dropped and the frames come out whole."""
    import refrender.distributed.executor as executor

    _, client = cluster
    victim = sorted(client.scheduler_info(n_workers=-1)["workers"])[0]
    args = ["animate", "-q", "--frames", "6", "--size", "16"]
    assert main([*args, "-o", str(tmp_path / "serial")]) == 0
    monkeypatch.setattr(executor, "warm", dying_warm(victim))
    assert main([*args, "--dask", address, "-o", str(tmp_path / "dask")]) == 0
    same_folders(tmp_path / "serial", tmp_path / "dask")
    assert victim not in client.scheduler_info(n_workers=-1)["workers"]  # it did die
    assert sorted(p.name for p in tmp_path.iterdir()) == ["dask", "serial"]


def test_a_worker_killed_while_a_local_cluster_starts(tmp_path):
    """`--dask local:2` with one worker process killed as soon as it exists: the same bytes, or
    one line saying the cluster did not start (exit 2); either way within the bound, nothing
    partial left behind."""
    args = ["animate", "-q", "--frames", "6", "--size", "16"]
    env = dict(os.environ, REFRENDER_COMPILE_HELPER="0")
    serial = subprocess.run([sys.executable, "-m", "refrender", *args, "-o", str(tmp_path / "serial")], env=env,
                            capture_output=True, text=True, timeout=DEADLINE_S)
    assert serial.returncode == 0, serial.stderr
    run = subprocess.Popen([sys.executable, "-m", "refrender", *args, "--dask", "local:2", "-o",
                            str(tmp_path / "dask")], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                           text=True)
    me, killed, deadline = psutil.Process(run.pid), None, time.monotonic() + DEADLINE_S
    while killed is None and run.poll() is None and time.monotonic() < deadline:
        for child in me.children(recursive=True):
            try:
                if "spawn_main" in " ".join(child.cmdline()):  # a worker process (multiprocessing's spawn)
                    child.kill()
                    killed = child.pid
                    break
            except psutil.NoSuchProcess:
                pass
        time.sleep(0.01)
    assert killed is not None, "no worker process was seen"
    out, err = run.communicate(timeout=DEADLINE_S)
    if run.returncode == 0:
        same_folders(tmp_path / "serial", tmp_path / "dask")
    else:
        assert run.returncode == 2 and "Traceback" not in err, err  # a worker's compile notice may come first
        said = err.strip().splitlines()[-1]
        assert said.startswith("refrender: error: --dask local:2: the local cluster did not start ("), err
        assert said.endswith("was a worker process killed?); run it again"), err
        assert not (tmp_path / "dask").exists()
    assert not [p.name for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_no_worker_left_is_one_line_after_the_bound(monkeypatch):
    """A cluster that lost every worker and got none back (a tcp:// cluster whose workers all
    died): the result is not waited for beyond CONNECT_TIMEOUT_S."""
    import refrender.distributed.executor as executor

    def never(futures, timeout):
        time.sleep(0.01)
        raise TimeoutError

    monkeypatch.setattr(executor, "_distributed", lambda option="--dask": SimpleNamespace(wait=never))
    monkeypatch.setattr(executor, "CONNECT_TIMEOUT_S", 0.2)
    ex = executor.DaskExecutor.__new__(executor.DaskExecutor)
    ex.spec = "tcp://scheduler:8786"
    ex.client = SimpleNamespace(scheduler_info=lambda n_workers=-1: {"workers": {}})
    pending = SimpleNamespace(done=lambda: False, release=lambda: None)
    with pytest.raises(executor.NoWorkers, match=r"^--dask tcp://scheduler:8786: the cluster has had no worker "
                                                 r"for 0.2 s \(they died or left\)"):
        ex._collect("job", pending)


def test_a_worker_killed_while_the_cluster_stops(tmp_path, monkeypatch):
    """`--dask local:2` whose worker is killed just before the cluster is stopped: the frames are
    written by then, the stop is bounded (CLOSE_TIMEOUT_S) and the command ends with them whole."""
    import refrender.distributed.executor as executor

    real_close = executor.DaskExecutor.close

    def close_after_a_kill(self):
        pids = self.client.run(os.getpid)
        os.kill(pids[sorted(pids)[0]], signal.SIGKILL)
        real_close(self)

    args = ["animate", "-q", "--frames", "4", "--size", "16"]
    assert main([*args, "-o", str(tmp_path / "serial")]) == 0
    monkeypatch.setattr(executor.DaskExecutor, "close", close_after_a_kill)
    assert main([*args, "--dask", "local:2", "-o", str(tmp_path / "dask")]) == 0
    same_folders(tmp_path / "serial", tmp_path / "dask")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["dask", "serial"]
