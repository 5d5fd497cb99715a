"""The run summary: results/golden/report.html, and summary.json beside it.

Like pytest-mpl's ``--mpl-generate-summary=html,json`` and Blender's render report:
every case the run checked, passed ones too, failures first; the counts; the run's
provenance and switches; a banner with the command that regenerates the failures
(or, for a GPU port's run, why there is none); links to each failure's artifacts
(images, stats.json, arrays) and to the review page of the goldens the run wrote.

Each run leaves a summary of *that* run. At the start of a session an earlier
summary is replaced by a placeholder ("in progress"), so an interrupted run never
leaves the previous run's page behind with its images gone. A session that checks
no golden case (``-k`` matching none, a run of other tests) writes none, unless it
replaced one: then it writes a page of status "nothing checked" that says so ("0
cases checked in this run") and carries the last run that checked cases, whole,
under "last_checked" (its counts lead the page: never a green "all passed" by
omission). Under pytest-xdist each worker writes its records to
results/golden/.run/, and the controller merges them.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

from refrender.atomicfile import write_atomic
from refrender.golden.artifacts import artifact_cases
from refrender.golden.pages import array_numbers, case_figures, esc, image_numbers, lines_html, page

REPORT, SUMMARY, FRAGMENTS, REVIEW_PAGE = "report.html", "summary.json", ".run", "review.html"
ORDER = ("failed", "passed-within-tolerance", "created", "rewritten", "accepted", "passed")
FORMAT = 1
NOTHING_CHECKED = "nothing checked"


def _write(path: Path, text: str) -> None:
    write_atomic(path, text)


def read_json(path: Path):
    """A JSON file this harness wrote, or None where it is gone or damaged."""
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def last_checked(summary) -> dict | None:
    """The summary of the last run that checked cases, from an earlier summary.json's object."""
    if not isinstance(summary, dict):
        return None
    if summary.get("status") == NOTHING_CHECKED:
        return last_checked(summary.get("last_checked"))
    return summary if summary.get("status") == "complete" and isinstance(summary.get("counts"), dict) else None


def start_run(results_dir) -> dict | None:
    """Replace an earlier run's summary by a placeholder; forget stale worker records. Returns
    the summary of the last run that checked cases (None: none is known)."""
    results_dir = Path(results_dir)
    shutil.rmtree(results_dir / FRAGMENTS, ignore_errors=True)
    last = last_checked(read_json(results_dir / SUMMARY))
    if (results_dir / REPORT).exists() or (results_dir / SUMMARY).exists():
        _write(results_dir / SUMMARY, json.dumps({"format": FORMAT, "status": "in progress"}) + "\n")
        _write(results_dir / REPORT, page("refrender golden images: run in progress", (
            "<h1>Golden images: a run is in progress</h1><p>This page is replaced when the pytest "
            "session ends. If it stays, the session was interrupted: run it again.</p>")))
    return last


def write_fragment(results_dir, worker: str, records: list, deselected: int = 0) -> None:
    """A worker's records, and how many tests it deselected (the controller's full-run test)."""
    _write(Path(results_dir) / FRAGMENTS / f"{worker}.json",
           json.dumps({"records": records, "deselected": deselected}) + "\n")


def collect_fragments(results_dir, records: list) -> tuple[list, int]:
    """This process's records and every worker's, in a fixed order, and the tests the
    workers deselected."""
    folder = Path(results_dir) / FRAGMENTS
    merged, deselected = list(records), 0
    for path in sorted(folder.glob("*.json")):
        fragment = read_json(path)
        if not isinstance(fragment, dict) or not isinstance(fragment.get("records"), list):
            deselected += 1  # a worker's records lost: not a full run, whatever else it shows
            continue
        merged += fragment["records"]
        deselected += fragment.get("deselected", 0)
    shutil.rmtree(folder, ignore_errors=True)
    return merged, deselected


def _rel(path: Path, results_dir: Path) -> str:
    return Path(os.path.relpath(path, results_dir)).as_posix()


