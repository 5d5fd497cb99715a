"""Failure artifacts under results/golden/<suite>/<case_id>/.

- actual.png, expected.png: the decoded pixels, canonical PNGs;
- diff.png: |expected - actual| of R, G, B amplified x16 and clipped (Blender's
  factor), as an RGB image; diff_alpha.png: the same for alpha, grey, when the
  images have an alpha channel;
- mask.png (dEQP's error mask, extended; mask.py): green = exact, dark green =
  within the threshold, yellow = passed only through position deviation or the
  fuzzy neighbourhood search, red = failed;
- crop.expected.png, crop.actual.png, crop.mask.png: the CROP x CROP pixels around
  the first difference (clamped to the image), which the pages show magnified: in
  an 800 px image one changed pixel is invisible at any size a page can show whole;
- actual.<name>.npy for every array the test gave (exact, loadable with np.load);
- stats.json: the comparison's numbers, the params and provenance of the golden
  and of this run, the run's profile, and the file list. `python -m
  refrender.golden accept` reads it.

The review of changed goldens (review.py) writes the same files under
results/golden/review/<suite>/<case_id>/, the old golden as "expected" and the new
one as "actual".
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np

from refrender.golden.encoding import write_npy, write_png
from refrender.golden.mask import mask_image

DIFF_GAIN = 16
CROP = 16
REVIEW_DIR = "review"  # a reserved suite name (store.validate_case)


def diff_image(expected: np.ndarray, actual: np.ndarray, channels: slice) -> np.ndarray:
    delta = np.abs(expected[..., channels].astype(np.int32) - actual[..., channels].astype(np.int32))
    return np.clip(delta * DIFF_GAIN, 0, 255).astype(np.uint8)


def crop_window(shape, x: int, row: int, size: int = CROP) -> dict:
    """The size x size window around (x, row), moved inside an image of ``shape``."""
    height, width = min(size, shape[0]), min(size, shape[1])
    left = min(max(x - size // 2, 0), shape[1] - width)
    top = min(max(row - size // 2, 0), shape[0] - height)
    return {"x": left, "row_from_top": top, "width": width, "height": height}


def case_results_dir(results_dir, case: str) -> Path:
    suite, case_id = case.split("/")
    return Path(results_dir) / suite / case_id


def artifact_cases(results_dir) -> list[str]:
    """The cases that have failure artifacts in results_dir (not the review's)."""
    return sorted(f"{p.parent.parent.name}/{p.parent.name}" for p in Path(results_dir).glob("*/*/stats.json")
                  if p.parent.parent.name != REVIEW_DIR)


def clear_case_results(results_dir, case: str) -> None:
    """Remove a case's old artifacts (after it passes, or before new ones are written)."""
    path = case_results_dir(results_dir, case)
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
    elif path.exists() or path.is_symlink():  # a file (or link) where the folder goes: not ours to keep
        path.unlink()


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
        mask = mask_image(comparison.mask)
        png("mask.png", mask)
        first = comparison.stats.get("first_difference")
        if first:
            window = crop_window(mask.shape, first["x"], first["row_from_top"])
            rows = slice(window["row_from_top"], window["row_from_top"] + window["height"])
            cols = slice(window["x"], window["x"] + window["width"])
            for name, pixels in (("expected", expected_image), ("actual", actual_image), ("mask", mask)):
                png(f"crop.{name}.png", pixels[rows, cols])
            stats["crop"] = window
    for name in sorted(actual_arrays):
        write_npy(out / f"actual.{name}.npy", actual_arrays[name])
        files.append(f"actual.{name}.npy")
    files.append("stats.json")
    stats["files"] = files  # the caller's message lists them too
    (out / "stats.json").write_text(json.dumps(stats, indent=1, sort_keys=True) + "\n", encoding="utf-8")
    return out
