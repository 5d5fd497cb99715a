"""The run summary (report.html + summary.json) and the review of changed goldens
(review.html after an update run; ``python -m refrender.golden diff REV``).

The pages themselves are opened in a real browser in test_golden_browser.py; here
their content and files are checked. Expected values come from how the synthetic
images are built (uniform images of a known value), not from the harness.
"""

import json
import subprocess

import numpy as np
import pytest

from golden_helpers import MODULE_HEAD, broken_links, cli, no_update_env, run, store  # noqa: F401 (fixture)

from refrender.golden.encoding import read_png

pytest_plugins = ["pytester"]

THREE_CASES = MODULE_HEAD + """
def test_a(golden):
    golden.check("demo/a", image=image({a}))

def test_b(golden):
    golden.check("demo/b", image=image(2), arrays={{"depth": np.full((2, 2), {depth}, np.uint32)}})

def test_c(golden):
    golden.check("other/c", image=image(3))
"""


def project(pytester, a=1, depth=7):
    pytester.makeini("[pytest]\n")
    pytester.makepyfile(test_demo=THREE_CASES.format(a=a, depth=depth))


def test_summary_lists_every_case_failures_first(pytester):
    project(pytester)
    run(pytester, "--update-goldens=missing").assert_outcomes(passed=3)
    project(pytester, a=9, depth=8)
    run(pytester).assert_outcomes(passed=1, failed=2)
    results = pytester.path / "results/golden"
    summary = json.loads((results / "summary.json").read_text())
    assert [(c["case"], c["outcome"]) for c in summary["cases"]] == [
        ("demo/a", "failed"), ("demo/b", "failed"), ("other/c", "passed")]
    assert summary["counts"]["cases"] == 3 and summary["counts"]["failed"] == 2
    assert summary["counts"]["passed"] == 1
    assert summary["commands"]["regenerate"] == (
        "REFRENDER_UPDATE_GOLDENS=failed python -m pytest test_demo.py::test_a test_demo.py::test_b")
    assert summary["commands"]["accept"] == "python -m refrender.golden accept --all"
    assert {"refrender", "git_commit", "numpy", "pillow"} <= set(summary["run"]["provenance"])
    assert summary["run"]["reference"] is True and summary["run"]["update_mode"] is None
    report = (results / "report.html").read_text()
    assert broken_links(results / "report.html") == []
    assert report.index("demo/a") < report.index("demo/b") < report.index("other/c")
    assert summary["commands"]["regenerate"] in report  # the banner
    assert 'href="demo/b/actual.depth.npy"' in report and 'href="demo/b/stats.json"' in report
    assert 'href="summary.json"' in report
    assert 'href="../../tests/golden/other/c.png"' in report  # a passed case links its golden


def test_accept_marks_the_summary(pytester, monkeypatch):
    project(pytester)
    run(pytester, "--update-goldens=missing")
    project(pytester, a=9)
    run(pytester)
    monkeypatch.chdir(pytester.path)
    assert cli("accept", "demo/a")[0] == 0
    results = pytester.path / "results/golden"
    summary = json.loads((results / "summary.json").read_text())
    assert summary["cases"][0] == {"case": "demo/a", "test": "test_demo.py::test_a", "outcome": "accepted",
                                   "verdict": "mismatch", "artifacts": None, "golden": ["../../tests/golden/demo/a.png"]}
    assert summary["counts"]["failed"] == 0 and summary["commands"] == {}
    assert broken_links(results / "report.html") == []


def test_update_run_writes_the_review_page(pytester):
    project(pytester)
    run(pytester, "--update-goldens=missing").assert_outcomes(passed=3)
    project(pytester, a=9)
    pytester.makepyfile(test_more="def test_d(golden):\n    import numpy as np\n"
                                  "    golden.check('demo/d', image=np.full((4, 4, 3), 40, np.uint8))\n")
    result = run(pytester, "--update-goldens=failed")
    result.assert_outcomes(passed=4)
    result.stdout.fnmatch_lines(["*old against new, for review: results/golden/review.html"])
    results = pytester.path / "results/golden"
    review = (results / "review.html").read_text()
    assert broken_links(results / "review.html") == []
    assert '<section id="demo/a" class="rewritten">' in review and '<section id="demo/d" class="created">' in review
    assert "demo/b" not in review and "other/c" not in review  # unchanged: not shown
    assert np.all(read_png(results / "review/demo/a/expected.png") == 1)  # old
    assert np.all(read_png(results / "review/demo/a/actual.png") == 9)  # new
    assert "64 pixels differ (100.0 %), max |Δ| R=8 G=8 B=8 A=8" in review
    assert not (results / "review/demo/d/expected.png").exists()  # created: new only
    summary = json.loads((results / "summary.json").read_text())
    assert summary["review"] == "review.html"
    assert [c["outcome"] for c in summary["cases"]] == ["created", "rewritten", "passed", "passed"]
    # A later run that writes nothing leaves the review; the next update run replaces it.
    run(pytester).assert_outcomes(passed=4)
    assert (results / "review.html").exists()
    run(pytester, "--update-goldens=missing").assert_outcomes(passed=4)
    assert not (results / "review.html").exists()


