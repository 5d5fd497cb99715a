"""The WebGL2 port (refrender/port/webgl, `refrender port run --backend webgl`) in headless
Chromium, on ANGLE's two software GLs: gl-egl (ANGLE on Mesa llvmpipe's OpenGL ES) is the
control and must be exact on every stage; SwiftShader must write a valid run that says so.

The depth read-back's conversion is checked without a browser for every one of the 2^24
DEPTH24 values, against k / (2^24 - 1) correctly rounded to float32 built with integer
arithmetic (not with the code under test), and against llvmpipe's own conversion
(gallivm's float(k) * float32(1 / (2^24 - 1)), which is not correctly rounded: the reason
a plain round(d * (2^24 - 1)) reads one unit high there, docs/porting.md).

Needs Chromium and Playwright (tests/browser.py: skipped without them, failed with
REFRENDER_REQUIRE_BROWSER=1). Run folders are made once per session."""

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from refrender.port import layout
from refrender.port.webgl.driver import DEPTH24_MAX, depth24_from_float
from tests.browser import CANDIDATES, REQUIRE, find_browser
from tests.port.conftest import VIEW, cli
from tests.port.test_wrong_ports import FOG_10, RENORMALISED

pytestmark = pytest.mark.slow  # Chromium runs of the WebGL2 port on SwiftShader and ANGLE, judged

# animated/fish and animated/snow too: with fishCount and snowCount 0 (the default) they are final/all
FOG_STAGES = ["final/fog", "final/all", "animated/seaweed", "animated/bubbles", "animated/rays", "animated/fish", "animated/snow",
              "frame"]
SECOND_VIEW = ["--frame", "40", "--yaw", "60", "--pitch", "-5"]


# --------------------------------------------------------------------- depth, no browser

def correctly_rounded(k):
    """float32 nearest to k / (2^24 - 1), exactly: m = round(k 2^s / D) with integers, where s
    puts m in [2^23, 2^24) (no ties: D is odd and k < D, or k = 0, D)."""
    k = np.asarray(k, np.int64)
    d = np.int64(DEPTH24_MAX)
    out = np.zeros(k.shape, np.float32)
    nz = (k > 0) & (k < d)
    kk = k[nz]
    s = 47 - np.frexp(kk.astype(np.float64))[1].astype(np.int64)     # k 2^s in [2^47 / 2, 2^47)
    s = np.where(kk << s < (np.int64(1) << 23) * d, s + 1, s)
    s = np.where(kk << s >= (np.int64(1) << 24) * d, s - 1, s)
    m = (2 * (kk << s) + d) // (2 * d)
    assert np.all(((kk << s) * 2) % (2 * d) != d)                      # no tie anywhere
    out[nz] = np.ldexp(m.astype(np.float64), -s.astype(np.int32)).astype(np.float32)
    out[k == d] = np.float32(1.0)
    return out


def llvmpipe_conversion(k):
    """gallivm's lp_build_unsigned_norm_to_float for a 24-bit unorm: float(k) * float32(1/(2^24-1))."""
    return np.asarray(k, np.int64).astype(np.float32) * np.float32(1.0 / DEPTH24_MAX)


CHUNK = 1 << 22


def test_correctly_rounded_reference_is_right():
    # a few values checked against float64 division rounded once (exact for these: far from a tie)
    k = np.array([1, 2, 3, 1000, 12345, 2 ** 23, 2 ** 23 + 1, 16233188, 16773019, DEPTH24_MAX - 1, DEPTH24_MAX])
    assert np.array_equal(correctly_rounded(k), (k / DEPTH24_MAX).astype(np.float32))


def test_depth_conversion_exact_for_every_depth24_value():
    """round(d * (2^24 - 1)) in float64 gives k back for d = k / (2^24 - 1) correctly rounded, all k."""
    for start in range(0, DEPTH24_MAX + 1, CHUNK):
        k = np.arange(start, min(start + CHUNK, DEPTH24_MAX + 1), dtype=np.int64)
        got, notes = depth24_from_float(correctly_rounded(k))
        assert np.array_equal(got, k.astype(np.uint32)), start
        assert notes["rounded"] == len(k)


