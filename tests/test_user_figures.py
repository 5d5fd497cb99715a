"""tools/user_figures.py's parts that can be checked without timing anything: the test count
it reads from pytest's summary, the machine it describes, and the process tree's memory."""

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

import user_figures


def test_the_count_is_read_from_pytests_summary():
    out = "tests/a.py::test_x\ntests/a.py::test_y\n\n1166 tests collected in 6.68s\n"
    assert user_figures.collected_tests(out) == 1166
    assert user_figures.collected_tests("==== 1 test collected in 0.01s ====") == 1
    assert user_figures.collected_tests("ERROR: file not found\n") is None


def test_the_machine_names_what_the_figures_depend_on():
    m = user_figures.machine()
    assert m["os_cpu_count"] == os.cpu_count() and m["usable_cores"] >= 1
    assert m["python"].count(".") == 2 and m["numba"]
    assert m["refrender_commit"] is None or len(m["refrender_commit"].split("+")[0]) == 40


@pytest.mark.skipif(not Path("/proc/self/statm").exists(), reason="reads /proc")
def test_the_tree_memory_counts_a_child_and_its_child():
    """A child that starts a grandchild holding 64 MiB: the tree's sum covers both."""
    code = ("import subprocess, sys; subprocess.run([sys.executable, '-c', "
            "'import sys; x = bytearray(64 << 20); sys.stdin.read()'])")
    proc = subprocess.Popen([sys.executable, "-c", code], stdin=subprocess.PIPE)
    try:
        grand = None
        while grand is None:                       # until the grandchild has its memory
            kids = [pid for pid, ppid in user_figures._parents().items() if ppid == proc.pid]
            if kids and user_figures._rss_bytes(kids[0]) > (64 << 20):
                grand = kids[0]
            else:
                time.sleep(0.01)
        both = user_figures._rss_bytes(grand) + user_figures._rss_bytes(proc.pid)
        assert user_figures.tree_rss_bytes(proc.pid) >= 0.9 * both and both > (64 << 20)
    finally:
        proc.stdin.close()
        proc.wait(timeout=60)
