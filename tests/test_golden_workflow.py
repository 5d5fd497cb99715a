"""The golden workflow as a downstream project meets it (issue 12): a port's run
cannot become a golden, each run leaves its own summary, a failure prints once,
one changed pixel is visible, printed commands run where they are printed, the
CLI's messages, the review of changed goldens (after an update run, and against a
git revision).

Expected values come from how the synthetic images are built (a uniform image of
value v, one pixel changed by hand), never from the harness's own output.
"""

import json
import shlex
import subprocess

import numpy as np
import pytest

from refrender.golden import GoldenFailure, Threshold
from refrender.golden import __main__ as golden_cli
from refrender.golden.encoding import read_png

from golden_helpers import (TEST_MODULE, broken_links, cli, make_project, no_update_env, run,  # noqa: F401
                            scene, store)

pytest_plugins = ["pytester"]

PORT_PROFILE = '[profiles.port]\nmode = "threshold"\nchannel = 1\n\n[[cases]]\nmatch = "*"\nprofile = "port"\n'


# -- defect 1: a port's output never becomes a golden -----------------------------------------
def test_accept_refuses_a_port_runs_output(pytester):
    make_project(pytester)
    run(pytester, "--update-goldens=missing").assert_outcomes(passed=2)
    golden_png = pytester.path / "tests/golden/demo/one.png"
    before = golden_png.read_bytes()
    make_project(pytester, one=5)  # off by 4: fails the port profile's threshold of 1
    pytester.makefile(".toml", port=PORT_PROFILE)
    result = run(pytester, "--golden-expectations=port.toml")
    result.assert_outcomes(passed=1, failed=1)
    output = result.stdout.str()
    assert "a GPU port's run" in output and "refrender.golden accept" not in output
    rc, _, err = cli("accept", "demo/one")
    assert rc == 2 and "refused" in err and "threshold" in err and "port.toml" in err
    assert len(err.strip().splitlines()) == 1  # one line, no traceback
    assert cli("accept", "--all")[0] == 2
    assert golden_png.read_bytes() == before


def test_accept_refuses_an_explicit_tolerance_profile(tmp_path):
    img = scene()
    store(tmp_path, "missing").check("frames/f0", image=img)
    with pytest.raises(GoldenFailure) as failure:
        store(tmp_path).check("frames/f0", image=scene(tint=5), compare=Threshold(channel=1))
    assert "refrender.golden accept" not in str(failure.value) and "regenerate" not in str(failure.value)
    dirs = ["--golden-dir", str(tmp_path / "golden"), "--results-dir", str(tmp_path / "results")]
    rc, _, err = cli(*dirs, "accept", "frames/f0")
    assert rc == 2 and "refused" in err
    assert np.array_equal(read_png(tmp_path / "golden/frames/f0.png"), img)


# -- defect 2: every run leaves a summary of that run ---------------------------------------
def test_each_run_leaves_a_report_of_that_run(pytester):
    make_project(pytester)
    run(pytester, "--update-goldens=missing").assert_outcomes(passed=2)
    results = pytester.path / "results/golden"
    make_project(pytester, one=5)
    run(pytester).assert_outcomes(passed=1, failed=1)
    assert "demo/one/expected.png" in (results / "report.html").read_text()
    assert broken_links(results / "report.html") == []
    make_project(pytester, one=1)  # passes again: the failure's artifacts go
    run(pytester).assert_outcomes(passed=2)
    assert broken_links(results / "report.html") == []  # the old page pointed at them
    assert "demo/one/expected.png" not in (results / "report.html").read_text()
    summary = json.loads((results / "summary.json").read_text())
    assert summary["status"] == "complete" and summary["counts"]["failed"] == 0
    assert summary["counts"]["passed"] == 2
    make_project(pytester, one=6)
    run(pytester, "--update-goldens=failed").assert_outcomes(passed=2)  # an update run too
    summary = json.loads((results / "summary.json").read_text())
    assert [c["outcome"] for c in summary["cases"]] == ["rewritten", "passed"]
    assert broken_links(results / "report.html") == [] and broken_links(results / "review.html") == []


def test_an_interrupted_run_leaves_a_placeholder(tmp_path):
    from refrender.golden import summary

    (tmp_path / "report.html").write_text("<img src='demo/one/actual.png'>")
    summary.start_run(tmp_path)
    assert "in progress" in (tmp_path / "report.html").read_text()
    assert json.loads((tmp_path / "summary.json").read_text())["status"] == "in progress"
    assert broken_links(tmp_path / "report.html") == []


# -- defect 3: a failure prints once -------------------------------------------------------
def test_a_failure_is_printed_once(pytester):
    make_project(pytester)
    run(pytester, "--update-goldens=missing")
    make_project(pytester, one=5)
    output = run(pytester).stdout.str()
    assert "During handling of the above exception" not in output
    assert output.count("max |Δ| R=4 G=4 B=4 A=4") == 1


