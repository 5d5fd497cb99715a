"""Self-tests of the golden-image harness (refrender.golden).

Synthetic images only, built in each test; expected values by hand or from the
formulas in the modules' docstrings (sha256 layout, x16 diff gain, mask colours),
never from the harness output itself. The plugin tests run pytest in-process
through the ``pytester`` fixture.
"""

import hashlib
import json

import numpy as np
import pytest

from refrender.errors import UserError
from refrender.golden import ENV_VAR, Exact, Fuzzy, GoldenFailure, GoldenStore, Threshold
from refrender.golden import __main__ as golden_cli
from refrender.golden.compare import compare_arrays, compare_images
from refrender.golden.encoding import (array_sha256, npz_bytes, png_bytes, png_chunk_types, read_npz,
                                       read_png, write_npz)
from refrender.golden.store import make_case_id, resolve_update_mode

from golden_helpers import NODE, TEST_MODULE, make_project, no_update_env, run, scene, store  # noqa: F401

pytest_plugins = ["pytester"]

# -- canonical encoding ---------------------------------------------------------------
def test_sha256_is_header_plus_bytes():
    img = np.arange(24, dtype=np.uint8).reshape(2, 3, 4)
    assert array_sha256(img) == hashlib.sha256(b"|u1:2x3x4;" + bytes(range(24))).hexdigest()
    depth = np.array([[0.5, -0.0]], np.float32)
    assert array_sha256(depth) == hashlib.sha256(b"<f4:1x2;" + depth.tobytes()).hexdigest()
    assert array_sha256(img.reshape(3, 2, 4)) != array_sha256(img)  # shape is part of the hash
    assert array_sha256(depth.astype(">f4")) == array_sha256(depth)  # byte order is not


@pytest.mark.parametrize("channels", [3, 4])
def test_png_is_canonical_and_lossless(tmp_path, channels):
    img = scene()[..., :channels].copy()
    first, second = png_bytes(img), png_bytes(img.copy())
    assert first == second
    chunks = png_chunk_types(first)
    assert chunks[0] == "IHDR" and chunks[-1] == "IEND" and set(chunks) == {"IHDR", "IDAT", "IEND"}
    assert b"tIME" not in first and b"tEXt" not in first
    (tmp_path / "a.png").write_bytes(first)
    assert np.array_equal(read_png(tmp_path / "a.png"), img)


def test_npz_is_canonical_and_keeps_bits(tmp_path):
    nan_payload = np.array([0x7FC00001], np.uint32).view(np.float32)
    arrays = {"depth": np.array([[0.25, -0.0], [nan_payload[0], np.inf]], np.float32),
              "ids": np.arange(6, dtype=np.uint32)}
    assert npz_bytes(arrays) == npz_bytes(dict(reversed(list(arrays.items()))))
    write_npz(tmp_path / "a.npz", arrays)
    back = read_npz(tmp_path / "a.npz")
    assert back["depth"].dtype == np.float32 and back["depth"].tobytes() == arrays["depth"].tobytes()
    assert np.array_equal(back["ids"], arrays["ids"])


# -- the check: missing, update, mismatch ----------------------------------------------
def test_missing_golden_fails_with_the_command(tmp_path):
    with pytest.raises(GoldenFailure) as failure:
        store(tmp_path).check("frames/f0", image=scene(), nodeid=NODE)
    message = str(failure.value)
    assert "MISSING" in message
    assert f"REFRENDER_UPDATE_GOLDENS=missing python -m pytest '{NODE}'" in message
    assert (tmp_path / "results/frames/f0/actual.png").exists()


