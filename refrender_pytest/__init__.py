"""refrender's ``pytest11`` entry point: it enables refrender.golden's pytest plugin
only in the projects that ask for it.

Installed with refrender, this module is loaded into every pytest run of the
environment, so it imports nothing (importing refrender costs a numba import) and
only adds one ini key. A project opts in with

    [pytest]                         # or pyproject.toml's [tool.pytest.ini_options]
    refrender_golden = true

or for one run with ``-p refrender.golden.pytest_plugin`` (which also works where
plugin autoloading is off, PYTEST_DISABLE_PLUGIN_AUTOLOAD=1). The plugin is loaded
before the command line is parsed, so its options (--update-goldens ...) and ini
keys (golden_dir, golden_results_dir) are known to that run.
"""

PLUGIN = "refrender.golden.pytest_plugin"
INI_KEY = "refrender_golden"


def pytest_addoption(parser):
    parser.addini(INI_KEY, "load refrender.golden's pytest plugin: the golden fixture, --update-goldens "
                           "(docs/golden.md)", type="bool", default=False)


def pytest_load_initial_conftests(early_config, parser, args):
    if early_config.getini(INI_KEY):
        early_config.pluginmanager.import_plugin(PLUGIN)