def test_depth_calibration_inverts_llvmpipe_conversion_for_every_value():
    """llvmpipe's conversion is not k / (2^24 - 1) rounded: plain rounding reads k + 1 for 6291455
    of the values (all above 6291456: the scene's depths are above 2^23.9). It is one to one
    except that 2^24 - 2 and 2^24 - 1 both give 1.0: the calibrated look-up (texelFetch of
    known k) gives every other k, and that one value, ambiguous, is rounded (to 2^24 - 1)."""
    high = 0
    ambiguous = 0
    for start in range(0, DEPTH24_MAX + 1, CHUNK):
        k = np.arange(start, min(start + CHUNK, DEPTH24_MAX + 1), dtype=np.int64)
        values = llvmpipe_conversion(k)
        plain, _ = depth24_from_float(values)
        high += int(np.count_nonzero(plain.astype(np.int64) == k + 1))
        assert np.all((plain.astype(np.int64) - k >= 0) & (plain.astype(np.int64) - k <= 1))
        # calibrate with a window that reaches past the chunk's ends, as port.js does (k0 - 2 ... k0 + 2)
        window = np.arange(max(start - 2, 0), min(start + CHUNK + 2, DEPTH24_MAX + 1), dtype=np.int64)
        got, notes = depth24_from_float(values, window.astype(np.uint32), llvmpipe_conversion(window))
        wrong = np.flatnonzero(got != k.astype(np.uint32))
        assert np.array_equal(k[wrong], [DEPTH24_MAX - 1] * len(wrong)), start
        assert got[wrong].tolist() == [DEPTH24_MAX] * len(wrong)
        ambiguous += notes["ambiguous"]
        assert notes["calibrated"] + notes["rounded"] == len(k)
    assert high == 6291455 and ambiguous == 2


def test_depth_calibration_falls_back_and_flags_ambiguity():
    values = correctly_rounded(np.array([100, 200, 300]))
    cal_k = np.array([100, 101, 200], np.uint32)
    cal_v = np.array([values[0], values[0], values[1]], np.float32)    # two k give one value
    got, notes = depth24_from_float(values, cal_k, cal_v)
    assert got.tolist() == [100, 200, 300]
    assert notes == {"calibrated": 1, "rounded": 2, "ambiguous": 1}


# --------------------------------------------------------------------- port.js without a browser

