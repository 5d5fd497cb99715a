"""``python -m refrender.golden``: list, verify, accept and remove goldens (GOLDEN.md §4.7).

The review flow: a failing run leaves results/golden/<suite>/<case>/
(actual.png, expected.png, diff.png, mask.png, stats.json) and results/golden/report.html
showing them side by side (``report`` rewrites it); look at them, then

    python -m refrender.golden accept skybox/frame-0120      # this one case
    python -m refrender.golden accept --all                  # every case with results

copies the run's exact output (actual.png, actual.<name>.npy) into tests/golden and
updates the manifest with the params and provenance of that run. Run from the
repository root (or give --golden-dir / --results-dir).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from refrender.errors import UserError
from refrender.golden.artifacts import case_results_dir, clear_case_results
from refrender.golden.encoding import array_sha256, read_npz, read_png
from refrender.golden.html_report import write_html_report
from refrender.golden.store import GoldenStore, refuse_under_ci, validate_case


def _store(args, update=None) -> GoldenStore:
    return GoldenStore(args.golden_dir, args.results_dir, update=update, root=Path.cwd())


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
    stats_path = results / "stats.json"
    if not stats_path.exists():
        raise UserError(f"{case}: no {stats_path}; run the failing test first")
    stats = json.loads(stats_path.read_text(encoding="utf-8"))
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
    refuse_under_ci("accept")  # the same guard as the test switch
    store = _store(args)
    cases = list(args.cases)
    if args.all:
        cases += sorted(f"{p.parent.parent.name}/{p.parent.name}" for p in store.results_dir.glob("*/*/stats.json"))
    if not cases:
        raise UserError("accept: name the cases (suite/case_id) or give --all")
    for case in cases:
        validate_case(case)
        results = case_results_dir(store.results_dir, case)
        image, arrays, params, provenance = _accepted_output(results, case)
        verb = "rewrote" if case in store.manifest else "created"
        store.write_golden(case, image, arrays, params, provenance)
        clear_case_results(store.results_dir, case)
        print(f"{verb} {case} from {results}")
    write_html_report(store.results_dir)  # drop the accepted cases from the page
    print("review: git diff tests/golden (and git status tests/golden for new files)")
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
    report = write_html_report(args.results_dir)
    print(report if report else f"no artifacts under {args.results_dir}: nothing failed")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m refrender.golden", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--golden-dir", default="tests/golden", type=Path)
    parser.add_argument("--results-dir", default="results/golden", type=Path)
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    p = sub.add_parser("list", help="the cases in the manifest")
    p.add_argument("--suite")
    p.set_defaults(run=cmd_list)
    p = sub.add_parser("verify", help="check every golden file against the manifest; find orphans")
    p.set_defaults(run=cmd_verify)
    p = sub.add_parser("accept", help="make a failed run's output (results/golden) the golden")
    p.add_argument("cases", nargs="*", metavar="CASE")
    p.add_argument("--all", action="store_true", help="every case that has results")
    p.set_defaults(run=cmd_accept)
    p = sub.add_parser("report", help="write results/golden/report.html from the artifacts")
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
