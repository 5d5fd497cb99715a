"""SIGINT and SIGTERM (issue 13 item 7): "interrupted" / "terminated", exit 130 / 143, no
traceback, nothing left behind. Signals go to a real `refrender animate` subprocess at
points it reports itself (REFRENDER_PROGRESS=lines prints one line per step), so the
test waits for events, never for a time."""

import os
import signal
import subprocess
import sys

import pytest

from refrender.cli import main

pytestmark = pytest.mark.slow  # commands interrupted by signals in subprocesses

ENV = dict(os.environ, REFRENDER_PROGRESS="lines")


def _animate(tmp_path, output, frames=400):
    return subprocess.Popen([sys.executable, "-m", "refrender", "animate", "--size", "16", "--frames", str(frames),
                             "-o", str(tmp_path / output)], stderr=subprocess.PIPE, text=True, env=ENV,
                            cwd=tmp_path)


def _signal_after(proc, marker: str, signum) -> str:
    """Send signum once stderr shows a line containing marker; the rest of stderr."""
    seen = []
    for line in proc.stderr:
        seen.append(line)
        if marker in line:
            proc.send_signal(signum)
            break
    rest = proc.stderr.read()
    proc.wait()
    return "".join(seen) + rest


@pytest.mark.parametrize("output,marker,signum,code,said", [
    ("x.webp", "frame 2\n", signal.SIGINT, 130, "refrender: interrupted\n"),
    ("x.webp", "G-buffer", signal.SIGINT, 130, "refrender: interrupted\n"),
    ("frames", "frame 5\n", signal.SIGINT, 130, "refrender: interrupted\n"),
    ("frames", "frame 3\n", signal.SIGTERM, 143, "refrender: terminated (SIGTERM)\n"),
    ("x.gif", "frame 1\n", signal.SIGTERM, 143, "refrender: terminated (SIGTERM)\n"),
])
def test_a_signal_mid_run_exits_cleanly_and_leaves_nothing(tmp_path, output, marker, signum, code, said):
    proc = _animate(tmp_path, output)
    err = _signal_after(proc, marker, signum)
    assert proc.returncode == code, err
    assert err.endswith(said) and "Traceback" not in err and "SystemError" not in err, err
    assert list(tmp_path.iterdir()) == []  # no output, no temporary file or folder


def test_systemerror_from_an_interrupt_is_reported_as_the_interrupt():
    from refrender.cli import _interrupted
    from refrender.signals import Arrived

    # numba's dispatcher: "<function> returned a result with an exception set", caused by the interrupt
    try:
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as exc:
            raise SystemError("returned a result with an exception set") from exc
    except SystemError as exc:
        assert _interrupted(exc, Arrived()) == 130
    arrived = Arrived()
    arrived.signum = signal.SIGINT  # the chain lost, but the handler saw the signal
    assert _interrupted(SystemError("error return without exception set"), arrived) == 130
    assert _interrupted(SystemError("a real bug"), Arrived()) is None


def test_a_real_bug_still_shows_its_traceback(monkeypatch):
    import refrender.commands.config as config_command

    def boom(args):
        raise SystemError("a real bug")

    monkeypatch.setattr(config_command, "_keywords", boom)
    with pytest.raises(SystemError):
        main(["config", "keywords"])
