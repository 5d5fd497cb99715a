"""Every writer under injected faults (issue 13 items 3 and 6): an OSError or a
KeyboardInterrupt at each write step leaves the output area exactly as it was before
the run (a previous output intact, no temporary left) and gives one line on stderr.

A dry run records the write steps (every call of the filesystem functions below on a
path in the test's folder); then each step fails in turn, once with ENOSPC and once
with KeyboardInterrupt. Scenes and asset builds are shared between the runs (the
subject is the writing, not the rendering).
"""

import errno
import hashlib
import os
import pathlib
import shutil
import tempfile
from functools import lru_cache

import pytest
from PIL import Image

import refrender.commands.assets as assets_command
import refrender.scene.render as render_module
from refrender.cli import main

pytestmark = pytest.mark.slow  # a fault injected at every write step of the outputs

SMALL = ["--config", None]  # filled with the small config's path
SMALL_CONFIG = "textureWHD=8\ntexSize=16\nsandGrid=8\nrocksNum=2\nsClustersNum=1\nswNum=2\nbGenNum=2\n"


def _write_steps():
    """(owner, name) of every function that writes; each is patched by the injector."""
    return [(tempfile, "mkstemp"), (tempfile, "mkdtemp"), (os, "replace"), (os, "rename"), (os, "chmod"),
            (os, "mkdir"), (os, "fdopen"), (Image.Image, "save"), (pathlib.Path, "write_bytes")]


def _paths(args, kwargs):
    for value in list(args) + list(kwargs.values()):
        if isinstance(value, int) and not isinstance(value, bool):  # a file descriptor
            try:
                yield os.readlink(f"/proc/self/fd/{value}")
            except OSError:
                pass
        elif isinstance(value, (str, os.PathLike)):
            yield os.fspath(value)


class Injector:
    """Count the write steps under ``root``; raise ``fault`` at step number ``at``."""

    def __init__(self, monkeypatch, root, at=None, fault=None):
        self.root, self.at, self.fault, self.steps = str(root), at, fault, []
        for owner, name in _write_steps():
            monkeypatch.setattr(owner, name, self._wrap(getattr(owner, name), name))

    def _wrap(self, real, name):
        def step(*args, **kwargs):
            if any(p.startswith(self.root) for p in _paths(args, kwargs)):
                self.steps.append(name)
                if len(self.steps) - 1 == self.at:
                    raise self.fault
            return real(*args, **kwargs)
        return step


def snapshot(root) -> dict:
    """relative path -> sha256 of every file and folder under root (folders: None)."""
    out = {}
    for dirpath, dirs, files in os.walk(root):
        for d in dirs:
            out[os.path.relpath(os.path.join(dirpath, d), root)] = None
        for f in files:
            path = os.path.join(dirpath, f)
            out[os.path.relpath(path, root)] = hashlib.sha256(open(path, "rb").read()).hexdigest()
    return out


@pytest.fixture
def shared(monkeypatch, tmp_path):
    """Scenes and asset builds made once per config, whatever the run."""
    make_scene, build = render_module.Scene, assets_command.build_assets
    scene = lru_cache(maxsize=None)(lambda cfg: make_scene(cfg))
    monkeypatch.setattr(render_module, "Scene", scene)
    monkeypatch.setattr(assets_command, "build_assets", lru_cache(maxsize=None)(build))
    cfg = tmp_path / "small.cfg"
    cfg.write_text(SMALL_CONFIG)
    return str(cfg)


WRITERS = {
    "single file": (["render", "--size", "8", "-q"], "x.png"),
    "animation file": (["animate", "--size", "8", "--frames", "2", "-q"], "a.gif"),
    "animation folder": (["animate", "--size", "8", "--frames", "2", "-q"], "frames"),
    "folder in new parents": (["animate", "--size", "8", "--frames", "1", "-q"], "new/sub/frames"),
    "asset bundle": (["assets"], "bundle"),
    "G-buffer export": (["gbuffer", "--size", "8", "-q"], "g"),
}


@pytest.mark.parametrize("previous", [False, True], ids=["new", "replacing"])
@pytest.mark.parametrize("writer", list(WRITERS))
def test_a_fault_at_any_write_step_leaves_nothing(monkeypatch, tmp_path, capsys, shared, writer, previous):
    command, name = WRITERS[writer]
    out_area = tmp_path / "out"
    out_area.mkdir()
    argv = command + ["--config", shared, "-o", str(out_area / name)]
    if previous:  # a complete output of an earlier run, with other bytes
        assert main(argv) == 0
        for path in sorted(out_area.rglob("*")):
            if path.is_file():
                path.write_bytes(b"old " + path.name.encode())
    before = snapshot(out_area)
    shutil.copytree(out_area, tmp_path / "before")
    with monkeypatch.context() as m:
        dry = Injector(m, out_area)
        assert main(argv) == 0
    after = snapshot(out_area)
    shutil.rmtree(out_area)
    shutil.copytree(tmp_path / "before", out_area)
    steps = dry.steps
    assert len(steps) >= 4, steps
    capsys.readouterr()
    for at, step in enumerate(steps):
        for fault, code in ((OSError(errno.ENOSPC, os.strerror(errno.ENOSPC)), 2), (KeyboardInterrupt(), 130)):
            with monkeypatch.context() as m:
                Injector(m, out_area, at, fault)
                got = main(argv)
            err = capsys.readouterr().err
            if got == 0:  # a step whose failure is harmless (mkdir of a folder that exists)
                assert step == "mkdir" and snapshot(out_area) == after, (writer, at, step)
                shutil.rmtree(out_area)
                shutil.copytree(tmp_path / "before", out_area)
                continue
            assert got == code, (writer, at, step)
            assert err.count("\n") == 1 and "Traceback" not in err, (writer, at, step, err)
            assert ("No space left" in err) if code == 2 else (err == "refrender: interrupted\n"), err
            assert snapshot(out_area) == before, (writer, at, step)
