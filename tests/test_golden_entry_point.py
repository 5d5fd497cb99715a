"""The pytest11 entry point is opt-in: installed with refrender it loads into every
pytest run of the environment, so it must cost nothing and enable the golden
plugin only where a project asks (the ini key refrender_golden, or -p)."""

import subprocess
import sys
from importlib import metadata

import pytest

from golden_helpers import QUIET, TEST_MODULE, no_update_env  # noqa: F401 (fixture)

pytest_plugins = ["pytester"]


def test_the_entry_point_is_installed():
    points = {e.name: e.value for e in metadata.entry_points(group="pytest11")}
    assert points.get("refrender_golden") == "refrender_pytest", \
        "the pytest11 entry point is missing: reinstall refrender (pip install -e .)"


def test_the_entry_point_imports_nothing_heavy():
    code = ("import sys, refrender_pytest; "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in ('refrender', 'numpy', 'numba', 'PIL')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def project(pytester, ini):
    pytester.makefile(".ini", pytest=ini) if ini.startswith("[pytest]") else pytester.makepyprojecttoml(ini)
    pytester.makepyfile(test_demo=TEST_MODULE.format(one=1))


def test_not_enabled_without_asking(pytester):
    project(pytester, "[pytest]\n")
    result = pytester.runpytest(*QUIET)
    result.assert_outcomes(errors=2)
    result.stdout.fnmatch_lines(["*fixture 'golden' not found*"])
    assert pytester.runpytest(*QUIET, "--update-goldens=missing").ret == pytest.ExitCode.USAGE_ERROR


@pytest.mark.parametrize("ini", ["[pytest]\nrefrender_golden = true\ngolden_dir = goldens\n",
                                 "[tool.pytest.ini_options]\nrefrender_golden = true\ngolden_dir = 'goldens'\n"])
def test_enabled_by_the_ini_key(pytester, ini):
    project(pytester, ini)
    pytester.runpytest(*QUIET, "--update-goldens=missing").assert_outcomes(passed=2)
    assert (pytester.path / "goldens/demo/one.png").exists()  # the plugin's own ini keys work too
    pytester.runpytest(*QUIET).assert_outcomes(passed=2)


def test_enabled_by_dash_p(pytester):
    project(pytester, "[pytest]\n")
    pytester.runpytest(*QUIET, "-p", "refrender.golden.pytest_plugin",
                       "--update-goldens=missing").assert_outcomes(passed=2)
