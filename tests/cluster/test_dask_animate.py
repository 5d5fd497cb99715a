"""`refrender animate --dask`: byte-identical to the serial run, a killed worker's task retried,
workers with another refrender refused, bad --dask values refused before any work."""

import os
import signal
import threading
import time

import pytest
from conftest import needs_dask, register_by_value

from refrender.cli import main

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
])
def test_animate_on_dask_is_byte_identical_to_the_serial_run(tmp_path, address, output, args, chunking):
    serial = animate(tmp_path, f"serial-{output}", *args)
    on_dask = animate(tmp_path, f"dask-{output}", *args, *chunking, "--dask", address)
    if serial.is_dir():
        same_folders(serial, on_dask)
    else:
        assert serial.read_bytes() == on_dask.read_bytes()