def test_removed_goldens_are_reviewed_too(pytester):
    project(pytester)
    run(pytester, "--update-goldens=missing")
    pytester.makepyfile(test_demo=THREE_CASES.format(a=1, depth=7).split("def test_c")[0])
    run(pytester, "--update-goldens=all").assert_outcomes(passed=2)
    results = pytester.path / "results/golden"
    assert '<section id="other/c" class="removed">' in (results / "review.html").read_text()
    assert np.all(read_png(results / "review/other/c/expected.png") == 3)
    assert json.loads((results / "summary.json").read_text())["removed"] == ["other/c"]


def git(repo, *args):
    env = {"GIT_AUTHOR_NAME": "t", "GIT_AUTHOR_EMAIL": "t@t", "GIT_COMMITTER_NAME": "t",
           "GIT_COMMITTER_EMAIL": "t@t", "PATH": "/usr/bin:/bin", "HOME": str(repo)}
    subprocess.run(["git", "-C", str(repo), *args], check=True, capture_output=True, env=env)


def test_diff_against_a_git_revision(tmp_path, monkeypatch):
    image = lambda v: np.full((6, 6, 4), v, np.uint8)  # noqa: E731
    s = store(tmp_path, "missing")
    for case, value in (("demo/same", 1), ("demo/changed", 2), ("demo/gone", 3)):
        s.check(case, image=image(value))
    git(tmp_path, "init", "-q")
    git(tmp_path, "add", "golden")
    git(tmp_path, "commit", "-q", "-m", "goldens")
    rewriting = store(tmp_path, "failed")
    rewriting.check("demo/changed", image=image(5))
    rewriting.check("demo/new", image=image(7))
    rewriting.remove_golden("demo/gone")
    monkeypatch.chdir(tmp_path)
    rc, out, err = cli("--golden-dir", "golden", "--results-dir", "results", "diff", "HEAD")
    assert rc == 0, err
    assert out.splitlines()[:3] == ["rewritten demo/changed", "created   demo/new", "removed   demo/gone"]
    assert "3 golden(s) differ from HEAD; old against new: results/review.html" in out
    assert np.all(read_png(tmp_path / "results/review/demo/changed/expected.png") == 2)
    assert np.all(read_png(tmp_path / "results/review/demo/changed/actual.png") == 5)
    assert np.all(read_png(tmp_path / "results/review/demo/gone/expected.png") == 3)
    page = (tmp_path / "results/review.html").read_text()
    assert "demo/same" not in page and "git revision HEAD" in page
    assert broken_links(tmp_path / "results/review.html") == []
    rc, _, err = cli("--golden-dir", "golden", "--results-dir", "results", "diff", "no-such-rev")
    assert rc == 2 and err.strip() == "refrender.golden: error: diff: git knows no revision 'no-such-rev'"


def test_diff_outside_git_is_one_line(tmp_path, monkeypatch):
    store(tmp_path, "missing").check("demo/a", image=np.zeros((2, 2, 3), np.uint8))
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("GIT_CEILING_DIRECTORIES", str(tmp_path.parent))
    rc, _, err = cli("--golden-dir", "golden", "diff", "HEAD")
    assert rc == 2 and err.strip() == "refrender.golden: error: diff: golden is not inside a git repository"


def test_the_review_suite_name_is_reserved(tmp_path):
    from refrender.errors import UserError

    with pytest.raises(UserError, match="suite name 'review' is reserved"):
        store(tmp_path).check("review/x", image=np.zeros((2, 2, 3), np.uint8))


def test_pytest_help_leaves_the_summary_alone(pytester):
    project(pytester)
    run(pytester, "--update-goldens=missing")
    results = pytester.path / "results/golden"
    before = (results / "report.html").read_text()
    assert run(pytester, "--help").ret == 0
    assert (results / "report.html").read_text() == before  # --help runs no session


def test_workers_records_are_merged(tmp_path):
    from refrender.golden import summary

    summary.write_fragment(tmp_path, "gw1", [{"case": "b/two", "test": "t.py::b", "outcome": "passed"}], 2)
    summary.write_fragment(tmp_path, "gw0", [{"case": "a/one", "test": "t.py::a", "outcome": "failed"}], 3)
    merged, deselected = summary.collect_fragments(tmp_path, [])
    assert [r["case"] for r in merged] == ["a/one", "b/two"]  # by worker name: a fixed order
    assert deselected == 5
    assert not (tmp_path / ".run").exists()


def test_report_command_and_earlier_results(pytester, monkeypatch):
    project(pytester)
    run(pytester, "--update-goldens=missing")
    project(pytester, a=9)
    run(pytester).assert_outcomes(passed=2, failed=1)
    run(pytester, "-k", "test_c").assert_outcomes(passed=1)  # demo/a's results stay from the run before
    results = pytester.path / "results/golden"
    summary = json.loads((results / "summary.json").read_text())
    assert summary["earlier"] == ["demo/a"] and summary["counts"]["cases"] == 1
    assert 'href="demo/a/stats.json"' in (results / "report.html").read_text()
    monkeypatch.chdir(pytester.path)
    (results / "report.html").unlink()
    rc, out, _ = cli("report")
    assert rc == 0 and (results / "report.html").exists()
    (results / "summary.json").unlink()
    rc, _, err = cli("report")
    assert rc == 2 and "no complete run summary" in err
