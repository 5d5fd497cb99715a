"""Reviewing golden changes, old against new, before they are committed.

An update run (REFRENDER_UPDATE_GOLDENS, --update-goldens) writes, for every golden
it creates, rewrites or removes, the old and the new image under
results/golden/review/<suite>/<case_id>/ (artifacts.py's files: the old golden as
expected.png, the new one as actual.png, their |Δ| x16, mask and crops, and a
stats.json with the numbers, params and provenance of both), and at the end of the
session results/golden/review.html: one section per case with the flip control,
the figures and the numbers. ``python -m refrender.golden diff REV`` writes the same
page for the goldens at git revision REV against the working tree.

The review belongs to the last update run (or diff) that wrote one: a later run
that writes no golden leaves it alone, the next update run or diff replaces it.
"""

from __future__ import annotations

import io
import json
import shutil
import subprocess
from pathlib import Path

from refrender.errors import UserError
from refrender.golden.artifacts import REVIEW_DIR, write_artifacts
from refrender.golden.compare import compare_arrays, compare_images
from refrender.golden.encoding import read_npz, read_png
from refrender.golden.manifest import Manifest, entry_hashes, parse_manifest
from refrender.golden.pages import array_numbers, case_figures, esc, image_numbers, lines_html, page
from refrender.golden.report import provenance_line

REVIEW_PAGE = "review.html"
CHANGES = ("rewritten", "created", "removed")


def clear_review(results_dir) -> None:
    shutil.rmtree(Path(results_dir) / REVIEW_DIR, ignore_errors=True)
    (Path(results_dir) / REVIEW_PAGE).unlink(missing_ok=True)


def write_review_case(results_dir, case, change, old_entry, new_entry, old, new, nodeid=None) -> Path:
    """One changed golden's figures: old = (image, arrays) before, new = (image, arrays) after."""
    (old_image, old_arrays), (new_image, new_arrays) = old, new
    both = old_image is not None and new_image is not None
    comparison = compare_images(old_image, new_image) if both else None
    arrays = {name: compare_arrays(old_arrays[name], new_arrays[name]).stats
              for name in sorted(set(old_arrays) & set(new_arrays))}
    stats = {"case": case, "test": nodeid, "change": change, "old": old_entry, "new": new_entry,
             "image": None if comparison is None else comparison.stats, "arrays": arrays,
             "arrays_added": sorted(set(new_arrays) - set(old_arrays)) if old_entry else [],
             "arrays_removed": sorted(set(old_arrays) - set(new_arrays)) if new_entry else []}
    return write_artifacts(Path(results_dir) / REVIEW_DIR, case, expected_image=old_image,
                           actual_image=new_image, comparison=comparison, actual_arrays={}, stats=stats)


def _numbers(stats: dict) -> list[str]:
    old, new = stats["old"] or {}, stats["new"] or {}
    lines = {"created": ["a new golden"], "removed": ["removed: no test checks it any more"]}.get(
        stats["change"], [])
    lines += image_numbers(stats["image"]) + array_numbers(stats["arrays"])
    lines += [f"array {name} added" for name in stats["arrays_added"]]
    lines += [f"array {name} removed" for name in stats["arrays_removed"]]
    if old and new:
        if old.get("params") != new.get("params"):
            lines.append(f"params: {old.get('params')} → {new.get('params')}")
        lines.append(provenance_line(old.get("provenance"), new.get("provenance"), "old -> new").strip())
    return lines


