"""`refrender compare DIR DIR ... --dask`: many runs judged as cases on the workers, each
verdict the same as `refrender compare DIR` alone gives (the serial path)."""

import shutil

import pytest

from cluster.cluster_helpers import needs_dask

from refrender.cli import main

pytestmark = pytest.mark.slow  # local Dask clusters

distributed = needs_dask()

SPEC = """\
stages = ["frame", "final/*", "gbuffer/posx/*"]
sizes = [16]
frames = [0, 12, 24]

[configs.default]
"""


def test_compare_runs_as_cases_on_dask_with_the_serial_verdicts(tmp_path, address, capsys):
    (tmp_path / "sweep.toml").write_text(SPEC)
    assert main(["sweep", "-q", str(tmp_path / "sweep.toml"), "-o", str(tmp_path / "refs")]) == 0
    runs = sorted(p for p in (tmp_path / "refs").iterdir() if p.is_dir())
    port = tmp_path / "port"
    for run in runs:  # a "port" that gets frame 12's animated objects wrong
        shutil.copytree(run, port / run.name)
    shutil.copy(runs[0] / "frame.png", port / runs[1].name / "frame.png")
    folders = [str(port / run.name) for run in runs]
    capsys.readouterr()
    assert main(["compare", "-q", *folders, "--dask", address]) == 1
    lines = capsys.readouterr().out.splitlines()
    assert lines == [f"FAIL  {folders[1]}: 1 of 11 stages outside: frame",
                     "FAIL: 2 of 3 runs within profile 'exact'"]
    for folder in folders:
        assert main(["compare", "-q", folder]) == (1 if folder == folders[1] else 0)
