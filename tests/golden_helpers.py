"""Shared by the golden harness's self-tests: synthetic images, a store in tmp_path,
a small pytest project run in-process through ``pytester``."""

import numpy as np
import pytest

from refrender.golden import ENV_VAR, GoldenStore

NODE = "tests/scene/test_frames.py::test_frame[0]"


@pytest.fixture(autouse=True)
def no_update_env(monkeypatch):
    # The suite may run under CI=true or with the switch set: each test chooses its own.
    monkeypatch.delenv("CI", raising=False)
    monkeypatch.delenv(ENV_VAR, raising=False)


def scene(size=48, disc=True, edge_x=30, tint=0):
    """A gradient background, a hard vertical edge at edge_x and a disc: RGBA8, row 0 = top."""
    y, x = np.mgrid[0:size, 0:size]
    img = np.zeros((size, size, 4), np.uint8)
    img[..., 0] = 40 + x  # 1 per px: a 1-px shift stays within a threshold of 1
    img[..., 1] = 60 + y
    img[..., 2] = 90
    img[..., 3] = 255
    img[x >= edge_x, :3] = (230, 200, 30)
    if disc:
        img[(x - 14) ** 2 + (y - 16) ** 2 <= 36, :3] = (250, 250, 250)
    img[..., :3] = np.clip(img[..., :3].astype(int) + tint, 0, 255)
    return img


def store(tmp_path, update=None):
    return GoldenStore(tmp_path / "golden", tmp_path / "results", update=update, root=tmp_path)


# The head of every generated test module: image(v) is an 8x8 RGBA image of value v.
MODULE_HEAD = """
import numpy as np

def image(value):
    img = np.zeros((8, 8, 4), np.uint8)
    img[...] = value
    return img
"""
TEST_MODULE = MODULE_HEAD + """
def test_one(golden):
    golden.check("demo/one", image=image({one}), params={{"v": {one}}})

def test_two(golden):
    golden.check("demo/two", image=image(2))
"""


def make_project(pytester, one=1):
    pytester.makeini("[pytest]\n")
    pytester.makepyfile(test_demo=TEST_MODULE.format(one=one))


# Other installed plugins are blocked: they only cost time (hypothesis' summary ~2 s a run).
QUIET = ("-p", "no:cacheprovider", "-p", "no:hypothesispytest", "-p", "no:benchmark", "-p", "no:xdist")


def run(pytester, *args):
    return pytester.runpytest("-p", "refrender.golden.pytest_plugin", *QUIET, *args)


def page_links(page) -> list:
    """Every relative src= and href= of an HTML page, resolved to paths (anchors dropped)."""
    import re
    from pathlib import Path

    page = Path(page)
    targets = re.findall(r'(?:src|href)="([^"#]+)(?:#[^"]*)?"', page.read_text(encoding="utf-8"))
    return [page.parent / t for t in targets if "://" not in t]


def broken_links(page) -> list:
    return [str(p) for p in page_links(page) if not p.exists()]


def cli(*args):
    """Run ``python -m refrender.golden ARGS`` in-process: (exit status, stdout, stderr)."""
    import contextlib
    import io

    from refrender.golden import __main__ as golden_cli

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            rc = golden_cli.main(list(args))
        except SystemExit as exc:
            rc = exc.code
    return rc, out.getvalue(), err.getvalue()