def test_update_missing_creates_then_passes(tmp_path):
    img, depth = scene(), np.linspace(0, 1, 48 * 48, dtype=np.float32).reshape(48, 48)
    assert store(tmp_path, "missing").check("frames/f0", image=img, arrays={"depth": depth},
                                            params={"frame": 0}, nodeid=NODE) == "created"
    assert read_png(tmp_path / "golden/frames/f0.png").tobytes() == img.tobytes()
    entry = json.loads((tmp_path / "golden/manifest.json").read_text())["cases"]["frames/f0"]
    assert entry["image"] == {"sha256": hashlib.sha256(b"|u1:48x48x4;" + img.tobytes()).hexdigest(),
                              "shape": [48, 48, 4], "dtype": "uint8"}
    assert entry["arrays"]["depth"]["shape"] == [48, 48] and entry["params"] == {"frame": 0}
    assert {"refrender", "git_commit", "numpy", "numba", "pillow"} <= set(entry["provenance"])
    assert store(tmp_path).check("frames/f0", image=img, arrays={"depth": depth},
                                 params={"frame": 0}, nodeid=NODE) == "passed"


def test_changed_pixel_fails_and_writes_artifacts(tmp_path):
    img = scene()
    store(tmp_path, "missing").check("frames/f0", image=img, nodeid=NODE)
    changed = img.copy()
    changed[5, 7] = (changed[5, 7].astype(int) + (3, 0, 0, -2)).astype(np.uint8)
    with pytest.raises(GoldenFailure) as failure:
        store(tmp_path).check("frames/f0", image=changed, nodeid=NODE)
    message = str(failure.value)
    out = tmp_path / "results/frames/f0"
    for name in ("actual.png", "expected.png", "diff.png", "diff_alpha.png", "mask.png", "stats.json"):
        assert (out / name).exists() and name in message
    assert "1 pixels differ" in message and "max |Δ| R=3 G=0 B=0 A=2" in message
    assert "x=7, row 5" in message and "REFRENDER_UPDATE_GOLDENS=failed" in message
    diff, mask = read_png(out / "diff.png"), read_png(out / "mask.png")
    assert tuple(diff[5, 7]) == (48, 0, 0) and diff.sum() == 48  # x16
    assert tuple(read_png(out / "diff_alpha.png")[5, 7]) == (32, 32, 32)
    assert tuple(mask[5, 7]) == (255, 0, 0) and tuple(mask[0, 0]) == (0, 255, 0)
    stats = json.loads((out / "stats.json").read_text())
    assert stats["image"]["differing_pixels"] == 1
    assert stats["image"]["first_difference"]["actual"] == changed[5, 7].tolist()
    assert np.array_equal(read_png(out / "actual.png"), changed)
    # Passing again removes the stale artifacts.
    assert store(tmp_path).check("frames/f0", image=img, nodeid=NODE) == "passed"
    assert not out.exists()


def test_update_modes(tmp_path):
    img, changed = scene(), scene(tint=1)
    store(tmp_path, "missing").check("frames/f0", image=img, nodeid=NODE)
    with pytest.raises(GoldenFailure):  # missing never rewrites a golden that differs
        store(tmp_path, "missing").check("frames/f0", image=changed, nodeid=NODE)
    rewriting = store(tmp_path, "failed")
    assert rewriting.check("frames/f0", image=changed, nodeid=NODE) == "rewritten"
    assert rewriting.rewritten == ["frames/f0"]
    assert store(tmp_path).check("frames/f0", image=changed, nodeid=NODE) == "passed"


def test_update_refused_under_ci():
    for mode in ("missing", "failed", "all"):
        with pytest.raises(UserError, match="refused.*CI"):
            resolve_update_mode({"CI": "true", ENV_VAR: mode})
        with pytest.raises(UserError, match="refused"):
            resolve_update_mode({"CI": "1"}, option=mode)
    with pytest.raises(UserError, match="expected one of missing, failed, all"):
        resolve_update_mode({ENV_VAR: "everything"})
    assert resolve_update_mode({"CI": "true"}) is None
    assert resolve_update_mode({ENV_VAR: "all"}, option="missing") == "missing"


def test_update_refusal_names_what_the_user_gave():
    with pytest.raises(UserError, match=r"^--update-goldens=missing refused: .*CI='true'"):
        resolve_update_mode({"CI": "true"}, option="missing")
    with pytest.raises(UserError, match=rf"^{ENV_VAR}=failed refused"):
        resolve_update_mode({"CI": "true", ENV_VAR: "failed"})
    with pytest.raises(UserError, match=r"^--update-goldens: got 'everything'"):
        resolve_update_mode({}, option="everything")


