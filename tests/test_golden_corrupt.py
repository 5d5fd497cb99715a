"""Damaged goldens, manifests and results never crash the host's pytest (docs/golden.md,
"A damaged golden"), and a session that checks no case never leaves a green page.

Every damage is made by hand from the file formats (a PNG cut short, an .npz cut short or
holding a pickled object, manifest entries of the wrong shape, text that is not JSON);
the plugin runs in-process through ``pytester``, as in test_golden_harness.py.
"""

import io
import json
import pickle
import zipfile

import numpy as np
import pytest

from refrender.golden import GoldenFailure
from refrender.golden.encoding import CorruptFile, npz_bytes, png_bytes, read_npz, read_png

from golden_helpers import MODULE_HEAD, NODE, make_project, no_update_env, run, scene, store  # noqa: F401

pytest_plugins = ["pytester"]

WITH_ARRAYS = MODULE_HEAD + """
def test_one(golden):
    golden.check("demo/one", image=image(1), arrays={"depth": np.arange(4, dtype=np.float32)})

def test_two(golden):
    golden.check("demo/two", image=image(2))
"""


def project(pytester):
    """demo/one (a PNG and an .npz) and demo/two (a PNG), created; the goldens' folder."""
    pytester.makeini("[pytest]\n")
    pytester.makepyfile(test_demo=WITH_ARRAYS)
    run(pytester, "--update-goldens=missing").assert_outcomes(passed=2)
    return pytester.path / "tests/golden"


def no_raw_exception(result):
    """The session ran to its end: no INTERNALERROR, no traceback from inside the plugin."""
    text = result.stdout.str() + result.stderr.str()
    assert "INTERNALERROR" not in text and "Traceback" not in text, text
    assert not [line for line in text.splitlines() if line.startswith("E   ")], text  # a raised exception
    return text


