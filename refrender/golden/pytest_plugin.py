"""pytest plugin: the ``golden`` fixture and the regenerate switch.

Enabled for this project by ``pytest_plugins = ["refrender.golden.pytest_plugin"]``
in tests/conftest.py; elsewhere by ``-p refrender.golden.pytest_plugin`` or the ini
key ``refrender_golden = true`` (the installed ``pytest11`` entry point, package
refrender_pytest, reads it; it loads nothing else into a pytest run).

    def test_frame(golden):
        golden.check("skybox/frame-0120__yaw-30", image=rgba8_top_row_first,
                     arrays={"depth": depth}, params={"frame": 120, "yaw": 30})

Options: ``--update-goldens[=MODE]`` (MODE missing, failed (the default) or all;
the same as REFRENDER_UPDATE_GOLDENS=MODE, refused under CI),
``--strict-goldens`` (unused manifest entries fail a full run instead of warning)
and ``--golden-expectations=FILE`` (a GPU port's tolerance profiles, expectations.py).
ini keys ``golden_dir`` (default tests/golden) and ``golden_results_dir``
(default results/golden), relative to the rootdir.

Every session that checks a golden case leaves results/golden/report.html and
summary.json (summary.py); an update run also leaves review.html (review.py). A
session that checks none, after one that did, says so and carries the last checking
run's counts: it never shows "all passed" by omission.

Nothing in the goldens crashes the host's pytest: an invalid manifest.json is a usage
error at the session's start (the file, the line, how to restore or regenerate it);
a damaged manifest entry, PNG or .npz fails its case with the files and the command
that regenerates it (store.py), and the update modes failed and all rewrite it.

No state lives in this module: everything hangs off the config, so in-process
pytester runs and xdist workers each get their own store. Under xdist the
manifest writes are merged under a file lock (manifest.py), and the workers' records
are merged by the controller into one summary and into the unused-golden check, which
only the controller makes (a worker sees part of the run): the run is full when as many
tests finished as the workers collected and no worker deselected any.
"""

from __future__ import annotations

import os

import pytest

from refrender.errors import UserError
from refrender.golden import review, summary
from refrender.golden.commands import Commands
from refrender.golden.expectations import Expectations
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
    golden_dir, results_dir = root / config.getini("golden_dir"), root / config.getini("golden_results_dir")
    commands = Commands(golden_dir, results_dir, rootdir=root, cwd=config.invocation_params.dir)
    config.stash[STORE] = GoldenStore(golden_dir, results_dir, update=mode, root=root, commands=commands,
                                      expectations=expectations_file)
    config.stash[EXPECTATIONS] = expectations
    config.stash[RUN] = {"deselected": 0, "finished": 0}
    config.pluginmanager.register(_FinishedTests(config))


@pytest.hookimpl(tryfirst=True)  # before xdist starts its workers
def pytest_sessionstart(session):
    store = session.config.stash.get(STORE, None)
    if store is None:
        return
    try:  # read once, here: an invalid manifest stops the session before any test (not at
        store.manifest  # configure: pytest --help runs no session)
    except UserError as exc:
        raise pytest.UsageError(f"{exc}; restore it (git checkout -- {store.commands.path(store.manifest_path)}), "
                                "or delete it and regenerate every golden: "
                                f"{store.commands.pytest('all')}") from None
    if _is_worker(session.config):
        return
    session.config.stash[RUN]["last"] = summary.start_run(store.results_dir)
    if store.update:
        review.clear_review(store.results_dir)


def _is_worker(config) -> bool:
    """Whether this session is an xdist worker: xdist gives a worker's config its workerinput.
    (Not the PYTEST_XDIST_WORKER variable: a pytest run nested in a worker, such as the
    harness's own pytester and subprocess tests, inherits it without being a worker.)"""
    return hasattr(config, "workerinput")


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
        except GoldenFailure as exc:
            failure = str(exc)
        # Outside the except block: inside it pytest would print the failure twice
        # ("During handling of the above exception, another exception occurred").
        pytest.fail(failure, pytrace=False)


@pytest.fixture
def golden(request) -> GoldenFixture:
    return GoldenFixture(request.config.stash[STORE], request.node.nodeid, request.config.stash[EXPECTATIONS])


def pytest_deselected(items):
    # The hook has no config argument; every item carries it.
    if items:
        items[0].config.stash[RUN]["deselected"] += len(items)


class _FinishedTests:
    """Counts the tests that finished, in this process or (under xdist, on the controller)
    in the workers. pytest_runtest_logfinish has no config argument, so each config gets
    an instance of its own (registered at pytest_configure)."""

    def __init__(self, config):
        self.config = config

    def pytest_runtest_logfinish(self, nodeid, location):
        self.config.stash[RUN]["finished"] += 1


def _is_full_run(session) -> bool:
    """Every collected test ran (session.testscollected: under xdist, a worker's collection),
    nothing was deselected, the arguments name the whole suite."""
    config = session.config
    run = config.stash[RUN]
    if _is_worker(config) or run["deselected"] or config.option.keyword \
            or config.option.markexpr or session.shouldstop or session.shouldfail:
        return False
    if run["finished"] != session.testscollected or not session.testscollected:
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
    run = config.stash[RUN]
    if _is_worker(config):
        summary.write_fragment(store.results_dir, config.workerinput["workerid"], store.records,
                               run["deselected"])
        return
    records, deselected = summary.collect_fragments(store.results_dir, store.records)
    run["deselected"] += deselected
    unused = []
    if _is_full_run(session) and (records or store.manifest.cases()):
        unused = store.unused({r["case"] for r in records})
        if unused and store.update == "all":
            for case in unused:
                store.remove_golden(case)
            unused = []
        elif unused and config.getoption("strict_goldens") and session.exitstatus == 0:
            session.exitstatus = pytest.ExitCode.TESTS_FAILED
    run["unused"] = unused
    run["failed"] = sum(r["outcome"] == "failed" for r in records)
    page = review.write_review_page(store.results_dir, f"this update run ({store.update})", store.commands) \
        if store.update else None
    run["review"] = page
    if records or store.removed:
        built = summary.build_summary(store, records, unused, review=page is not None)
        run["report"] = summary.write_summary(store.results_dir, built)
    elif (store.results_dir / summary.REPORT).exists():  # the placeholder: this run checked nothing
        run["report"] = summary.write_summary(store.results_dir, summary.nothing_checked(store, run.get("last")))


def pytest_terminal_summary(terminalreporter, exitstatus, config):
    store = config.stash.get(STORE, None)
    if store is None:
        return
    run = config.stash[RUN]
    lines = session_summary(store, run.get("unused", []), config.getoption("strict_goldens"))
    if run.get("failed"):
        lines.append(("red", f"{run['failed']} golden case(s) failed; the run's summary, images side by side: "
                             f"{store.commands.path(run['report'])}"))
    if run.get("review"):
        lines.append(("yellow", f"old against new, for review: {store.commands.path(run['review'])}"))
    if lines:
        terminalreporter.section("golden images", sep="=", yellow=True)
        for colour, line in lines:
            terminalreporter.write_line(line, **{colour: True})