@pytest.mark.parametrize("value", ["false", "False", "0", "no", "off", ""])
def test_ci_false_is_not_ci(value):
    # CI=false is how a developer says "not CI" (GitHub sets CI=true); only a real CI refuses.
    assert resolve_update_mode({"CI": value}, option="missing") == "missing"


@pytest.mark.parametrize("change, same", [
    (lambda d: d, True),
    (lambda d: np.where(d == 0.25, np.float32(-0.0) * 0 + np.float32(0.25), d), True),
    (lambda d: np.where(d == 0, np.float32(-0.0), d), False),                       # -0.0 != +0.0 by bits
    (lambda d: np.nextafter(d, np.float32(2)), False),                              # one ULP
    (lambda d: np.where(np.isnan(d), np.array([0x7FC00002], np.uint32).view(np.float32), d), False),
])
def test_float_arrays_compare_by_bits(tmp_path, change, same):
    nan = np.array([0x7FC00001], np.uint32).view(np.float32)[0]
    depth = np.array([[0.0, 0.25], [nan, 1.0]], np.float32)
    store(tmp_path, "missing").check("bufs/depth", arrays={"depth": depth}, nodeid=NODE)
    actual = change(depth.copy()).astype(np.float32)
    if same:
        assert store(tmp_path).check("bufs/depth", arrays={"depth": actual}, nodeid=NODE) == "passed"
    else:
        with pytest.raises(GoldenFailure, match="differ by bits"):
            store(tmp_path).check("bufs/depth", arrays={"depth": actual}, nodeid=NODE)
        assert (tmp_path / "results/bufs/depth/actual.depth.npy").exists()
        saved = np.load(tmp_path / "results/bufs/depth/actual.depth.npy")
        assert saved.tobytes() == actual.tobytes()


def test_hand_edited_png_is_reported(tmp_path):
    img = scene()
    store(tmp_path, "missing").check("frames/f0", image=img, nodeid=NODE)
    edited = img.copy()
    edited[0, 0, 0] ^= 1
    (tmp_path / "golden/frames/f0.png").write_bytes(png_bytes(edited))
    with pytest.raises(GoldenFailure, match="does not decode to the manifest's sha256"):
        store(tmp_path).check("frames/f0", image=img, nodeid=NODE)


def test_manifest_writes_merge_with_other_processes(tmp_path):
    from refrender.golden.manifest import Manifest

    first, second = Manifest(tmp_path / "m.json"), Manifest(tmp_path / "m.json")  # two xdist workers
    first.set("a/one", {"params": {}})
    second.set("a/two", {"params": {}})
    first.set("a/three", {"params": {}})
    assert Manifest(tmp_path / "m.json").cases() == ["a/one", "a/three", "a/two"]
    (tmp_path / "m.json").write_text('{"format": 1,\n "cases": [}')
    with pytest.raises(UserError, match="m.json, line 2: not valid JSON"):
        Manifest(tmp_path / "m.json")


def test_user_mistakes_raise_user_errors(tmp_path):
    s = store(tmp_path)
    for case in ("nosuite", "a/b/c", "sky box/x", "s/.hidden"):
        with pytest.raises(UserError, match="suite/case_id"):
            s.check(case, image=scene(), nodeid=NODE)
    with pytest.raises(UserError, match="uint8"):
        s.check("s/float", image=scene().astype(np.float32), nodeid=NODE)
    with pytest.raises(UserError, match="3 or 4"):
        s.check("s/gray", image=scene()[..., 0], nodeid=NODE)
    with pytest.raises(UserError, match="array name"):
        s.check("s/arr", arrays={"bad name": np.zeros(2)}, nodeid=NODE)
    s2 = store(tmp_path, "missing")
    s2.check("s/dup", image=scene(), nodeid="a.py::one")
    with pytest.raises(UserError, match="checked by two tests"):
        s2.check("s/dup", image=scene(), nodeid="a.py::two")


