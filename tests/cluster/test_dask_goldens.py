"""The scene's golden suite with its cases rendered on Dask workers (--golden-dask): the
workers' bytes are the goldens' (made by serial runs), and the suite run through the
executor passes on the goldens and fails on a golden that differs."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from cluster.cluster_helpers import needs_dask

from refrender.distributed.executor import open_executor
from refrender.distributed.goldens import render_goldens
from refrender.golden import GoldenStore
from refrender.golden.encoding import array_sha256, read_png
from refrender.scene.config import load_config
from refrender.scene.golden_cases import case_params, extended_cases, suite_cases

pytestmark = pytest.mark.slow  # local Dask clusters

distributed = needs_dask()

ROOT = Path(__file__).resolve().parents[2]
GOLDENS = ROOT / "tests" / "golden"
SIZE = 48


def test_cases_rendered_on_workers_hash_to_the_manifest(address):
    manifest = json.loads((GOLDENS / "manifest.json").read_text(encoding="utf-8"))["cases"]
    cases = suite_cases(SIZE)
    with open_executor(address) as executor:
        outputs = render_goldens(executor, load_config().replace(winSize=SIZE), cases)
    assert list(outputs) == [c.id for c in cases]  # in order
    for case in cases:
        entry, out = manifest[case.id], outputs[case.id]
        if out["image"] is not None:
            assert array_sha256(out["image"]) == entry["image"]["sha256"], case.id
        assert {k: array_sha256(a) for k, a in out["arrays"].items()} == \
               {k: r["sha256"] for k, r in entry.get("arrays", {}).items()}, case.id


def test_golden_suite_through_the_executor_passes_and_fails(address, tmp_path):
    goldens, results = tmp_path / "golden", tmp_path / "results"
    shutil.copytree(GOLDENS, goldens)
    cfg = load_config().replace(winSize=SIZE)
    wrong = next(c for c in suite_cases(SIZE) if c.suite == "frame")
    store = GoldenStore(goldens, tmp_path / "unused", root=tmp_path)
    flipped = np.ascontiguousarray(read_png(store.paths(wrong.id)[0])[::-1])
    store.write_golden(wrong.id, flipped, {}, case_params(cfg, wrong))  # a golden that differs
    env = {k: v for k, v in os.environ.items() if k not in ("REFRENDER_UPDATE_GOLDENS", "REFRENDER_GOLDEN_DASK")}
    run = subprocess.run([sys.executable, "-m", "pytest", "tests/scene/test_scene_golden.py", "-k", "golden_case",
                          "--golden-dask", address, "-q", "-p", "no:cacheprovider",
                          "-o", f"golden_dir={goldens}", "-o", f"golden_results_dir={results}"],
                         cwd=ROOT, env=env, capture_output=True, text=True, timeout=600)
    assert run.returncode == 1, run.stdout + run.stderr
    cases = len(suite_cases(SIZE)) + len(extended_cases(SIZE))   # the extended ones render in pytest
    assert f"1 failed, {cases - 1} passed" in run.stdout, run.stdout
    summary = json.loads((results / "summary.json").read_text(encoding="utf-8"))
    failed = [r["case"] for r in summary["cases"] if r["outcome"] == "failed"]
    assert failed == [wrong.id], summary