def test_port_js_reads_npz_as_numpy_writes_it_and_names_every_stage(tmp_path):
    """port.js's zip + NPY reader on an npz numpy writes (deflated and stored members), and its
    stage list against the layout's (node runs the module; skipped without node)."""
    import subprocess
    import zipfile
    from pathlib import Path

    node = shutil.which("node")
    if node is None:
        pytest.skip("no node to run port.js outside a browser")
    arrays = {"f": np.arange(24, dtype="<f4").reshape(2, 3, 4) / 7, "u": np.array([0, 1, 2 ** 32 - 1], "<u4"),
              "b": np.arange(5, dtype="|u1"), "empty": np.zeros((0, 4), "<f4")}
    np.savez_compressed(tmp_path / "deflated.npz", **arrays)
    np.savez(tmp_path / "stored.npz", **arrays)            # members stored, not deflated
    with zipfile.ZipFile(tmp_path / "stored.npz") as zf:
        assert {i.compress_type for i in zf.infolist()} == {zipfile.ZIP_STORED}
    module = Path(__file__).resolve().parents[2] / "refrender" / "port" / "webgl" / "port.js"
    script = f"""
      import {{ readNpz, stageNames }} from {json.dumps(module.as_uri())};
      import {{ readFileSync }} from "node:fs";
      const out = {{ stages: stageNames() }};
      for (const name of ["deflated", "stored"]) {{
        const got = await readNpz(readFileSync({json.dumps(str(tmp_path))} + "/" + name + ".npz"));
        out[name] = Object.fromEntries(Object.entries(got).map(([k, a]) => [k, {{ dtype: a.dtype, shape: a.shape,
                                                                              data: Array.from(a.data) }}]));
      }}
      console.log(JSON.stringify(out));
    """
    done = subprocess.run([node, "--input-type=module", "-e", script], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    got = json.loads(done.stdout)
    assert got["stages"] == [s.name for s in layout.stages()]
    for name in ("deflated", "stored"):
        assert sorted(got[name]) == sorted(arrays)
        for key, a in arrays.items():
            entry = got[name][key]
            assert entry["dtype"] == a.dtype.str and entry["shape"] == list(a.shape)
            assert np.array_equal(np.array(entry["data"], a.dtype), a.ravel()), (name, key)


# --------------------------------------------------------------------- runs in Chromium

@pytest.fixture(scope="session")
def chromium():
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        reason = "the playwright package is not installed (pip install playwright)"
        pytest.fail(f"REFRENDER_REQUIRE_BROWSER=1 but {reason}", pytrace=False) if REQUIRE else pytest.skip(reason)
    path = find_browser()
    if path is None:
        reason = f"no Chromium at $REFRENDER_BROWSER or {' or '.join(CANDIDATES)} (apt-get install chromium-headless-shell)"
        pytest.fail(f"REFRENDER_REQUIRE_BROWSER=1 but {reason}", pytrace=False) if REQUIRE else pytest.skip(reason)
    return path


@pytest.fixture(scope="session")
def webgl_runs(chromium, tmp_path_factory):
    """(angle, size, view, shaders) -> run folder of `refrender port run --backend webgl`, made once."""
    from refrender.cli import main

    made = {}

    def get(angle, size=48, view=tuple(VIEW), shaders=None, config=None):
        key = (angle, size, view, shaders, config)
        if key not in made:
            folder = tmp_path_factory.mktemp("webgl") / f"{angle}-{size}"
            argv = ["port", "run", "-q", "--backend", "webgl", "--angle", angle, "--browser", chromium,
                    "-o", str(folder), "--size", str(size), *view]
            if shaders:
                argv += ["--shaders", str(shaders)]
            if config:
                argv += ["--config", str(config)]
            assert main(argv) == 0
            made[key] = folder
        return made[key]
    return get


def compare(capsys, folder, profile, tmp_path):
    """(exit status, failing stages) of `refrender compare FOLDER --profile PROFILE`."""
    report = tmp_path / f"{profile}.html"
    rc, _, err = cli(capsys, "compare", folder, "--profile", profile, "--report", report, "-q")
    assert rc in (0, 1), err
    return rc, json.loads(report.with_suffix(".json").read_text())["failing_stages"]


def test_gl_egl_control_is_exact(capsys, webgl_runs, tmp_path):
    """ANGLE on llvmpipe runs llvmpipe's rasterizer and sampler under the ES 3.00 shaders: every
    stage, depth included, is the same bytes as refrender's."""
    run = webgl_runs("gl-egl")
    meta = json.loads((run / "run.json").read_text())
    assert "llvmpipe" in meta["gl"]["GL_RENDERER"]
    assert meta["provenance"]["webgl"]["depth_read_back"]["texels"]["rounded"] == 0
    assert meta["provenance"]["webgl"]["refused_requests"] == []     # the page asked for nothing else
    assert compare(capsys, run, "exact", tmp_path) == (0, [])


def test_gl_egl_control_is_exact_at_80_px_from_another_camera(capsys, webgl_runs, tmp_path):
    run = webgl_runs("gl-egl", 80, tuple(SECOND_VIEW))
    assert compare(capsys, run, "exact", tmp_path) == (0, [])


def test_swiftshader_run_is_a_valid_layout(webgl_runs):
    run = webgl_runs("swiftshader")
    meta = json.loads((run / "run.json").read_text())
    assert "SwiftShader" in meta["gl"]["GL_RENDERER"]
    assert meta["gl"]["GL_SUBPIXEL_BITS"] == 4
    assert meta["gl"]["GL_VERSION"].startswith("WebGL 2.0")
    assert meta["port"] == "refrender WebGL2 port"
    assert "--backend webgl --angle swiftshader" in meta["command"]
    read = layout.read_run(run)          # every stage present, with its size, mode and dtype
    assert sorted(read.arrays) == sorted(s.name for s in layout.stages())


def test_swiftshader_run_is_deterministic(webgl_runs, chromium):
    """The same stages again, in another browser: the same bytes."""
    from refrender.port.webgl.driver import webgl_stages
    from refrender.scene.config import load_config

    first = layout.read_run(webgl_runs("swiftshader"))
    select = [layout.STAGES[n] for n in ("gbuffer/negy/depth", "gbuffer/posz/position", "frame")]
    again, _, _ = webgl_stages(load_config().replace(winSize=48), 48, 10, 0.0, -15.0, select, "swiftshader",
                               chromium)
    for stage in select:
        assert np.array_equal(again[stage.name], first.arrays[stage.name]), stage.name


SWIFTSHADER_CASES = [(48, tuple(VIEW)), (48, tuple(SECOND_VIEW)), (80, tuple(VIEW)), (80, tuple(SECOND_VIEW)),
                     (256, tuple(VIEW)), (256, tuple(SECOND_VIEW))]


@pytest.mark.parametrize("size, view", SWIFTSHADER_CASES, ids=lambda v: str(v) if isinstance(v, int) else
                         "frame" + v[1])
def test_swiftshader_passes_gpu(capsys, webgl_runs, tmp_path, size, view):
    """A correct port on a conformant GL that is not Mesa (SwiftShader: 4 sub-pixel bits, plane
    equations from snapped vertices, float LINEAR weights, float blending, no DEPTH24) passes
    the gpu profile at every size, and is far from identical to refrender (so the test means
    something): its G-buffer colour faces differ from refrender's in a fifth of the texels or more."""
    run = webgl_runs("swiftshader", size, view)
    rc, failing = compare(capsys, run, "gpu", tmp_path)
    summary = json.loads((tmp_path / "gpu.json").read_text())
    assert (rc, failing) == (0, []), failing
    colour = [s for s in summary["stages"] if s["name"].endswith("/color") and s["name"] != "gbuffer/posy/color"]
    assert max(s["identical_share"] for s in colour) < 0.8


def test_swiftshader_passes_gpu_with_stacked_strands_of_the_extended_config(capsys, webgl_runs, tmp_path):
    """examples/extended.cfg at 48 px in the tests' view: its seaweed strands stack, and the
    blended alpha a_s^2 + a_d (1 - a_s) is least inside each layer's alpha range, where the
    stand-in renders do not reach (docs/porting.md, "Blended layers"). It failed gpu at 12
    values of animated/seaweed and frame before the blended-layers interval; now at none."""
    from refrender.scene.golden_cases import EXTENDED_CONFIG

    root = Path(__file__).resolve().parents[2]
    run = webgl_runs("swiftshader", config=root / EXTENDED_CONFIG)
    rc, failing = compare(capsys, run, "gpu", tmp_path)
    summary = json.loads((tmp_path / "gpu.json").read_text())
    assert (rc, failing) == (0, []), failing
    assert all(s["failed"] == 0 for s in summary["stages"] if s["name"] in ("animated/seaweed", "frame"))


def edited_es_shaders(capsys, tmp_path_factory, file, edit):
    """A copy of the shipped GLSL ES 3.00 files (`port shaders --backend webgl`) with one
    (right, wrong) replacement made in `file`, where `right` occurs exactly once."""
    shaders = tmp_path_factory.mktemp("es") / "shaders"
    assert cli(capsys, "port", "shaders", "--backend", "webgl", "-o", shaders)[0] == 0
    text = (shaders / file).read_text()
    right, bad = edit
    assert text.count(right) == 1
    (shaders / file).write_text(text.replace(right, bad))
    return shaders


def test_wrong_webgl_port_fails_exact_and_gpu(capsys, webgl_runs, tmp_path_factory, tmp_path):
    """The fog 10% too strong, edited in the ES 3.00 fog.glsl (--shaders), fails both profiles
    on the eight stages with fog (and only those) on the control GL."""
    shaders = edited_es_shaders(capsys, tmp_path_factory, "fog.glsl", FOG_10)
    run = webgl_runs("gl-egl", shaders=shaders)
    assert "with the GLSL ES files of" in json.loads((run / "run.json").read_text())["port"]
    for profile in ("exact", "gpu"):
        rc, failing = compare(capsys, run, profile, tmp_path)
        assert rc == 1 and sorted(failing) == sorted(FOG_STAGES), (profile, failing)
    # and on SwiftShader, whose envelope is the loosest (4 bits): the same stages fail gpu
    rc, failing = compare(capsys, webgl_runs("swiftshader", shaders=shaders), "gpu", tmp_path)
    assert rc == 1 and sorted(failing) == sorted(FOG_STAGES), failing


def test_wrong_webgl_normals_fail_gpu_on_swiftshader(capsys, webgl_runs, tmp_path_factory, tmp_path):
    """The G-buffer normal renormalised in the ES 3.00 gbuffer.glsl: on SwiftShader, judged with
    its own 4 sub-pixel bits, gpu fails G-buffer normal stages and nothing else (the final pass
    renormalises the decoded normal, so the window stages move by 2 LSB at most)."""
    shaders = edited_es_shaders(capsys, tmp_path_factory, "gbuffer.glsl", RENORMALISED)
    rc, failing = compare(capsys, webgl_runs("swiftshader", shaders=shaders), "gpu", tmp_path)
    assert rc == 1 and failing and all(f.startswith("gbuffer/") and f.endswith("/normal") for f in failing), failing


def test_errors_are_one_line(capsys, chromium, tmp_path):
    rc, _, err = cli(capsys, "port", "run", "-o", tmp_path / "x", "--backend", "webgl", "--browser",
                     tmp_path / "no-chromium")
    assert rc == 2 and err.count("\n") == 1 and "not an executable Chromium" in err
    rc, _, err = cli(capsys, "port", "run", "-o", tmp_path / "x", "--angle", "gl-egl")
    assert rc == 2 and "--backend webgl" in err
    broken = tmp_path / "es"
    assert cli(capsys, "port", "shaders", "--backend", "webgl", "-o", broken)[0] == 0
    text = (broken / "fog.glsl").read_text()
    (broken / "fog.glsl").write_text(text.replace("return mix(", "return mux("))
    rc, _, err = cli(capsys, "port", "run", "-q", "-o", tmp_path / "y", "--backend", "webgl", "--browser",
                     chromium, "--size", "8", "--shaders", broken)
    assert rc == 2 and err.count("\n") == 1, err
    assert f"{broken / 'fog.glsl'}:3: error:" in err and "mux" in err
    assert not (tmp_path / "y").exists()
    (broken / "fog.glsl").unlink()
    rc, _, err = cli(capsys, "port", "run", "-q", "-o", tmp_path / "y", "--backend", "webgl", "--shaders", broken)
    assert rc == 2 and "fog.glsl: no such GLSL ES file" in err
    shutil.rmtree(broken)
