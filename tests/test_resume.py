"""Interrupted work resumes (docs/distributed.md, "Resuming" and "Faults"): `refrender sweep`
and `refrender animate -o DIR/` killed with SIGINT or SIGKILL once their first item or frame
is written, then run again, give the bytes of an uninterrupted run and leave no temporary.

The commands run as subprocesses (a SIGKILL must hit a whole process); each is killed as
soon as its folder shows the first item written (polled, bounded by DEADLINE_S), and every
wait is bounded. The uninterrupted run is the same command, run once to the end.
"""

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from refrender.scene.output import OWN_TEMPORARY, remove_stale, stale_temporaries, temporary_prefix

DEADLINE_S = 300  # for a run to reach its first item, or to end
ENV = dict(os.environ, REFRENDER_COMPILE_HELPER="0")  # one process to kill: no compile helper

SPEC = """\
stages = ["frame", "final/lit"]
sizes = [16]
frames = { start = 0, count = 24, step = 1 }

[configs.default]
"""


def start(*argv):
    return subprocess.Popen([sys.executable, "-m", "refrender", *argv], env=ENV, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def finish(process):
    out, err = process.communicate(timeout=DEADLINE_S)
    return process.returncode, err


def kill_when(process, written, signum):
    """Send signum once written() is true (the first item is whole); False if the run ended first."""
    deadline = time.monotonic() + DEADLINE_S
    while not written():
        if process.poll() is not None:
            return False
        assert time.monotonic() < deadline, "the first item never came"
        time.sleep(0.01)
    if process.poll() is not None:
        return False
    process.send_signal(signum)
    return True


def hidden(folder):
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))


def stage_bytes(out):
    """Every stage file of a sweep's folder by item (run.json holds the sources' digest, which an
    edit of the working tree between two runs may change: compared through the index's hashes)."""
    return {str(p.relative_to(out)): p.read_bytes() for p in sorted(out.rglob("*.png"))}


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    """The sweep and the animation, each run once to the end."""
    base = tmp_path_factory.mktemp("whole")
    (base / "sweep.toml").write_text(SPEC, encoding="utf-8")
    for argv in (["sweep", "-q", str(base / "sweep.toml"), "-o", str(base / "sweep")],
                 ["animate", "-q", "--frames", "120", "--size", "16", "-o", str(base / "frames") + "/"]):
        rc, err = finish(start(*argv))
        assert rc == 0, err
    return base


@pytest.mark.slow  # commands killed and rerun in subprocesses
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGKILL], ids=["SIGINT", "SIGKILL"])
def test_an_interrupted_first_sweep_resumes(tmp_path, uninterrupted, signum):
    (tmp_path / "sweep.toml").write_text(SPEC, encoding="utf-8")
    out = tmp_path / "sweep"
    argv = ["sweep", "-q", str(tmp_path / "sweep.toml"), "-o", str(out)]
    process = start(*argv)
    items = lambda: out.is_dir() and any(p.is_dir() and not p.name.startswith(".") for p in out.iterdir())  # noqa: E731
    if not kill_when(process, items, signum):
        pytest.fail("the sweep ended before it could be interrupted: give it more items")
    rc, err = finish(process)
    assert rc == (130 if signum == signal.SIGINT else -signal.SIGKILL), err
    assert not (out / "index.json").exists()  # a first run, interrupted: no index
    for item in (p for p in out.iterdir() if not p.name.startswith(".")):
        assert (item / "run.json").is_file() and (item / "frame.png").is_file()  # whole items only
    if signum == signal.SIGINT:
        assert hidden(out) == []  # its own clean-up ran
    rc, err = finish(start(*argv))
    assert rc == 0, err
    assert hidden(out) == []  # what the killed run left is gone
    index = json.loads((out / "index.json").read_text())
    whole = json.loads((uninterrupted / "sweep" / "index.json").read_text())
    assert [(i["id"], i["sha256"]) for i in index["items"]] == [(i["id"], i["sha256"]) for i in whole["items"]]
    assert {i["status"] for i in index["items"]} <= {"rendered", "reused"}
    assert stage_bytes(out) == stage_bytes(uninterrupted / "sweep")


@pytest.mark.slow  # commands killed and rerun in subprocesses
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGKILL], ids=["SIGINT", "SIGKILL"])
def test_an_interrupted_animation_folder_is_written_whole_on_the_rerun(tmp_path, uninterrupted, signum):
    out = tmp_path / "frames"
    argv = ["animate", "-q", "--frames", "120", "--size", "16", "-o", str(out) + "/"]
    process = start(*argv)
    first = lambda: any((t / "frame_00000.png").exists() for t in tmp_path.glob(".frames.*.tmp"))  # noqa: E731
    if not kill_when(process, first, signum):
        pytest.fail("the animation ended before it could be interrupted: give it more frames")
    rc, err = finish(process)
    assert rc == (130 if signum == signal.SIGINT else -signal.SIGKILL), err
    assert not out.exists()
    left = hidden(tmp_path)
    assert left == [] if signum == signal.SIGINT else len(left) == 1 and OWN_TEMPORARY.fullmatch(left[0])
    rc, err = finish(start(*argv))
    assert rc == 0, err
    assert hidden(tmp_path) == []
    whole = uninterrupted / "frames"
    assert sorted(p.name for p in out.iterdir()) == sorted(p.name for p in whole.iterdir())
    assert all((out / p.name).read_bytes() == p.read_bytes() for p in whole.iterdir())