def build_summary(store, records: list, unused=(), review=False) -> dict:
    """The summary.json object for one run of ``store``."""
    results_dir, commands = store.results_dir, store.commands
    reference = store.expectations is None
    cases = []
    for record in sorted(records, key=lambda r: (ORDER.index(r["outcome"]), r["case"])):
        entry = dict(record)
        entry["golden"] = [_rel(p, results_dir) for p in store.paths(record["case"]) if p.exists()]
        if record["outcome"] == "failed":
            entry["artifacts"] = record["case"]
            if reference:
                entry["accept"] = commands.cli("accept", record["case"])
        cases.append(entry)
    failed = [c for c in cases if c["outcome"] == "failed"]
    summary = {
        "format": FORMAT, "status": "complete",
        "counts": {"cases": len(cases), **{o: sum(c["outcome"] == o for c in cases) for o in ORDER},
                   "removed": len(store.removed), "unused": len(unused)},
        "run": {"update_mode": store.update, "expectations": store.expectations, "reference": reference,
                "golden_dir": commands.path(store.golden_dir), "provenance": store.provenance},
        "commands": {}, "review": REVIEW_PAGE if review else None, "cases": cases,
        "removed": list(store.removed), "unused": list(unused),
        "earlier": [c for c in artifact_cases(results_dir) if c not in {r["case"] for r in records}],
    }
    if failed and reference:
        summary["commands"] = {"regenerate": commands.pytest("failed", [c["test"] for c in failed]),
                               "accept": commands.cli("accept", "--all"), "review": commands.review()}
    return summary


def nothing_checked(store, last: dict | None) -> dict:
    """The summary.json of a session that checked no case: zero counts, this run's switches and
    provenance, and the last run that checked cases (None: none is known)."""
    summary = build_summary(store, [])
    summary.update(status=NOTHING_CHECKED, earlier=[], last_checked=last)
    return summary


def write_summary(results_dir, summary: dict) -> Path:
    results_dir = Path(results_dir)
    _write(results_dir / SUMMARY, json.dumps(summary, indent=1, sort_keys=True) + "\n")
    _write(results_dir / REPORT, render(results_dir, summary))
    return results_dir / REPORT


def mark_accepted(results_dir, accepted) -> None:
    """After ``accept``: those cases' artifacts are gone; the summary says they were accepted."""
    outer = read_json(Path(results_dir) / SUMMARY)
    summary = last_checked(outer)
    if summary is None:
        return
    for case in summary["cases"]:
        if case["case"] in accepted and case["outcome"] == "failed":
            case.update(outcome="accepted", artifacts=None)
            case.pop("accept", None)
    summary["cases"].sort(key=lambda c: (ORDER.index(c["outcome"]), c["case"]))
    summary["counts"].update({o: sum(c["outcome"] == o for c in summary["cases"]) for o in ORDER})
    summary["earlier"] = [c for c in summary["earlier"] if c not in accepted]
    if not summary["counts"]["failed"]:
        summary["commands"] = {}
    write_summary(results_dir, outer)  # the last checking run's, or the page that carries it


def _banner(summary: dict) -> str:
    counts, commands = summary["counts"], summary["commands"]
    if counts["failed"]:
        text = f"<strong>{counts['failed']} of {counts['cases']} golden case(s) failed.</strong>"
        if commands:
            text += ("<br>If the change is intended, regenerate them:"
                     f"<span class=\"cmd\">{esc(commands['regenerate'])}</span>"
                     f"or accept this run's output:<span class=\"cmd\">{esc(commands['accept'])}</span>"
                     f"then review: <code>{esc(commands['review'])}</code>")
        else:
            text += ("<br>This was a GPU port's run (tolerance profiles): fix the port, or a profile with "
                     "a reason. Goldens come only from exact runs of the CPU reference.")
        return f'<div class="banner">{text}</div>'
    text = f"<strong>All {counts['cases']} golden case(s) passed.</strong>"
    if summary["review"]:
        text += f' Goldens were written: <a href="{REVIEW_PAGE}">review them, old against new</a>.'
    return f'<div class="banner ok">{text}</div>'


def _section(results_dir: Path, case: dict) -> str:
    title = f"<h2>{esc(case['case'])}</h2><p>{esc(case['outcome'])}" + \
        (f" ({esc(case['verdict'])})" if case.get("verdict") else "") + f" · test {esc(case.get('test'))}</p>"
    body = ""
    stats = read_json(results_dir / case["artifacts"] / "stats.json") if case.get("artifacts") else None
    if case.get("artifacts") and not isinstance(stats, dict):
        body = f"<p>{esc(case['artifacts'])}/stats.json is gone or damaged: run the case again.</p>"
    elif stats is not None:
        numbers = image_numbers(stats.get("image")) + array_numbers(stats.get("arrays") or {}) + stats["problems"]
        body = f"<p>{lines_html(numbers)}</p>" + case_figures(case["artifacts"], stats)
        if case.get("accept"):
            body += f"<p>accept this case: <code>{esc(case['accept'])}</code></p>"
    if case.get("review"):
        body += f'<p><a href="{REVIEW_PAGE}#{esc(case["case"])}">old against new on the review page</a></p>'
    return f'<section class="{esc(case["outcome"])}">{title}{body}</section>'


