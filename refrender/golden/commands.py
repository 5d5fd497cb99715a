"""The shell commands the harness prints, written so that they run where the user is.

pytest's node ids are relative to the rootdir, so a command printed for someone who
ran pytest from a subfolder names the test relative to that folder instead. The CLI's
folders default to tests/golden and results/golden below the working directory; when
the run used others (the ini keys golden_dir / golden_results_dir, or a subfolder),
the printed command spells them out.
"""

from __future__ import annotations

import os
import shlex
from pathlib import Path

ENV_VAR = "REFRENDER_UPDATE_GOLDENS"
CLI = "python -m refrender.golden"
DEFAULT_GOLDEN_DIR = Path("tests/golden")
DEFAULT_RESULTS_DIR = Path("results/golden")


def shown(path, cwd=None) -> str:
    """A path as a user in ``cwd`` types it: relative (with '..' if need be), else absolute."""
    path, cwd = Path(path).resolve(), Path(cwd or Path.cwd()).resolve()
    try:
        return str(path.relative_to(cwd))
    except ValueError:
        rel = os.path.relpath(path, cwd)
        return rel if rel.count("..") <= 2 else str(path)


class Commands:
    """The regenerate, accept and review commands for one store, as seen from ``cwd``."""

    def __init__(self, golden_dir, results_dir, rootdir=None, cwd=None):
        self.golden_dir, self.results_dir = Path(golden_dir), Path(results_dir)
        self.rootdir = Path(rootdir) if rootdir else None
        self.cwd = Path(cwd or Path.cwd())

    def path(self, path) -> str:
        return shown(path, self.cwd)

    def node(self, nodeid: str) -> str:
        """A node id (relative to the rootdir) as pytest accepts it from ``cwd``."""
        if self.rootdir is None:
            return nodeid
        file, sep, rest = nodeid.partition("::")
        return shown(self.rootdir / file, self.cwd) + sep + rest

    def pytest(self, mode: str, nodeids=()) -> str:
        """The regenerate command for these tests (none: the whole suite; None: a placeholder)."""
        nodeids = [nodeids] if isinstance(nodeids, str) or nodeids is None else list(nodeids)
        words = [shlex.quote(self.node(n)) if n else "<the test that checks this case>"
                 for n in dict.fromkeys(nodeids)]
        return " ".join([f"{ENV_VAR}={mode} python -m pytest"] + words)

    def cli(self, *words: str) -> str:
        """``python -m refrender.golden`` with the folders given where they are not the defaults."""
        options = []
        for flag, folder, default in (("--golden-dir", self.golden_dir, DEFAULT_GOLDEN_DIR),
                                      ("--results-dir", self.results_dir, DEFAULT_RESULTS_DIR)):
            if folder.resolve() != (self.cwd / default).resolve():
                options += [flag, self.path(folder)]
        return " ".join([CLI] + [shlex.quote(w) for w in options + list(words)])

    def restore(self, case: str) -> str:
        """git's command that restores a case's committed golden files (its PNG and .npz)."""
        suite, case_id = case.split("/")
        return f"git checkout -- {shlex.quote(self.path(self.golden_dir / suite))}/{case_id}.*"

    def review(self) -> str:
        golden = shlex.quote(self.path(self.golden_dir))
        return f"git diff {golden} (and git status {golden} for new files)"
