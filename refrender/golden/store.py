"""The golden store: check a rendered case against tests/golden, or (re)write it.

``GoldenStore.check`` is what the pytest fixture calls;
it knows nothing of pytest, so the CLI and the self-tests use it directly.

A check, in order:
1. canonicalise the inputs (uint8 (h, w, 3|4) image, plain numeric arrays);
2. no manifest entry, or a golden file gone: *missing*; it FAILS with the command
   that creates it, unless the update mode (missing, failed or all) writes it;
3. check the manifest entry and decode the golden's files, and check they hash to
   the manifest: an entry no check can read, a file that does not decode (truncated,
   another format, a pickled .npz member: never unpickled) or does not hash to the
   manifest (a hand edit) is *corrupt*: it FAILS with the files and the command that
   regenerates it, and the update modes failed and all rewrite it;
4. fast path: the sha256 of the actual pixels and arrays equal the manifest's:
   pass; the case's old artifacts are removed;
5. otherwise compare fully under the profile (exact by default); the update modes
   failed and all rewrite the golden and pass; else the artifacts are written and
   the check fails with a message listing them, the key numbers and the commands.

Update modes nest: missing (create absent goldens) < failed (also rewrite those
that differ) < all (also, at the end of a full run, remove unused ones).
"""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import numpy as np

from refrender.errors import UserError
from refrender.golden.artifacts import REVIEW_DIR, clear_case_results, write_artifacts
from refrender.golden.commands import ENV_VAR, Commands, shown
from refrender.golden.compare import Exact, compare_arrays, compare_images, profile_description
from refrender.golden.encoding import (CorruptFile, array_sha256, canonical_array, canonical_image, describe,
                                       read_npz, read_png, write_npz, write_png)
from refrender.golden.manifest import Manifest, current_provenance, entry_hashes, entry_problem, jsonable
from refrender.golden.switch import UPDATE_MODES, refuse_under_ci, resolve_update_mode

__all__ = ["ENV_VAR", "UPDATE_MODES", "GoldenFailure", "GoldenStore", "GoldenWarning", "make_case_id",
           "refuse_under_ci", "resolve_update_mode", "validate_case"]

NAME = re.compile(r"[A-Za-z0-9_.-]+")
ARRAY_NAME = re.compile(r"[A-Za-z0-9_]+")


class GoldenFailure(AssertionError):
    """A case does not match its golden (or has none); the message says what to do."""


class GoldenWarning(UserWarning):
    """Something about a golden worth a look that does not fail the test."""


def validate_case(case: str) -> tuple[str, str]:
    parts = case.split("/") if isinstance(case, str) else []
    if len(parts) != 2 or not all(NAME.fullmatch(p) and not p.startswith(".") for p in parts):
        raise UserError(f"golden case {case!r}: expected 'suite/case_id' with both parts made of "
                        "[A-Za-z0-9_.-] (not starting with '.')")
    if parts[0] == REVIEW_DIR:
        raise UserError(f"golden case {case!r}: the suite name {REVIEW_DIR!r} is reserved "
                        f"(the results folder's {REVIEW_DIR}/ holds the review of changed goldens)")
    return parts[0], parts[1]


def _param_text(value) -> str:
    if isinstance(value, float) and value.is_integer():
        value = int(value)
    if isinstance(value, (list, tuple)):
        return "_".join(_param_text(v) for v in value)
    return re.sub(r"[^A-Za-z0-9_.-]", "_", str(value))


def make_case_id(suite: str, name: str | None = None, **params) -> str:
    """'suite/name__key-value__...' from scene parameters, in the order given.

    make_case_id("skybox", frame=120, yaw=30, pitch=-10) == "skybox/frame-120__yaw-30__pitch--10"
    """
    parts = ([name] if name else []) + [f"{key}-{_param_text(value)}" for key, value in params.items()]
    case = f"{suite}/{'__'.join(parts) or 'default'}"
    validate_case(case)
    return case