# -- defect 4: one changed pixel in a large image is visible ---------------------------------
def test_one_changed_pixel_is_shown_magnified(tmp_path):
    img = np.zeros((800, 800, 4), np.uint8)
    img[..., 2], img[..., 3] = 90, 255
    store(tmp_path, "missing").check("big/frame", image=img)
    changed = img.copy()
    changed[303, 517, 0] = 1  # x = 517, row 303 from the top
    with pytest.raises(GoldenFailure):
        store(tmp_path).check("big/frame", image=changed)
    out = tmp_path / "results/big/frame"
    stats = json.loads((out / "stats.json").read_text())
    # The 16 x 16 window centred on the pixel: x 509..524, rows 295..310.
    assert stats["crop"] == {"x": 509, "row_from_top": 295, "width": 16, "height": 16}
    mask = read_png(out / "crop.mask.png")
    assert mask.shape == (16, 16, 3) and tuple(mask[8, 8]) == (255, 0, 0)
    assert (mask[..., 0] == 255).sum() == 1 and tuple(mask[0, 0]) == (0, 255, 0)
    assert tuple(read_png(out / "crop.actual.png")[8, 8]) == (1, 0, 90, 255)
    assert tuple(read_png(out / "crop.expected.png")[8, 8]) == (0, 0, 90, 255)


def test_crop_window_stays_inside_the_image():
    from refrender.golden.artifacts import crop_window

    assert crop_window((800, 800), 0, 0) == {"x": 0, "row_from_top": 0, "width": 16, "height": 16}
    assert crop_window((800, 800), 799, 799) == {"x": 784, "row_from_top": 784, "width": 16, "height": 16}
    assert crop_window((8, 40), 39, 3) == {"x": 24, "row_from_top": 0, "width": 16, "height": 8}


def test_report_links_full_size_images_and_crops(pytester):
    make_project(pytester)
    run(pytester, "--update-goldens=missing")
    make_project(pytester, one=5)
    run(pytester)
    report = (pytester.path / "results/golden/report.html").read_text()
    for name in ("expected.png", "actual.png", "diff.png", "mask.png", "crop.mask.png", "stats.json"):
        assert f'href="demo/one/{name}"' in report, name


# -- defect 5: printed commands follow the ini folders and the working directory -------------
def test_printed_commands_run_where_they_are_printed(pytester, monkeypatch):
    pytester.makeini("[pytest]\ngolden_dir = goldens\ngolden_results_dir = out/golden\n")
    sub = pytester.mkdir("sub")
    (sub / "test_demo.py").write_text(TEST_MODULE.format(one=1))
    run(pytester, "--update-goldens=missing").assert_outcomes(passed=2)
    assert (pytester.path / "goldens/demo/one.png").exists()
    (sub / "test_demo.py").write_text(TEST_MODULE.format(one=5))
    monkeypatch.chdir(sub)
    result = run(pytester)
    result.assert_outcomes(passed=1, failed=1)
    lines = result.stdout.lines
    regenerate = next(line for line in lines if "regenerate:" in line).split("regenerate: ")[1]
    accept = next(line for line in lines if "accept this run's output:" in line).split("output: ")[1]
    review = next(line for line in lines if "then review:" in line)
    # From sub/: the node id is relative to sub/, the CLI is given the ini's folders.
    assert regenerate == "REFRENDER_UPDATE_GOLDENS=failed python -m pytest test_demo.py::test_one"
    assert accept == "python -m refrender.golden --golden-dir ../goldens --results-dir ../out/golden accept demo/one"
    assert "git diff ../goldens" in review
    rc, out, err = cli(*shlex.split(accept)[3:])
    assert rc == 0, err
    assert np.all(read_png(pytester.path / "goldens/demo/one.png") == 5)
    run(pytester, "test_demo.py::test_one").assert_outcomes(passed=1)  # the printed node id runs


# -- defects 6 and 10: the CLI says what is missing ---------------------------------------------
def test_accept_all_with_no_results_says_so(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    rc, _, err = cli("accept", "--all")
    assert rc == 2
    assert err.strip() == ("refrender.golden: error: accept --all: no case has results under results/golden "
                           "(a failing golden test leaves them there); nothing to accept")


@pytest.mark.parametrize("command", ["list", "verify", "remove x/y"])
def test_commands_without_a_golden_folder_say_so(tmp_path, monkeypatch, command):
    monkeypatch.chdir(tmp_path)
    rc, out, err = cli(*command.split())
    assert rc == 2 and out == ""
    assert err.strip() == ("refrender.golden: error: no golden folder: tests/golden does not exist "
                           "(run from the project's root, or give --golden-dir)")
    (tmp_path / "tests/golden").mkdir(parents=True)
    rc, out, err = cli(*command.split())
    assert rc == 2 and "tests/golden: no manifest.json, so not a golden folder" in err


def test_help_stands_alone(capsys):
    with pytest.raises(SystemExit):
        golden_cli.main(["--help"])
    text = capsys.readouterr().out
    assert "GOLDEN.md" not in text and "shared" not in text
    for word in ("accept", "verify", "diff", "report", "remove", "--golden-dir", "--results-dir"):
        assert word in text
