"""Failure artifacts under results/golden/<suite>/<case_id>/ (GOLDEN.md §4.6).

- actual.png, expected.png: the decoded pixels, canonical PNGs;
- diff.png: |expected - actual| of R, G, B amplified x16 and clipped (Blender's
  factor), as an RGB image; diff_alpha.png: the same for alpha, grey, when the
  images have an alpha channel;
- mask.png (dEQP's error mask, extended): green = exact, dark green = within the
  threshold, yellow = passed only through position deviation or the fuzzy
  neighbourhood search, red = failed;
- actual.<name>.npy for every array the test gave (exact, loadable with np.load);
- stats.json: the comparison's numbers, the params and provenance of the golden
  and of this run, and the file list. `python -m refrender.golden accept` reads it.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np

from refrender.golden.encoding import write_npy, write_png
from refrender.golden.mask import mask_image

DIFF_GAIN = 16


def diff_image(expected: np.ndarray, actual: np.ndarray, channels: slice) -> np.ndarray:
    delta = np.abs(expected[..., channels].astype(np.int32) - actual[..., channels].astype(np.int32))
    return np.clip(delta * DIFF_GAIN, 0, 255).astype(np.uint8)


def case_results_dir(results_dir, case: str) -> Path:
    suite, case_id = case.split("/")
    return Path(results_dir) / suite / case_id


def clear_case_results(results_dir, case: str) -> None:
    """Remove a case's old artifacts (after it passes, or before new ones are written)."""
    path = case_results_dir(results_dir, case)
    if path.is_dir():
        shutil.rmtree(path)


def write_artifacts(results_dir, case: str, *, expected_image, actual_image, comparison,
                    actual_arrays: dict, stats: dict) -> Path:
    """Write every artifact of one failed (or missing) case; returns its folder."""
    clear_case_results(results_dir, case)
    out = case_results_dir(results_dir, case)
    out.mkdir(parents=True)
    files = []

    def png(name, pixels):
        write_png(out / name, pixels)
        files.append(name)

    if actual_image is not None:
        png("actual.png", actual_image)
    if expected_image is not None:
        png("expected.png", expected_image)
    if comparison is not None and comparison.mask is not None:
        png("diff.png", diff_image(expected_image, actual_image, slice(0, 3)))
        if actual_image.shape[2] == 4:
            alpha = diff_image(expected_image, actual_image, slice(3, 4))
            png("diff_alpha.png", np.repeat(alpha, 3, axis=2))
        png("mask.png", mask_image(comparison.mask))
    for name in sorted(actual_arrays):
        write_npy(out / f"actual.{name}.npy", actual_arrays[name])
        files.append(f"actual.{name}.npy")
    files.append("stats.json")
    stats["files"] = files  # the caller's message lists them too
    (out / "stats.json").write_text(json.dumps(stats, indent=1, sort_keys=True) + "\n", encoding="utf-8")
    return out
