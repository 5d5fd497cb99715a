"""Shared pieces of the port tests: the CLI in-process, run folders of the shipped GLSL port
on llvmpipe, and run folders made from refrender's own stages (no GL needed)."""

import json
import shutil

import pytest

from refrender.scene.frame.driver import Shot
from refrender.cli import main

VIEW = ["--frame", "10", "--pitch", "-15"]     # every object is in view (tests/scene/test_llvmpipe_scene.py)


def cli(capsys, *argv):
    """(exit status, stdout, stderr) of `refrender ARGV` run in this process."""
    capsys.readouterr()
    rc = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return rc, out, err


def edit_run_json(folder, change):
    path = folder / "run.json"
    meta = json.loads(path.read_text())
    change(meta)
    path.write_text(json.dumps(meta))


@pytest.fixture(scope="session")
def port_runs(twin, tmp_path_factory):
    """size -> run folder of `refrender port run` (the shipped port on this GL), made once."""
    made = {}

    def get(size):
        if size not in made:
            folder = tmp_path_factory.mktemp("port") / f"run{size}"
            assert main(["port", "run", "-q", "-o", str(folder), "--size", str(size), *VIEW]) == 0
            made[size] = folder
        return made[size]
    return get


@pytest.fixture(scope="session")
def reference_run(tmp_path_factory):
    """A run folder holding refrender's own stages at 48 px (what a perfect port writes),
    made without GL: for the input, profile and report tests."""
    from refrender.port.run import scene_for
    from refrender.port.layout import write_run
    from refrender.port.run import reference_stages, run_meta
    from refrender.scene.config import load_config

    class NoGL:
        renderer, version, vendor, subpixel_bits = "refrender itself", "none", None, 8

    cfg = load_config().replace(winSize=48)
    arrays = reference_stages(scene_for(cfg), Shot(10, 0.0, -15.0, 48))
    folder = tmp_path_factory.mktemp("reference") / "run48"
    write_run(folder, run_meta(cfg, 48, 10, 0.0, -15.0, NoGL(), "refrender's own stages"), arrays)
    return folder


@pytest.fixture
def run_copy(reference_run, tmp_path):
    """A fresh copy of reference_run to edit."""
    folder = tmp_path / "run"
    shutil.copytree(reference_run, folder)
    return folder