class GoldenStore:
    """tests/golden (manifest, PNGs, .npz) plus results/golden, for one session.

    ``commands`` writes the printed commands for the user's folder (commands.py);
    ``expectations`` names the tolerance-profile file of a GPU port's run, whose
    output never becomes a golden. ``records`` lists every check of the session,
    in order, for the run summary (summary.py)."""

    def __init__(self, golden_dir, results_dir, update: str | None = None, root=None,
                 commands: Commands | None = None, expectations=None):
        if update is not None and update not in UPDATE_MODES:
            raise UserError(f"update mode {update!r}: expected one of {', '.join(UPDATE_MODES)}")
        self.golden_dir = Path(golden_dir)
        self.results_dir = Path(results_dir)
        self.update = update
        self.root = Path(root) if root else self.golden_dir
        self.commands = commands or Commands(self.golden_dir, self.results_dir)
        self.expectations = None if expectations is None else str(expectations)
        self._manifest = None
        self._provenance = None
        self.touched: dict[str, str | None] = {}  # case -> node id of the test that checked it
        self.records: list[dict] = []
        self.removed: list[str] = []

    def _cases(self, outcome: str) -> list[str]:
        return [r["case"] for r in self.records if r["outcome"] == outcome]

    created = property(lambda self: self._cases("created"))
    rewritten = property(lambda self: self._cases("rewritten"))
    tolerated = property(lambda self: self._cases("passed-within-tolerance"))  # differ, pass a profile
    failed = property(lambda self: self._cases("failed"))

    @property
    def manifest_path(self) -> Path:
        return self.golden_dir / "manifest.json"

    @property
    def manifest(self) -> Manifest:
        if self._manifest is None:
            self._manifest = Manifest(self.manifest_path)
        return self._manifest

    @property
    def provenance(self) -> dict:
        if self._provenance is None:
            self._provenance = current_provenance(self.root)
        return self._provenance

    def paths(self, case: str) -> tuple[Path, Path]:
        suite, case_id = validate_case(case)
        base = self.golden_dir / suite / case_id
        return Path(f"{base}.png"), Path(f"{base}.npz")

    # -- writing -------------------------------------------------------------------
    def write_golden(self, case, image=None, arrays=None, params=None, provenance=None) -> dict:
        """Write a case's PNG, .npz and manifest entry (and read them back to be sure)."""
        png, npz = self.paths(case)
        entry = {"params": jsonable(params or {}), "provenance": provenance or self.provenance}
        if image is not None:
            image = canonical_image(image)
            write_png(png, image)
            entry["image"] = describe(image)
            if array_sha256(read_png(png)) != entry["image"]["sha256"]:
                raise RuntimeError(f"{png}: the PNG written does not decode to the same pixels")
        elif png.exists():
            png.unlink()
        if arrays:
            write_npz(npz, arrays)
            entry["arrays"] = {name: describe(a) for name, a in sorted(arrays.items())}
        elif npz.exists():
            npz.unlink()
        self.manifest.set(case, entry)
        return entry

    def remove_golden(self, case: str) -> None:
        if self.update:  # an update run shows what it removed on its review page
            self._review(case, "removed", _readable(self.manifest.get(case)), None, None, (None, {}))
        for path in self.paths(case):
            if path.exists():
                path.unlink()
        suite_dir = self.paths(case)[0].parent
        if suite_dir.is_dir() and not any(suite_dir.iterdir()):
            suite_dir.rmdir()
        self.manifest.set(case, None)
        self.removed.append(case)

    def unused(self, checked) -> list[str]:
        """Manifest cases not among ``checked`` (the cases a run checked: under xdist, the
        workers' records; this store's own ``touched`` holds only this process's)."""
        return [case for case in self.manifest.cases() if case not in checked]

    # -- checking ------------------------------------------------------------------
    def check(self, case, image=None, arrays=None, params=None, compare=None, nodeid=None) -> str:
        """Check one case; returns 'passed', 'created', 'rewritten' or 'passed-within-tolerance'."""
        validate_case(case)
        image = None if image is None else canonical_image(image, f"image of {case}")
        arrays = _canonical_arrays(case, arrays)
        if image is None and not arrays:
            raise UserError(f"golden case {case}: give image=..., arrays=... or both")
        params = jsonable(params or {})
        profile = compare or Exact()
        if self.update and not isinstance(profile, Exact):
            raise UserError(f"golden case {case}: goldens are written only from the CPU reference "
                            f"with the exact comparison, not under {profile!r}")
        self._touch(case, nodeid)
        now = {"params": params, "provenance": None,
               "image": None if image is None else describe(image),
               "arrays": {name: describe(a) for name, a in sorted(arrays.items())}}
        entry = self.manifest.get(case)
        png, npz = self.paths(case)
        bad_entry = None if entry is None else entry_problem(entry)
        if bad_entry is not None:
            if self.update in ("failed", "all"):
                return self._write(case, "rewritten", nodeid, None, (None, {}), image, arrays, params)
            return self._fail(case, "corrupt", nodeid, profile, image, arrays, None, {}, None, now,
                              [f"{shown(self.manifest.path)}: the entry of {case}: {bad_entry}"])
        missing = entry is None or ("image" in entry and not png.exists()) \
            or (bool(entry.get("arrays")) and not npz.exists())
        if missing:
            if self.update:
                return self._write(case, "created", nodeid, entry, (None, {}), image, arrays, params)
            return self._fail(case, "missing", nodeid, profile, image, arrays, None, {}, entry, now, [])
        golden_image, golden_arrays, problems, undecodable = self._load(case, entry)
        if undecodable and self.update not in ("failed", "all"):
            return self._fail(case, "corrupt", nodeid, profile, image, arrays, None, {}, entry, now, problems)
        same = not problems and entry_hashes(entry) == entry_hashes(now)
        if same and params == entry.get("params"):
            return self._record(case, nodeid, "passed")
        if self.update in ("failed", "all"):
            return self._write(case, "rewritten", nodeid, entry, (golden_image, golden_arrays),
                               image, arrays, params)
        if same:
            warnings.warn(GoldenWarning(
                f"golden {case}: pixels match but the params differ (golden {entry.get('params')}, "
                f"now {params}); refresh with {self.commands.pytest('failed', nodeid)}"), stacklevel=3)
            return self._record(case, nodeid, "passed")
        image_cmp, array_cmps = self._compare(golden_image, image, golden_arrays, arrays, profile, problems)
        if not problems and (image_cmp is None or image_cmp.passed) \
                and all(c.passed for c in array_cmps.values()):
            return self._record(case, nodeid, "passed-within-tolerance")
        verdict = "corrupt" if any("does not decode" in p for p in problems) else "mismatch"
        return self._fail(case, verdict, nodeid, profile, image, arrays, golden_image, array_cmps, entry,
                          now, problems, image_cmp)

    def _touch(self, case, nodeid):
        first = self.touched.get(case, nodeid)
        if case in self.touched and first != nodeid:
            raise UserError(f"golden case {case} is checked by two tests: {first} and {nodeid}; "
                            "give each its own case id")
        self.touched[case] = nodeid

    def _record(self, case, nodeid, outcome, **more) -> str:
        if outcome != "failed":
            clear_case_results(self.results_dir, case)
        self.records.append({"case": case, "test": nodeid, "outcome": outcome, **more})
        return outcome

    def _write(self, case, outcome, nodeid, old_entry, old, image, arrays, params) -> str:
        new_entry = self.write_golden(case, image, arrays, params)
        self._review(case, outcome, old_entry, new_entry, old, (image, arrays), nodeid)
        return self._record(case, nodeid, outcome, review=f"{REVIEW_DIR}/{case}")

    def _review(self, case, change, old_entry, new_entry, old, new, nodeid=None):
        from refrender.golden.review import write_review_case

        if old is None:  # a removal: the golden's files are still there to read
            old = self._load(case, old_entry)[:2] if old_entry is not None else (None, {})
        write_review_case(self.results_dir, case, change, old_entry, new_entry, old, new, nodeid)

    def _load(self, case, entry):
        """Decode the golden's files (a readable entry); (image, arrays, every way they disagree
        with the manifest, whether a file does not decode at all)."""
        png, npz = self.paths(case)
        problems, golden_image, golden_arrays, undecodable = [], None, {}, False
        if "image" in entry:
            try:
                golden_image = read_png(png)
            except CorruptFile:
                problems.append(f"{shown(png)} does not decode: not a whole PNG (truncated or overwritten)")
                undecodable = True
            else:
                if array_sha256(golden_image) != entry["image"]["sha256"]:
                    problems.append(f"{shown(png)} does not decode to the manifest's sha256 "
                                    "(the file or the manifest was changed by hand)")
        if entry.get("arrays"):
            try:
                golden_arrays = read_npz(npz)
            except CorruptFile as exc:
                problems.append(f"{shown(npz)} does not decode: {str(exc).partition(': ')[2]}")
                undecodable = True
            else:
                for name, record in entry["arrays"].items():
                    if name not in golden_arrays or array_sha256(golden_arrays[name]) != record["sha256"]:
                        problems.append(f"{shown(npz)}: array {name!r} does not decode to the manifest's sha256")
        return golden_image, golden_arrays, problems, undecodable

    @staticmethod
    def _compare(golden_image, image, golden_arrays, arrays, profile, problems):
        image_cmp = None
        if (golden_image is None) != (image is None):
            problems.append("the golden has an image and the test gave none" if image is None
                            else "the test gave an image and the golden has none")
        elif image is not None:
            image_cmp = compare_images(golden_image, image, profile)
        array_cmps = {}
        for name in sorted(set(golden_arrays) | set(arrays)):
            if name not in arrays:
                problems.append(f"array {name!r} is in the golden but the test did not give it")
            elif name not in golden_arrays:
                problems.append(f"array {name!r} was given but is not in the golden")
            else:
                array_cmps[name] = compare_arrays(golden_arrays[name], arrays[name],
                                                  getattr(profile, "array_ulps", 0),
                                                  getattr(profile, "array_int_max_abs", 0))
        return image_cmp, array_cmps

    def _fail(self, case, verdict, nodeid, profile, image, arrays, golden_image, array_cmps, entry, now,
              problems, image_cmp=None):
        from refrender.golden.report import failure_message

        now["provenance"] = self.provenance
        # Only an exact run of the reference may become a golden (accept checks this record).
        run = {"profile": profile_description(profile), "expectations": self.expectations,
               "reference": isinstance(profile, Exact) and self.expectations is None}
        stats = {"case": case, "test": nodeid, "verdict": verdict, "problems": problems, "run": run,
                 "image": None if image_cmp is None else image_cmp.stats,
                 "arrays": {name: c.stats for name, c in array_cmps.items()},
                 "golden": entry, "now": now}
        out = write_artifacts(self.results_dir, case, expected_image=golden_image, actual_image=image,
                              comparison=image_cmp, actual_arrays=arrays, stats=stats)
        self._record(case, nodeid, "failed", verdict=verdict)
        raise GoldenFailure(failure_message(stats, self.commands.path(out), self.commands, nodeid))


def _readable(entry):
    """A manifest entry the review can show, else None (entry_problem)."""
    return entry if entry is not None and entry_problem(entry) is None else None


def _canonical_arrays(case, arrays) -> dict:
    if arrays is None:
        return {}
    if not isinstance(arrays, dict):
        raise UserError(f"golden case {case}: arrays must be a dict name -> ndarray")
    for name in arrays:
        if not isinstance(name, str) or not ARRAY_NAME.fullmatch(name):
            raise UserError(f"golden case {case}: array name {name!r} must be made of [A-Za-z0-9_]")
    return {name: canonical_array(np.asarray(a)) for name, a in arrays.items()}