class Boom:
    """Unpickling it would create the file it names: proof that a pickle member never loads."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return (open, (self.marker, "w"))


def pickled_npz(marker) -> bytes:
    """An .npz whose member depth.npy holds an object array (a pickle), written by numpy."""
    buffer = io.BytesIO()
    np.savez(buffer, depth=np.array([Boom(marker)], dtype=object))
    return buffer.getvalue()


# -- the decoders name the file, whatever the damage --------------------------------------
@pytest.mark.parametrize("cut", [8, 33, 60])  # the signature only, IHDR only, IDAT cut short
def test_a_truncated_png_is_a_corrupt_file(tmp_path, cut):
    data = png_bytes(scene())
    (tmp_path / "a.png").write_bytes(data[:cut])
    with pytest.raises(CorruptFile, match=r"a\.png: not a whole PNG"):
        read_png(tmp_path / "a.png")


@pytest.mark.parametrize("damage", ["half", "no end", "not a zip", "a .npy"])
def test_a_damaged_npz_is_a_corrupt_file(tmp_path, damage):
    data = npz_bytes({"depth": np.arange(64, dtype=np.float32)})
    buffer = io.BytesIO()
    np.save(buffer, np.arange(3))
    damaged = {"half": data[:len(data) // 2], "no end": data[:-10], "not a zip": b"\x00" * 40,
               "a .npy": buffer.getvalue()}[damage]
    (tmp_path / "a.npz").write_bytes(damaged)
    with pytest.raises(CorruptFile, match=r"a\.npz: not a whole \.npz of arrays"):
        read_npz(tmp_path / "a.npz")


def test_a_pickle_member_is_never_unpickled(tmp_path):
    marker = tmp_path / "unpickled"
    (tmp_path / "a.npz").write_bytes(pickled_npz(marker))
    assert zipfile.ZipFile(tmp_path / "a.npz").namelist() == ["depth.npy"]
    with pytest.raises(CorruptFile, match="Object arrays cannot be loaded when allow_pickle=False"):
        read_npz(tmp_path / "a.npz")
    assert not marker.exists()
    with pytest.raises(FileNotFoundError):  # the payload is live: unpickled, it makes the file
        pickle.loads(pickle.dumps(Boom(tmp_path / "no" / "x")))


# -- the store: a damaged golden fails its case, the update modes rewrite it --------------
def test_a_truncated_golden_png_fails_with_the_file_and_the_repair(tmp_path):
    img = scene()
    store(tmp_path, "missing").check("frames/f0", image=img, nodeid=NODE)
    png = tmp_path / "golden/frames/f0.png"
    png.write_bytes(png.read_bytes()[:50])
    with pytest.raises(GoldenFailure) as failure:
        store(tmp_path).check("frames/f0", image=img, nodeid=NODE)
    message = str(failure.value)
    assert message.startswith("golden case frames/f0 is CORRUPT")
    assert "golden/frames/f0.png does not decode: not a whole PNG" in message
    assert f"REFRENDER_UPDATE_GOLDENS=failed python -m pytest '{NODE}'" in message
    assert "git checkout -- " in message and "golden/frames/f0.*" in message
    stats = json.loads((tmp_path / "results/frames/f0/stats.json").read_text())
    assert stats["verdict"] == "corrupt"
    assert store(tmp_path, "failed").check("frames/f0", image=img, nodeid=NODE) == "rewritten"
    assert np.array_equal(read_png(png), img)
    assert store(tmp_path).check("frames/f0", image=img, nodeid=NODE) == "passed"


@pytest.mark.parametrize("entry,said", [
    ([1, 2], "the entry is [1, 2], expected an object"),
    ({"image": "x"}, "its image is \"x\", expected an object with sha256, shape and dtype"),
    ({"image": {"sha256": 5, "shape": [8, 8, 4], "dtype": "uint8"}}, "its image's sha256 is 5, expected 64 hex"),
    ({"image": {"sha256": "0" * 64, "shape": "8x8", "dtype": "uint8"}}, "its image's shape is \"8x8\""),
    ({"arrays": {"depth": None}}, "its array 'depth' is null"),
    ({"params": {}}, "it has neither an image nor arrays"),
])
def test_a_bad_manifest_entry_fails_its_case_and_is_rewritten(tmp_path, entry, said):
    img = scene()
    store(tmp_path, "missing").check("frames/f0", image=img, nodeid=NODE)
    manifest = tmp_path / "golden/manifest.json"
    data = json.loads(manifest.read_text())
    data["cases"]["frames/f0"] = entry
    manifest.write_text(json.dumps(data))
    with pytest.raises(GoldenFailure) as failure:
        store(tmp_path).check("frames/f0", image=img, nodeid=NODE)
    message = str(failure.value)
    assert "is CORRUPT" in message and "manifest.json: the entry of frames/f0: " in message and said in message
    assert "REFRENDER_UPDATE_GOLDENS=failed python -m pytest" in message
    with pytest.raises(GoldenFailure):  # missing never rewrites a golden that is there
        store(tmp_path, "missing").check("frames/f0", image=img, nodeid=NODE)
    assert store(tmp_path, "failed").check("frames/f0", image=img, nodeid=NODE) == "rewritten"
    assert store(tmp_path).check("frames/f0", image=img, nodeid=NODE) == "passed"


# -- the plugin -----------------------------------------------------------------------------
@pytest.mark.parametrize("damage", ["png", "npz", "pickle"])
def test_plugin_damaged_golden_files_fail_their_case(pytester, damage):
    golden = project(pytester)
    marker = pytester.path / "unpickled"
    if damage == "png":
        png = golden / "demo/one.png"
        png.write_bytes(png.read_bytes()[:40])
    elif damage == "npz":
        npz = golden / "demo/one.npz"
        npz.write_bytes(npz.read_bytes()[:30])
    else:
        (golden / "demo/one.npz").write_bytes(pickled_npz(marker))
    result = run(pytester)
    result.assert_outcomes(passed=1, failed=1)
    text = no_raw_exception(result)
    file = "one.png" if damage == "png" else "one.npz"
    assert f"demo/{file} does not decode" in text and "golden case demo/one is CORRUPT" in text
    assert "REFRENDER_UPDATE_GOLDENS=failed python -m pytest test_demo.py::test_one" in text
    assert not marker.exists()
    # the per-case form of the switch, as printed, repairs it
    run(pytester, "--update-goldens=failed", "test_demo.py::test_one").assert_outcomes(passed=1)
    run(pytester).assert_outcomes(passed=2)


def test_plugin_update_all_regenerates_a_truncated_png(pytester, monkeypatch):
    golden = project(pytester)
    png = golden / "demo/two.png"
    png.write_bytes(png.read_bytes()[:45])
    monkeypatch.setenv("REFRENDER_UPDATE_GOLDENS", "all")
    result = run(pytester)
    result.assert_outcomes(passed=2)
    no_raw_exception(result)
    result.stdout.fnmatch_lines(["*goldens rewritten (1)*", "*demo/two*"])
    assert "removed" not in result.stdout.str()
    assert read_png(png).shape == (8, 8, 4)
    monkeypatch.delenv("REFRENDER_UPDATE_GOLDENS")
    run(pytester).assert_outcomes(passed=2)


def test_plugin_a_bad_manifest_entry_fails_its_case(pytester):
    golden = project(pytester)
    data = json.loads((golden / "manifest.json").read_text())
    data["cases"]["demo/two"]["image"] = {"sha256": "not hex", "shape": [8, 8, 4], "dtype": "uint8"}
    (golden / "manifest.json").write_text(json.dumps(data))
    result = run(pytester)
    result.assert_outcomes(passed=1, failed=1)
    text = no_raw_exception(result)
    assert "manifest.json: the entry of demo/two: its image's sha256 is \"not hex\"" in text
    run(pytester, "--update-goldens=failed").assert_outcomes(passed=2)
    assert json.loads((golden / "manifest.json").read_text())["cases"]["demo/two"]["image"]["dtype"] == "uint8"


@pytest.mark.parametrize("text,said", [
    ('{"format": 1,\n "cases": {\n<<<<<<< HEAD\n', "manifest.json, line 3: not valid JSON"),
    ('{"format": 2, "cases": {}}', "keyword 'format' is 2, expected 1"),
    ('[]', "expected an object with keys 'format' and 'cases'"),
])
def test_plugin_an_invalid_manifest_is_a_usage_error(pytester, text, said):
    golden = project(pytester)
    (golden / "manifest.json").write_text(text)
    result = run(pytester)
    assert result.ret == pytest.ExitCode.USAGE_ERROR
    err = result.stderr.str()
    assert said in err and "INTERNALERROR" not in err and "Traceback" not in err, err
    assert "restore it (git checkout -- tests/golden/manifest.json)" in err
    assert "REFRENDER_UPDATE_GOLDENS=all python -m pytest" in err


def test_plugin_damaged_results_are_rewritten(pytester):
    make_project(pytester)
    run(pytester, "--update-goldens=missing").assert_outcomes(passed=2)
    results = pytester.path / "results/golden"
    (results / "summary.json").write_text('{"status": "compl')
    (results / "demo").mkdir(exist_ok=True)
    (results / "demo/one").write_text("a file where the case's artifacts go")
    make_project(pytester, one=5)
    result = run(pytester)
    result.assert_outcomes(passed=1, failed=1)
    no_raw_exception(result)
    assert (results / "demo/one/stats.json").exists()
    assert json.loads((results / "summary.json").read_text())["counts"]["failed"] == 1


# -- a session that checks no case ---------------------------------------------------------
NO_GOLDEN = """
def test_plain():
    assert 1 + 1 == 2