def test_case_ids_from_params():
    assert make_case_id("skybox", frame=120, yaw=30.0, pitch=-10) == "skybox/frame-120__yaw-30__pitch--10"
    assert make_case_id("cubemap", "gbuffer", face="+x", size=(64, 64)) == "cubemap/gbuffer__face-_x__size-64_64"


def test_accept_copies_the_failed_output(tmp_path, capsys):
    img, changed = scene(), scene(disc=False)
    depth = np.ones((4, 4), np.float32)
    store(tmp_path, "missing").check("frames/f0", image=img, arrays={"depth": depth}, nodeid=NODE)
    with pytest.raises(GoldenFailure):
        store(tmp_path).check("frames/f0", image=changed, arrays={"depth": depth * 2}, nodeid=NODE)
    dirs = ["--golden-dir", str(tmp_path / "golden"), "--results-dir", str(tmp_path / "results")]
    assert golden_cli.main(dirs + ["accept", "frames/f0"]) == 0
    assert store(tmp_path).check("frames/f0", image=changed, arrays={"depth": depth * 2}, nodeid=NODE) == "passed"
    assert golden_cli.main(dirs + ["verify"]) == 0
    assert golden_cli.main(dirs + ["list"]) == 0
    assert "frames/f0  image 48x48x4" in capsys.readouterr().out


# -- comparison modes: mutation self-tests (known mutations, each profile's verdict) --
def lsb_noise(img):
    rng = np.random.default_rng(7)
    noise = rng.integers(-1, 2, size=img.shape[:2] + (3,))
    out = img.copy()
    out[..., :3] = np.clip(img[..., :3].astype(int) + noise, 0, 255)
    return out


MUTATIONS = {
    "identical": lambda: scene(),
    "lsb_noise": lambda: lsb_noise(scene()),
    "edge_shift_1px": lambda: scene(edge_x=31),
    "missing_disc": lambda: scene(disc=False),
    "fog_tint_3": lambda: scene(tint=3),
    "swapped_halves": lambda: np.roll(scene(), 24, axis=1),
}
PROFILES = {
    "exact": Exact(),
    "threshold1": Threshold(channel=1),
    "threshold1_pos1": Threshold(channel=1, position_deviation=1),
    "fuzzy": Fuzzy(threshold=0.05),
}
# Which profile accepts which mutation: what each tolerance promises.
ACCEPTS = {
    "identical": {"exact", "threshold1", "threshold1_pos1", "fuzzy"},
    "lsb_noise": {"threshold1", "threshold1_pos1", "fuzzy"},
    "edge_shift_1px": {"threshold1_pos1", "fuzzy"},
    "missing_disc": set(),
    "fog_tint_3": {"fuzzy"},  # inside dEQP's dead zone of 4
    "swapped_halves": set(),
}


@pytest.mark.parametrize("mutation", sorted(MUTATIONS))
@pytest.mark.parametrize("profile", sorted(PROFILES))
def test_profile_verdicts_on_mutations(mutation, profile):
    result = compare_images(scene(), MUTATIONS[mutation](), PROFILES[profile])
    assert result.passed == (profile in ACCEPTS[mutation]), result.stats


def test_position_deviation_marks_lenient_pixels_yellow():
    result = compare_images(scene(), scene(edge_x=31), Threshold(channel=1, position_deviation=1))
    assert result.passed and result.stats["lenient_pixels"] == 48  # one column of the edge
    assert set(np.unique(result.mask)) == {0, 2}  # EXACT and LENIENT only


def test_failing_pixel_budget_and_window():
    img = scene()
    scattered, block = img.copy(), img.copy()
    scattered[4:44:10, 4:44:10, 2] ^= 0x40  # 16 isolated pixels
    block[20:24, 20:24, 2] ^= 0x40          # 16 pixels in one 4x4 block
    budget = Threshold(channel=1, max_failing_pixels=16)
    assert compare_images(img, scattered, budget).passed and compare_images(img, block, budget).passed
    windowed = Threshold(channel=1, max_failing_pixels=16, window=(8, 4))
    assert compare_images(img, scattered, windowed).passed
    result = compare_images(img, block, windowed)
    assert not result.passed and result.stats["max_failing_in_window"] == 16


