"""pytest plugin: the ``golden`` fixture and the regenerate switch (GOLDEN.md §4.3, §4.5).

Enabled for the project by ``pytest_plugins = ["refrender.golden.pytest_plugin"]``
in tests/conftest.py (elsewhere: ``-p refrender.golden.pytest_plugin``).

    def test_frame(golden):
        golden.check("skybox/frame-0120__yaw-30", image=rgba8_top_row_first,
                     arrays={"depth": depth}, params={"frame": 120, "yaw": 30})

Options: ``--update-goldens[=MODE]`` (MODE missing, failed (the default) or all;
the same as REFRENDER_UPDATE_GOLDENS=MODE, refused when $CI is set) and
``--strict-goldens`` (unused manifest entries fail a full run instead of warning)
and ``--golden-expectations=FILE`` (a GPU port's tolerance profiles, expectations.py).
ini keys ``golden_dir`` (default tests/golden) and ``golden_results_dir``
(default results/golden), relative to the rootdir.

No state lives in this module: everything hangs off the config, so in-process
pytester runs and xdist workers each get their own store. Under xdist the
manifest writes are merged under a file lock (manifest.py); the unused-golden
check is skipped on workers, which each see only part of the run.
"""

from __future__ import annotations

import os

import pytest

from refrender.errors import UserError
from refrender.golden.expectations import Expectations
from refrender.golden.html_report import write_html_report
from refrender.golden.report import session_summary
from refrender.golden.store import UPDATE_MODES, GoldenFailure, GoldenStore, make_case_id, resolve_update_mode

STORE = pytest.StashKey[GoldenStore]()
RUN = pytest.StashKey[dict]()
EXPECTATIONS = pytest.StashKey[object]()


def pytest_addoption(parser):
    group = parser.getgroup("golden", "golden images (refrender.golden, docs/golden.md)")
    group.addoption("--update-goldens", nargs="?", const="failed", default=None, metavar="MODE",
                    dest="update_goldens",
                    help=f"write goldens instead of failing: MODE is one of {', '.join(UPDATE_MODES)} "
                         "(default failed); same as REFRENDER_UPDATE_GOLDENS=MODE; refused under CI. "
                         "Write it --update-goldens=MODE: a separate word is taken as the mode.")
    group.addoption("--strict-goldens", action="store_true", default=False,
                    help="fail a full run when manifest entries were not checked by any test")
    group.addoption("--golden-expectations", default=None, metavar="FILE",
                    help="a GPU port's tolerance profiles (TOML, see refrender.golden.expectations); "
                         "cases are then compared under them instead of exactly")
    parser.addini("golden_dir", "folder of the golden images and manifest.json", default="tests/golden")
    parser.addini("golden_results_dir", "folder of the failure artifacts", default="results/golden")


def pytest_configure(config):
    try:
        mode = resolve_update_mode(os.environ, config.getoption("update_goldens"))
        expectations_file = config.getoption("golden_expectations")
        expectations = Expectations(expectations_file) if expectations_file else None
    except UserError as exc:
        raise pytest.UsageError(str(exc)) from None
    if mode and expectations:
        raise pytest.UsageError("--golden-expectations with an update mode: goldens are written only "
                                "by the CPU reference, never from a GPU port's run")
    root = config.rootpath
    config.stash[STORE] = GoldenStore(root / config.getini("golden_dir"),
                                      root / config.getini("golden_results_dir"),
                                      update=mode, root=root)
    config.stash[EXPECTATIONS] = expectations
    config.stash[RUN] = {"deselected": 0, "finished": 0}


class GoldenFixture:
    """What a test gets as ``golden``: check() bound to the test's node id."""

    def __init__(self, store: GoldenStore, nodeid: str, expectations=None):
        self._store = store
        self._expectations = expectations
        self.nodeid = nodeid

    @property
    def update_mode(self) -> str | None:
        return self._store.update

    @staticmethod
    def case_id(suite: str, name: str | None = None, **params) -> str:
        return make_case_id(suite, name, **params)

    def check(self, case, image=None, arrays=None, params=None, compare=None) -> str:
        """Compare with tests/golden/<case> (see refrender.golden.store.GoldenStore.check)."""
        if compare is None and self._expectations is not None:
            compare = self._expectations.profile_for(case)
        try:
            return self._store.check(case, image=image, arrays=arrays, params=params,
                                     compare=compare, nodeid=self.nodeid)
        except GoldenFailure as failure:
            pytest.fail(str(failure), pytrace=False)


@pytest.fixture
def golden(request) -> GoldenFixture:
    return GoldenFixture(request.config.stash[STORE], request.node.nodeid, request.config.stash[EXPECTATIONS])


def pytest_deselected(items):
    # The hook has no config argument; every item carries it.
    if items:
        items[0].config.stash[RUN]["deselected"] += len(items)


@pytest.hookimpl(wrapper=True)
def pytest_runtest_protocol(item, nextitem):
    result = yield
    item.config.stash[RUN]["finished"] += 1
    return result


def _is_full_run(session) -> bool:
    """Every collected test ran, nothing was deselected, the arguments name the whole suite."""
    config = session.config
    run = config.stash[RUN]
    if os.environ.get("PYTEST_XDIST_WORKER") or run["deselected"] or config.option.keyword \
            or config.option.markexpr or session.shouldstop or session.shouldfail:
        return False
    if run["finished"] != len(session.items) or not session.items:
        return False
    whole = {config.rootpath} | {config.rootpath / p for p in config.getini("testpaths")}
    here = config.invocation_params.dir
    return all(here.joinpath(arg).resolve() in whole for arg in config.args)


@pytest.hookimpl(trylast=True)
def pytest_sessionfinish(session, exitstatus):
    config = session.config
    store = config.stash.get(STORE, None)
    if store is None:
        return
    unused = []
    if _is_full_run(session) and (store.touched or store.manifest.cases()):
        unused = store.unused()
        if unused and store.update == "all":
            for case in unused:
                store.remove_golden(case)
            unused = []
        elif unused and config.getoption("strict_goldens") and session.exitstatus == 0:
            session.exitstatus = pytest.ExitCode.TESTS_FAILED
    config.stash[RUN]["unused"] = unused
    if store.failed:
        config.stash[RUN]["report"] = write_html_report(store.results_dir)


def pytest_terminal_summary(terminalreporter, exitstatus, config):
    store = config.stash.get(STORE, None)
    if store is None:
        return
    lines = session_summary(store, config.stash[RUN].get("unused", []), config.getoption("strict_goldens"))
    report = config.stash[RUN].get("report")
    if report is not None:
        lines.append(("red", f"{len(store.failed)} golden case(s) failed; side by side: {report}"))
    if lines:
        terminalreporter.section("golden images", sep="=", yellow=True)
        for colour, line in lines:
            terminalreporter.write_line(line, **{colour: True})