def _passed_list(cases: list) -> str:
    items = "".join(f"<li>{esc(c['case'])} · {esc(c.get('test'))} · "
                    + " ".join(f'<a href="{esc(g)}">{esc(Path(g).name)}</a>' for g in c["golden"]) + "</li>"
                    for c in cases)
    return f"<h2>Passed ({len(cases)})</h2><ul class=\"cases\">{items}</ul>" if cases else ""


def _render_nothing_checked(results_dir: Path, summary: dict) -> str:
    last = summary.get("last_checked")
    if last is None:
        said, style = "No earlier run that checked cases is known.", "banner none"
    elif last["counts"]["failed"]:
        said, style = (f"<strong>The last run that checked cases failed: {last['counts']['failed']} of "
                       f"{last['counts']['cases']} golden case(s).</strong> Its summary follows."), "banner"
    else:
        said, style = (f"The last run that checked cases passed all {last['counts']['cases']} golden case(s). "
                       "Its summary follows."), "banner none"
    body = (f"<h1>Golden images: 0 cases checked in this run</h1><div class=\"{style}\">0 cases checked in "
            f"this run (no test that checks a golden was selected). {said}</div>")
    if last is not None:
        inner = _body(results_dir, last).replace("<h1>", "<h2>").replace("</h1>", "</h2>")
        body += f"<h2>The last run that checked cases</h2>{inner}"
    return page("refrender golden images: 0 checked in this run"
                + (f"; the last run that checked cases: {last['counts']['failed']} failed" if last else ""), body)


def render(results_dir: Path, summary: dict) -> str:
    if summary.get("status") == NOTHING_CHECKED:
        return _render_nothing_checked(results_dir, summary)
    counts = summary["counts"]
    return page(f"refrender golden images: {counts['failed']} failed of {counts['cases']}",
                _body(results_dir, summary))


def _body(results_dir: Path, summary: dict) -> str:
    run, counts = summary["run"], summary["counts"]
    facts = [f"{o}: {counts[o]}" for o in ORDER if counts[o]] + \
        [f"{k}: {counts[k]}" for k in ("removed", "unused") if counts[k]]
    switches = [f"update mode: {run['update_mode'] or 'none (compare only)'}",
                f"expectations: {run['expectations'] or 'none (exact, the CPU reference)'}",
                f"goldens: {run['golden_dir']}"]
    provenance = [f"{k}: {v}" for k, v in sorted(run["provenance"].items())]
    shown = [c for c in summary["cases"] if c["outcome"] != "passed"]
    extra = "".join(f"<h2>{title} ({len(cases)})</h2><ul class=\"cases\">"
                    + "".join(f"<li>{esc(c)}</li>" for c in cases) + "</ul>"
                    for title, cases in (("Removed (unused)", summary["removed"]),
                                         ("Unused (checked by no test of this full run)", summary["unused"]))
                    if cases)
    if summary["earlier"]:
        extra += "<h2>Results left by earlier runs</h2><ul class=\"cases\">" + "".join(
            f'<li><a href="{esc(c)}/stats.json">{esc(c)}</a></li>' for c in summary["earlier"]) + "</ul>"
    body = (f"<h1>Golden images: {counts['cases']} case(s) checked</h1>{_banner(summary)}"
            f"<p>{lines_html(facts)}</p><p>{lines_html(switches)}</p>"
            f"<details><summary>provenance of this run</summary><p>{lines_html(provenance)}</p></details>"
            f'<p>machine-readable: <a href="{SUMMARY}">{SUMMARY}</a>'
            + (f' · <a href="{REVIEW_PAGE}">review of the goldens written</a>' if summary["review"] else "")
            + "</p><p>mask colours: green = exact, dark green = within threshold, yellow = passed by "
              "position deviation or fuzzy search, red = failed.</p>"
            + "".join(_section(results_dir, c) for c in shown)
            + _passed_list([c for c in summary["cases"] if c["outcome"] == "passed"]) + extra)
    return body