def test_shape_mismatch_fails_every_profile():
    for profile in PROFILES.values():
        result = compare_images(scene(48), scene(40), profile)
        assert not result.passed and result.stats["shape_mismatch"]["actual"] == [40, 40, 4]


def test_array_ulp_mode():
    base = np.array([1.0, -0.0, 1e-45, np.nan, 3.0], np.float32)
    other = np.array([np.nextafter(np.float32(1), np.float32(2)), 0.0, 0.0, np.nan, 3.0], np.float32)
    assert not compare_arrays(base, other).passed
    assert compare_arrays(base, other, ulps=1).passed  # ±0 equal, denormal flushed, NaN == NaN
    two_ulps = base.copy()
    two_ulps[4] = np.nextafter(np.nextafter(two_ulps[4], np.float32(9)), np.float32(9))
    result = compare_arrays(base, two_ulps, ulps=1)
    assert not result.passed and result.stats["max_ulps"] == 2


# -- the pytest plugin -----------------------------------------------------------------
def test_plugin_missing_then_update_then_pass(pytester):
    make_project(pytester)
    result = run(pytester)
    result.assert_outcomes(failed=2)
    result.stdout.fnmatch_lines(["*REFRENDER_UPDATE_GOLDENS=missing python -m pytest test_demo.py::test_one*"])
    result = run(pytester, "--update-goldens=missing")
    result.assert_outcomes(passed=2)
    result.stdout.fnmatch_lines(["*goldens created (2)*", "*demo/one*", "*git diff tests/golden*"])
    assert (pytester.path / "tests/golden/demo/one.png").exists()
    run(pytester).assert_outcomes(passed=2)


def test_plugin_failure_and_rewrite(pytester):
    make_project(pytester)
    run(pytester, "--update-goldens=missing").assert_outcomes(passed=2)
    make_project(pytester, one=5)
    result = run(pytester)
    result.assert_outcomes(passed=1, failed=1)
    result.stdout.fnmatch_lines(["*demo/one differs*", "*results/golden/demo/one/*",
                                 "*REFRENDER_UPDATE_GOLDENS=failed*"])
    assert (pytester.path / "results/golden/demo/one/diff.png").exists()
    report = (pytester.path / "results/golden/report.html").read_text()
    assert "demo/one" in report and 'src="demo/one/diff.png"' in report
    result.stdout.fnmatch_lines(["*1 golden case(s) failed; the run*s summary, images side by side:*report.html"])
    result = run(pytester, "--update-goldens")  # no value: failed
    result.assert_outcomes(passed=2)
    result.stdout.fnmatch_lines(["*goldens rewritten (1)*", "*demo/one*"])


def test_plugin_update_refused_under_ci(pytester, monkeypatch):
    make_project(pytester)
    monkeypatch.setenv("CI", "true")
    result = run(pytester, "--update-goldens=missing")
    assert result.ret == pytest.ExitCode.USAGE_ERROR
    result.stderr.fnmatch_lines(["*refused*CI*"])
    monkeypatch.setenv(ENV_VAR, "all")
    assert run(pytester).ret == pytest.ExitCode.USAGE_ERROR


def test_plugin_unused_goldens(pytester):
    make_project(pytester)
    run(pytester, "--update-goldens=missing").assert_outcomes(passed=2)
    pytester.makepyfile(test_demo=TEST_MODULE.format(one=1).split("def test_two")[0])
    result = run(pytester)
    result.assert_outcomes(passed=1)
    assert result.ret == 0
    result.stdout.fnmatch_lines(["*warning: 1 golden(s)*not checked*", "*demo/two*"])
    assert "demo/two" not in run(pytester, "-k", "one").stdout.str()  # not a full run: no verdict
    strict = run(pytester, "--strict-goldens")
    assert strict.ret == pytest.ExitCode.TESTS_FAILED
    strict.stdout.fnmatch_lines(["*FAILED (--strict-goldens)*"])
    removed = run(pytester, "--update-goldens=all")
    removed.stdout.fnmatch_lines(["*goldens removed (unused) (1)*", "*demo/two*"])
    assert not (pytester.path / "tests/golden/demo/two.png").exists()
    assert run(pytester, "--strict-goldens").ret == 0