def write_review_page(results_dir, source: str, commands) -> Path | None:
    """review.html for every case under results/golden/review; None when there is none."""
    results_dir = Path(results_dir)
    stats_files = sorted((results_dir / REVIEW_DIR).glob("*/*/stats.json"))
    if not stats_files:
        (results_dir / REVIEW_PAGE).unlink(missing_ok=True)
        return None
    reviewed = [json.loads(p.read_text(encoding="utf-8")) for p in stats_files]
    reviewed.sort(key=lambda s: (CHANGES.index(s["change"]), s["case"]))
    sections = "".join(
        f'<section id="{esc(s["case"])}" class="{esc(s["change"])}"><h2>{esc(s["case"])}</h2>'
        f"<p>{esc(s['change'])}" + (f" · test {esc(s['test'])}" if s.get("test") else "")
        + f"</p><p>{lines_html(_numbers(s))}</p>"
        + case_figures(f"{REVIEW_DIR}/{s['case']}", s, before="old", after="new") + "</section>"
        for s in reviewed)
    counts = ", ".join(f"{sum(s['change'] == c for s in reviewed)} {c}" for c in CHANGES)
    golden = esc(commands.path(commands.golden_dir))
    body = (f"<h1>Review: {len(reviewed)} golden(s) changed</h1><p>{esc(source)}: {esc(counts)}.</p>"
            f'<div class="banner ok">Look at every case, old against new. Approve: commit them '
            f"(<code>git add {golden}</code>). Revert all: <code>git checkout -- {golden}</code> "
            f"(new files: <code>git status {golden}</code>).</div>{sections}")
    page_path = results_dir / REVIEW_PAGE
    page_path.write_text(page(f"refrender golden review: {len(reviewed)} changed", body), encoding="utf-8")
    return page_path


def _git(folder: Path, *args) -> subprocess.CompletedProcess:
    try:
        return subprocess.run(["git", "-C", str(folder), *args], capture_output=True, timeout=60)
    except OSError as exc:
        raise UserError(f"diff: git could not be run ({exc})") from None


def _golden_files(case: str, entry: dict, read) -> tuple:
    """(image, arrays) of a manifest entry, through read(relative path) -> bytes."""
    image = read_png(io.BytesIO(read(f"{case}.png"))) if entry.get("image") else None
    arrays = read_npz(io.BytesIO(read(f"{case}.npz"))) if entry.get("arrays") else {}
    return image, arrays


def _read_here(golden_dir: Path, rel: str, where: str) -> bytes:
    try:
        return (golden_dir / rel).read_bytes()
    except OSError:
        raise UserError(f"diff: {where}/{rel} is in the manifest but cannot be read "
                        "(python -m refrender.golden verify says more)") from None


def diff_revision(golden_dir, results_dir, rev: str, commands) -> tuple[Path | None, list]:
    """The review page of the goldens at git revision ``rev`` against the working tree."""
    golden_dir = Path(golden_dir)
    where = commands.path(golden_dir)
    if _git(golden_dir, "rev-parse", "--git-dir").returncode:
        raise UserError(f"diff: {where} is not inside a git repository")
    if _git(golden_dir, "rev-parse", "--verify", "--quiet", f"{rev}^{{commit}}").returncode:
        raise UserError(f"diff: git knows no revision {rev!r}")

    def at_rev(rel: str) -> bytes:
        shown = _git(golden_dir, "show", f"{rev}:./{rel}")
        if shown.returncode:
            raise UserError(f"diff: {rev}:{where}/{rel} is in the manifest there but git cannot read it")
        return shown.stdout

    listed = _git(golden_dir, "show", f"{rev}:./manifest.json")
    old = parse_manifest(listed.stdout.decode("utf-8"), f"{rev}:{where}/manifest.json") \
        if listed.returncode == 0 else {}
    new = Manifest(golden_dir / "manifest.json").entries
    clear_review(results_dir)
    changes = []
    for case in sorted(set(old) | set(new)):
        before, after = old.get(case), new.get(case)
        if before and after and entry_hashes(before) == entry_hashes(after) \
                and before.get("params") == after.get("params"):
            continue
        change = "created" if before is None else "removed" if after is None else "rewritten"
        old_files = _golden_files(case, before, at_rev) if before else (None, {})
        new_files = _golden_files(case, after, lambda rel: _read_here(golden_dir, rel, where)) \
            if after else (None, {})
        write_review_case(results_dir, case, change, before, after, old_files, new_files)
        changes.append((case, change))
    changes.sort(key=lambda c: (CHANGES.index(c[1]), c[0]))  # the page's order
    return write_review_page(results_dir, f"the goldens at git revision {rev} against the working tree",
                             commands), changes
