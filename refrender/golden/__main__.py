"""python -m refrender.golden: list, verify, accept, remove and review goldens.

After a pytest run, results/golden/report.html summarises every case the run
checked (summary.json beside it), and each failed case has its artifacts in
results/golden/<suite>/<case_id>/ (actual.png, expected.png, diff.png, mask.png,
crops around the first difference, stats.json). Look at them, then

    python -m refrender.golden accept skybox/frame-0120      # this one case
    python -m refrender.golden accept --all                  # every case with results

copies the run's exact output into tests/golden and updates the manifest with the
params and provenance of that run. Only an exact run of the CPU reference can be
accepted, never a GPU port's run under tolerance profiles. Before committing,

    python -m refrender.golden diff HEAD

writes results/golden/review.html: every golden that differs from HEAD, old against
new. Run from the project's root, or give --golden-dir and --results-dir (pytest's
failure messages print the command with the folders the run used).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from refrender.errors import UserError
from refrender.golden.artifacts import artifact_cases, case_results_dir, clear_case_results
from refrender.golden.commands import DEFAULT_GOLDEN_DIR, DEFAULT_RESULTS_DIR, Commands
from refrender.golden.encoding import array_sha256, read_npz, read_png
from refrender.golden.review import diff_revision
from refrender.golden.store import GoldenStore, refuse_under_ci, validate_case
from refrender.golden.summary import NOTHING_CHECKED, REPORT, SUMMARY, mark_accepted, read_json, render


def _store(args, need_goldens=True) -> GoldenStore:
    commands = Commands(args.golden_dir, args.results_dir)
    if need_goldens and not args.golden_dir.is_dir():
        raise UserError(f"no golden folder: {commands.path(args.golden_dir)} does not exist (run from the "
                        "project's root, or give --golden-dir)")
    if need_goldens and not (args.golden_dir / "manifest.json").exists():
        raise UserError(f"{commands.path(args.golden_dir)}: no manifest.json, so not a golden folder "
                        "(goldens are created by REFRENDER_UPDATE_GOLDENS=missing python -m pytest)")
    return GoldenStore(args.golden_dir, args.results_dir, root=Path.cwd(), commands=commands)


def cmd_list(args) -> int:
    store = _store(args)
    for case in store.manifest.cases():
        if args.suite and not case.startswith(args.suite + "/"):
            continue
        entry = store.manifest.get(case)
        image = entry.get("image")
        shape = "x".join(map(str, image["shape"])) if image else "-"
        digest = image["sha256"][:12] if image else "-"
        arrays = ",".join(entry.get("arrays", {})) or "-"
        print(f"{case}  image {shape} {digest}  arrays {arrays}  params {json.dumps(entry.get('params', {}))}")
    return 0


def verify_problems(store: GoldenStore) -> list[str]:
    """Every golden file decodes to its manifest hash; no file lacks an entry."""
    problems, known = [], set()
    for case in store.manifest.cases():
        entry = store.manifest.get(case)
        png, npz = store.paths(case)
        if entry.get("image"):
            known.add(png.resolve())
            if not png.exists():
                problems.append(f"{case}: {png} is missing")
            elif array_sha256(read_png(png)) != entry["image"]["sha256"]:
                problems.append(f"{case}: {png} does not decode to the manifest's sha256")
        if entry.get("arrays"):
            known.add(npz.resolve())
            stored = read_npz(npz) if npz.exists() else {}
            for name, record in entry["arrays"].items():
                if name not in stored or array_sha256(stored[name]) != record["sha256"]:
                    problems.append(f"{case}: array {name!r} in {npz} is missing or differs from the manifest")
    for path in sorted(store.golden_dir.glob("*/*")):
        if path.suffix in (".png", ".npz") and path.resolve() not in known:
            problems.append(f"{path}: not in the manifest (an orphan; delete it or accept its case)")
    return problems


def cmd_verify(args) -> int:
    store = _store(args)
    problems = verify_problems(store)
    for problem in problems:
        print(problem)
    print(f"{len(store.manifest.cases())} goldens, {len(problems)} problem(s)")
    return 1 if problems else 0


def _accepted_output(results: Path, case: str):
    """The output a failed run left for ``case``, checked against its stats.json."""
    stats_path = results / "stats.json"
    if not stats_path.exists():
        raise UserError(f"{case}: no {stats_path}; run the failing test first")
    stats = json.loads(stats_path.read_text(encoding="utf-8"))
    run = stats.get("run") or {"reference": (stats.get("image") or {}).get("profile", {}).get("mode") in
                               (None, "exact"), "profile": (stats.get("image") or {}).get("profile", {})}
    if not run["reference"]:
        how = f"the {run['profile'].get('mode')} comparison" + \
            (f" of {run['expectations']}" if run.get("expectations") else "")
        raise UserError(f"{stats_path}: refused: this output comes from a run under {how}, a GPU port's "
                        "run; goldens come only from exact runs of the CPU reference (run the test "
                        "without --golden-expectations, then accept)")
    image = read_png(results / "actual.png") if "actual.png" in stats["files"] else None
    arrays = {name[len("actual."):-len(".npy")]: np.load(results / name, allow_pickle=False)
              for name in stats["files"] if name.startswith("actual.") and name.endswith(".npy")}
    now = stats["now"]
    # The PNG/.npy must be exactly what the run hashed, or the run's numbers mean nothing.
    if image is not None and array_sha256(image) != now["image"]["sha256"]:
        raise UserError(f"{results / 'actual.png'}: does not match the sha256 in stats.json")
    for name, array in arrays.items():
        if array_sha256(array) != now["arrays"][name]["sha256"]:
            raise UserError(f"{results / f'actual.{name}.npy'}: does not match the sha256 in stats.json")
    return image, arrays, now["params"], now["provenance"]


def cmd_accept(args) -> int:
    refuse_under_ci("accept")
    store = _store(args, need_goldens=False)
    cases = list(args.cases)
    if args.all:
        cases += artifact_cases(store.results_dir)
        if not cases:
            raise UserError(f"accept --all: no case has results under {store.commands.path(store.results_dir)} "
                            "(a failing golden test leaves them there); nothing to accept")
    if not cases:
        raise UserError("accept: name the cases (suite/case_id) or give --all")
    outputs = {}
    for case in dict.fromkeys(cases):  # every case checked before any golden is written
        validate_case(case)
        outputs[case] = _accepted_output(case_results_dir(store.results_dir, case), case)
    for case, (image, arrays, params, provenance) in outputs.items():
        verb = "rewrote" if case in store.manifest else "created"
        store.write_golden(case, image, arrays, params, provenance)
        clear_case_results(store.results_dir, case)
        print(f"{verb} {case} from {store.commands.path(case_results_dir(store.results_dir, case))}")
    mark_accepted(store.results_dir, set(outputs))
    print(f"review: {store.commands.review()}, or {store.commands.cli('diff', 'HEAD')} (old against new)")
    return 0


def cmd_remove(args) -> int:
    refuse_under_ci("remove")
    store = _store(args)
    for case in args.cases:
        if case not in store.manifest:
            raise UserError(f"remove: {case} is not in {store.manifest.path}")
        store.remove_golden(case)
        print(f"removed {case}")
    return 0


def cmd_report(args) -> int:
    path = args.results_dir / SUMMARY
    summary = read_json(path)
    if not isinstance(summary, dict) or summary.get("status") not in ("complete", NOTHING_CHECKED):
        raise UserError(f"{path}: no complete run summary there (run the golden tests first)")
    (args.results_dir / REPORT).write_text(render(args.results_dir, summary), encoding="utf-8")
    print(args.results_dir / REPORT)
    return 0


def cmd_diff(args) -> int:
    store = _store(args)
    page, changes = diff_revision(store.golden_dir, store.results_dir, args.rev, store.commands)
    for case, change in changes:
        print(f"{change:9} {case}")
    if page is None:
        print(f"no golden differs from {args.rev}")
    else:
        print(f"{len(changes)} golden(s) differ from {args.rev}; old against new: {store.commands.path(page)}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m refrender.golden", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--golden-dir", default=DEFAULT_GOLDEN_DIR, type=Path, metavar="DIR",
                        help="the goldens and manifest.json (default: %(default)s)")
    parser.add_argument("--results-dir", default=DEFAULT_RESULTS_DIR, type=Path, metavar="DIR",
                        help="the run's summary and artifacts (default: %(default)s)")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    p = sub.add_parser("list", help="the cases in the manifest")
    p.add_argument("--suite")
    p.set_defaults(run=cmd_list)
    p = sub.add_parser("verify", help="check every golden file against the manifest; find orphans")
    p.set_defaults(run=cmd_verify)
    p = sub.add_parser("accept", help="make a failed run's output (from the results folder) the golden")
    p.add_argument("cases", nargs="*", metavar="CASE")
    p.add_argument("--all", action="store_true", help="every case that has results")
    p.set_defaults(run=cmd_accept)
    p = sub.add_parser("diff", help="review.html: the goldens at a git revision against the working tree")
    p.add_argument("rev", metavar="REV", help="a git revision, e.g. HEAD or main")
    p.set_defaults(run=cmd_diff)
    p = sub.add_parser("report", help="rewrite report.html from the last run's summary.json")
    p.set_defaults(run=cmd_report)
    p = sub.add_parser("remove", help="delete goldens and their manifest entries")
    p.add_argument("cases", nargs="+", metavar="CASE")
    p.set_defaults(run=cmd_remove)
    return parser


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.run(args)
    except UserError as exc:
        print(f"refrender.golden: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