@pytest.mark.slow  # a pytest-xdist session of its own
def test_plugin_unused_goldens_under_xdist(pytester):
    """Under pytest -n (the README's command, and CI's) only the controller sees the whole
    run: it merges the cases the workers checked, so the check still runs and still holds."""
    make_project(pytester)
    run(pytester, "--update-goldens=missing").assert_outcomes(passed=2)

    def xdist(*args):
        return pytester.runpytest_subprocess("-p", "refrender.golden.pytest_plugin", "-p", "no:cacheprovider",
                                             "-p", "no:hypothesispytest", "-p", "no:benchmark", "-n", "2",
                                             "--strict-goldens", *args)

    both = xdist()                                  # two workers, one case each: nothing unused
    both.assert_outcomes(passed=2)
    assert both.ret == 0 and "not checked" not in both.stdout.str()
    pytester.makepyfile(test_demo=TEST_MODULE.format(one=1).split("def test_two")[0])
    one = xdist()
    assert one.ret == pytest.ExitCode.TESTS_FAILED
    one.stdout.fnmatch_lines(["*1 golden(s)*not checked*", "*demo/two*"])
    pytester.makepyfile(test_demo=TEST_MODULE.format(one=1))
    # a worker deselected a test: not a full run, no verdict (the workers' fragments say so)
    assert xdist("--deselect", "test_demo.py::test_two").ret == 0


# -- GPU-port expectations ---------------------------------------------------------------
EXPECTATIONS = """
default_profile = "edges"

[profiles.edges]
mode = "threshold"
channel = 1
position_deviation = 1
window = [16, 8]

[profiles.soft]
mode = "fuzzy"
threshold = 0.03

[[cases]]
match = "caustics/*"
profile = "soft"
reason = "filtered content"

[[cases]]
match = "demo/two"
profile = "exact"
"""


def test_expectations_resolve_profiles(tmp_path):
    from refrender.golden.expectations import Expectations

    path = tmp_path / "gl43-mesa.toml"
    path.write_text(EXPECTATIONS)
    exp = Expectations(path)
    assert exp.profile_for("caustics/frame-1") == Fuzzy(threshold=0.03)
    assert exp.profile_for("demo/two") == Exact()
    assert exp.profile_for("skybox/x") == Threshold(channel=1, position_deviation=1, window=(16, 8))
    path.write_text('[profiles.bad]\nmode = "threshold"\nchanel = 1\n')
    with pytest.raises(UserError, match="unknown keyword 'chanel'"):
        Expectations(path)
    path.write_text('[[cases]]\nmatch = "*"\nprofile = "nope"\n')
    with pytest.raises(UserError, match="'nope' is not a profile"):
        Expectations(path)


def test_plugin_gpu_port_run_uses_expectations(pytester):
    make_project(pytester)
    run(pytester, "--update-goldens=missing").assert_outcomes(passed=2)
    make_project(pytester, one=2)  # demo/one off by 1 LSB everywhere: a "GPU port's" output
    pytester.makefile(".toml", expect=EXPECTATIONS)
    result = run(pytester, "--golden-expectations=expect.toml")
    result.assert_outcomes(passed=2)
    result.stdout.fnmatch_lines(["*tolerance profile (1)*", "*demo/one*"])
    run(pytester).assert_outcomes(passed=1, failed=1)  # the CPU run stays exact
    refused = run(pytester, "--golden-expectations=expect.toml", "--update-goldens=failed")
    assert refused.ret == pytest.ExitCode.USAGE_ERROR