"""


def test_a_session_that_checks_nothing_keeps_the_last_verdict(pytester):
    make_project(pytester)
    run(pytester, "--update-goldens=missing").assert_outcomes(passed=2)
    make_project(pytester, one=5)
    run(pytester).assert_outcomes(passed=1, failed=1)
    results = pytester.path / "results/golden"
    run(pytester, "-k", "nomatch").assert_outcomes()
    page = (results / "report.html").read_text()
    assert "All 0 golden case(s) passed" not in page and "banner ok" not in page.split("</h1>")[1][:60]
    assert "0 cases checked in this run" in page
    assert "The last run that checked cases failed: 1 of 2 golden case(s)." in page
    assert 'src="demo/one/diff.png"' in page  # that run's figures, still there
    summary = json.loads((results / "summary.json").read_text())
    assert summary["status"] == "nothing checked" and summary["counts"]["cases"] == 0
    assert summary["last_checked"]["status"] == "complete"
    assert summary["last_checked"]["counts"]["failed"] == 1
    pytester.makepyfile(test_other=NO_GOLDEN)  # a run of tests that check no golden: the same
    run(pytester, "test_other.py").assert_outcomes(passed=1)
    again = json.loads((results / "summary.json").read_text())
    assert again["status"] == "nothing checked" and again["last_checked"]["counts"]["failed"] == 1
    make_project(pytester, one=1)
    run(pytester, "test_demo.py").assert_outcomes(passed=2)
    run(pytester, "-k", "nomatch").assert_outcomes()
    page = (results / "report.html").read_text()
    assert "0 cases checked in this run" in page
    assert "The last run that checked cases passed all 2 golden case(s)." in page
    assert json.loads((results / "summary.json").read_text())["last_checked"]["counts"]["passed"] == 2


def test_a_first_session_that_checks_nothing_writes_no_page(pytester):
    make_project(pytester)
    run(pytester, "-k", "nomatch").assert_outcomes()
    assert not (pytester.path / "results/golden/report.html").exists()