def test_only_a_dead_process_temporaries_are_stale(tmp_path):
    """The rule: refrender's own names (.NAME.PID-HOST.RANDOM.tmp or .old), of this host, whose
    pid is no live process. Someone else's files, a live process's, another host's stay."""
    mine = temporary_prefix("frames")
    pid, host = mine.split(".")[2].split("-")
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True,
                          text=True, check=True).stdout.strip()  # a pid that has just ended
    names = {
        f".frames.{dead}-{host}.abcd_123.tmp": True,      # a killed run's folder
        f".frames.{dead}-{host}.abcd_123.old": True,      # a killed replacement's old folder
        f".frames.{pid}-{host}.abcd_123.tmp": False,      # this live process's
        f".frames.{dead}-0badcafe.abcd_123.tmp": False,   # another host's
        f".frames.{dead}-{host}.abcd_123.part": False,    # not refrender's suffix
        ".frames.q9tarhnb.tmp": False,                    # no pid in the name: cannot tell
        f".other.{dead}-{host}.abcd_123.tmp": False,      # another output's (asked for frames only)
        "frames": False,
    }
    for name in names:
        (tmp_path / name).mkdir()
    (tmp_path / f".frames.{dead}-{host}.abcd_123.tmp" / "frame_00000.png").write_bytes(b"x")
    assert sorted(p.name for p in stale_temporaries(tmp_path, "frames")) == sorted(n for n, s in names.items() if s)
    remove_stale(tmp_path, "frames")
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(n for n, s in names.items() if not s)
    assert [p.name for p in stale_temporaries(tmp_path)] == [f".other.{dead}-{host}.abcd_123.tmp"]


def test_a_sweep_folder_without_index_but_other_files_is_refused(tmp_path, capsys):
    from refrender.cli import main

    (tmp_path / "sweep.toml").write_text(SPEC, encoding="utf-8")
    out = tmp_path / "out"
    (out / "default-s16-f00000-y0-p0").mkdir(parents=True)  # looks like an item, has no run.json
    rc = main(["sweep", "-q", str(tmp_path / "sweep.toml"), "-o", str(out)])
    err = capsys.readouterr().err
    assert rc == 2 and "has no index.json: not an earlier output" in err and "default-s16-f00000-y0-p0" in err


def test_a_probe_a_kill_left_is_no_foreign_file(tmp_path):
    """check_writable's probe file is named as refrender's temporaries are: one left by a killed
    process (SIGKILL between its creation and removal) is stale, the next check removes it, and
    it does not stop a sweep's resume (which refuses a folder holding anything else)."""
    from refrender.distributed.sweep import check_sweep_folder
    from refrender.scene.output import PROBE, check_writable

    pid, host = temporary_prefix(PROBE).split(".")[2].split("-")
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True,
                          text=True, check=True).stdout.strip()
    left = tmp_path / f".{PROBE}.{dead}-{host}.abcd_123.tmp"
    left.write_bytes(b"")
    assert OWN_TEMPORARY.fullmatch(left.name)
    check_sweep_folder(tmp_path)                          # no error: only refrender's own temporary
    check_writable(tmp_path, tmp_path / "x.png")
    assert list(tmp_path.iterdir()) == []


def test_a_signal_inside_numba_stops_a_serial_sweep_as_interrupted():
    """numba's dispatcher reports a KeyboardInterrupt raised inside it as a SystemError (its
    cause the interrupt): the serial executor re-raises the interrupt instead of recording
    an item that failed, so the command exits 130 (CI once saw 'item ... failed:
    SystemError: CPUDispatcher(...) returned a result with an exception set')."""
    from refrender.distributed.executor import SerialExecutor
    from refrender.errors import Terminated

    for signal_exc in (KeyboardInterrupt(), Terminated()):
        def render(job):
            if job == 2:
                try:
                    raise signal_exc
                except BaseException as cause:
                    raise SystemError("CPUDispatcher(<f>) returned a result with an exception set") from cause
            return job

        done = []
        with pytest.raises(type(signal_exc)):
            for d in SerialExecutor().map_ordered(render, [1, 2, 3]):
                done.append(d)
        assert [d.job for d in done] == [1]

    def broken(job):
        raise ValueError("a real failure")

    (d,) = list(SerialExecutor().map_ordered(broken, [1]))
    assert isinstance(d.error, ValueError)