# -- the package's shape -------------------------------------------------------------------
def _golden_imports() -> dict:
    """module -> the refrender.golden modules it imports anywhere (top level or in a function)."""
    import ast
    from pathlib import Path

    import refrender.golden

    folder = Path(refrender.golden.__file__).parent
    graph = {}
    for path in sorted(folder.glob("*.py")):
        name = "refrender.golden" if path.stem == "__init__" else f"refrender.golden.{path.stem}"
        targets = set()
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("refrender.golden"):
                targets.add(node.module)
            elif isinstance(node, ast.Import):
                targets |= {a.name for a in node.names if a.name.startswith("refrender.golden")}
        graph[name] = targets - {name}
    return graph


def test_golden_modules_import_no_cycle():
    graph = _golden_imports()
    assert graph["refrender.golden.compare"] and graph["refrender.golden.fuzzy"]  # the walk sees imports

    def cycle_from(start, node, path):
        for nxt in sorted(graph.get(node, ())):
            if nxt == start:
                return path + [nxt]
            if nxt not in path:
                found = cycle_from(start, nxt, path + [nxt])
                if found:
                    return found
        return None

    cycles = [c for c in (cycle_from(m, m, [m]) for m in graph) if c]
    assert not cycles, " -> ".join(cycles[0])


def test_integer_array_bound():
    # DEPTH24 values: k for k / (2^24 - 1); a port off by up to 2 units.
    top = 2 ** 24 - 1
    golden = np.array([[0, 100], [top, 7]], np.uint32)
    port = np.array([[2, 99], [top - 2, 7]], np.uint32)
    assert not compare_arrays(golden, port).passed
    loose = compare_arrays(golden, port, int_max_abs=1)
    assert not loose.passed and loose.stats["max_int_diff"] == 2 and loose.stats["failing_values"] == 2
    assert compare_arrays(golden, port, int_max_abs=2).passed
    assert not compare_arrays(golden, port, ulps=5).passed  # a float bound says nothing of integers
    # The distance is exact at the ends of the type, where a plain subtraction wraps:
    # 0 and 2^32 - 1 are 4294967295 apart (not 1), -128 and 127 are 255 apart.
    wide = compare_arrays(np.array([0], np.uint32), np.array([2 ** 32 - 1], np.uint32), int_max_abs=1)
    assert not wide.passed and wide.stats["max_int_diff"] == 2 ** 32 - 1
    small = compare_arrays(np.array([-128], np.int8), np.array([127], np.int8), int_max_abs=254)
    assert not small.passed and small.stats["max_int_diff"] == 255
    assert compare_arrays(np.array([-128], np.int8), np.array([127], np.int8), int_max_abs=255).passed
    one_ulp = np.nextafter(np.float32(1), np.float32(2))
    assert not compare_arrays(np.array([1.0], np.float32), np.array([one_ulp]), int_max_abs=5).passed


def test_depth24_port_within_the_integer_bound(tmp_path):
    from refrender.golden.expectations import Expectations

    depth = np.array([[1000, 2000], [3000, 2 ** 24 - 1]], np.uint32)
    store(tmp_path, "missing").check("bufs/depth24", arrays={"depth": depth}, nodeid=NODE)
    (tmp_path / "port.toml").write_text('default_profile = "port"\n[profiles.port]\nmode = "threshold"\n'
                                        "array_int_max_abs = 2\n")
    profile = Expectations(tmp_path / "port.toml").profile_for("bufs/depth24")
    near, far = depth.copy(), depth.copy()
    near[0, 0] += 2
    far[0, 0] += 3
    assert store(tmp_path).check("bufs/depth24", arrays={"depth": near}, compare=profile,
                                 nodeid=NODE) == "passed-within-tolerance"
    with pytest.raises(GoldenFailure, match=r"1 values exceed the profile's bound \(worst \|Δ\| 3\)"):
        store(tmp_path).check("bufs/depth24", arrays={"depth": far}, compare=profile, nodeid=NODE)
