"""The golden manifest, tests/golden/manifest.json and provenance.

One entry per case, keyed "suite/case_id":

    {"image":  {"sha256": ..., "shape": [h, w, c], "dtype": "uint8"},      (optional)
     "arrays": {"depth": {"sha256": ..., "shape": [...], "dtype": "float32"}, ...},
     "params": {...the scene parameters the test gave...},
     "provenance": {"refrender": ..., "git_commit": ..., "numpy": ..., ...}}

The files are implied by the key: <suite>/<case_id>.png and <suite>/<case_id>.npz.
The manifest makes the fast exact check independent of any encoder and makes golden
changes readable in a diff. It is written sorted and indented, one case per block,
and every write re-reads the file under a lock and changes only the entries this
process touched, so parallel pytest workers (xdist) never lose each other's updates.
"""

from __future__ import annotations

import contextlib
import errno
import hashlib
import json
import os
import platform
import re
import subprocess
import tempfile
from importlib import metadata
from pathlib import Path

from refrender.atomicfile import write_atomic
from refrender.errors import UserError

try:  # POSIX: flock. Windows has no fcntl: msvcrt's lock on the lock file's first byte
    import fcntl
except ImportError:
    fcntl = None
try:
    import msvcrt
except ImportError:
    msvcrt = None

MANIFEST_FORMAT = 1
NUMBER = r"\s*-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?"
NUMBER_LIST = re.compile(rf"\[((?:{NUMBER},)*{NUMBER})\s*\]")


def _one_line(match) -> str:
    # Only lists json.dumps spread over lines: a string value never holds a raw newline.
    if "\n" not in match.group(0):
        return match.group(0)
    return "[" + ", ".join(n.strip() for n in match.group(1).split(",")) + "]"


def parse_manifest(text: str, where) -> dict:
    """The cases of a manifest's text (``where`` names it in messages: a path, REV:path)."""
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise UserError(f"{where}, line {exc.lineno}: not valid JSON ({exc.msg})") from None
    if not isinstance(data, dict) or not isinstance(data.get("cases"), dict):
        raise UserError(f"{where}: expected an object with keys 'format' and 'cases'")
    if data.get("format") != MANIFEST_FORMAT:
        raise UserError(f"{where}: keyword 'format' is {data.get('format')!r}, expected {MANIFEST_FORMAT}")
    return data["cases"]


SHA256 = re.compile(r"[0-9a-f]{64}")


def _record_problem(record, what: str) -> str | None:
    if not isinstance(record, dict):
        return f"{what} is {json.dumps(record)[:40]}, expected an object with sha256, shape and dtype"
    if not isinstance(record.get("sha256"), str) or not SHA256.fullmatch(record["sha256"]):
        return f"{what}'s sha256 is {json.dumps(record.get('sha256'))[:80]}, expected 64 hex digits"
    shape = record.get("shape")
    if not isinstance(shape, list) or not all(isinstance(n, int) and not isinstance(n, bool) and n >= 0
                                              for n in shape):
        return f"{what}'s shape is {json.dumps(shape)[:40]}, expected a list of sizes"
    if not isinstance(record.get("dtype"), str):
        return f"{what}'s dtype is {json.dumps(record.get('dtype'))[:40]}, expected a numpy dtype name"
    return None


def entry_problem(entry) -> str | None:
    """What is wrong with one case's manifest entry (module doc), else None: a hand edit or a
    merge can leave one that no check could read."""
    if not isinstance(entry, dict):
        return f"the entry is {json.dumps(entry)[:40]}, expected an object"
    if "image" in entry:
        problem = _record_problem(entry["image"], "its image")
        if problem:
            return problem
    arrays = entry.get("arrays", {})
    if not isinstance(arrays, dict):
        return f"its arrays are {json.dumps(arrays)[:40]}, expected an object name -> record"
    for name, record in arrays.items():
        problem = _record_problem(record, f"its array {name!r}")
        if problem:
            return problem
    if "image" not in entry and not arrays:
        return "it has neither an image nor arrays"
    if not isinstance(entry.get("params", {}), dict):
        return "its params are not an object"
    return None


def entry_hashes(entry: dict | None) -> tuple:
    """What a case's content is: the image's sha256 and each array's."""
    entry = entry or {}
    image = (entry.get("image") or {}).get("sha256")
    return image, {name: r["sha256"] for name, r in (entry.get("arrays") or {}).items()}


class Manifest:
    """The manifest file, loaded once, updated entry by entry."""

    def __init__(self, path):
        self.path = Path(path)
        self.entries: dict[str, dict] = self._read()

    def _read(self) -> dict:
        if not self.path.exists():
            return {}
        return parse_manifest(self.path.read_text(encoding="utf-8"), self.path)

    def get(self, case: str) -> dict | None:
        return self.entries.get(case)

    def __contains__(self, case: str) -> bool:
        return case in self.entries

    def cases(self) -> list[str]:
        return sorted(self.entries)

    def set(self, case: str, entry: dict | None) -> None:
        """Write (or with None, delete) one entry, merging with the file on disk."""
        with self._locked():
            # Re-read: other workers may have written their cases meanwhile.
            on_disk = self._read()
            if entry is None:
                on_disk.pop(case, None)
            else:
                on_disk[case] = entry
            self._write(on_disk)
            self.entries = on_disk

    @contextlib.contextmanager
    def _locked(self):
        self.path.parent.mkdir(parents=True, exist_ok=True)
        # The lock file lives in the temp dir, keyed by the manifest's path, so that no
        # stray file appears in tests/golden (and the manifest itself is replaced, not
        # rewritten in place, so it cannot carry the lock).
        key = hashlib.sha256(str(self.path.resolve()).encode()).hexdigest()[:16]
        lock_path = Path(tempfile.gettempdir()) / f"refrender-golden-manifest-{key}.lock"
        with open(lock_path, "w") as lock:
            _lock(lock)
            try:
                yield
            finally:
                _unlock(lock)

    def _write(self, cases: dict) -> None:
        text = json.dumps({"format": MANIFEST_FORMAT, "cases": cases}, indent=1, sort_keys=True)
        # Shapes on one line: [64, 64, 4] reads better in a diff than four lines.
        text = NUMBER_LIST.sub(_one_line, text)
        write_atomic(self.path, text + "\n", make_parents=False)


def _lock(file) -> None:
    """Wait for the exclusive lock of an open file (another process's lock holds it off)."""
    if fcntl is not None:
        fcntl.flock(file, fcntl.LOCK_EX)
        return
    if msvcrt is None:
        raise RuntimeError("cannot lock the golden manifest: this platform has neither fcntl nor msvcrt")
    while True:  # LK_LOCK tries for about 10 s, then gives up with EDEADLK: wait on, as flock does
        try:
            file.seek(0)
            msvcrt.locking(file.fileno(), msvcrt.LK_LOCK, 1)
            return
        except OSError as exc:
            if exc.errno != errno.EDEADLK:
                raise


def _unlock(file) -> None:
    if fcntl is not None:
        fcntl.flock(file, fcntl.LOCK_UN)
    else:
        file.seek(0)
        msvcrt.locking(file.fileno(), msvcrt.LK_UNLCK, 1)


def _version(package: str) -> str | None:
    # importlib.metadata, not `import numba`: recording a version must not cost a JIT import.
    try:
        return metadata.version(package)
    except metadata.PackageNotFoundError:
        return None


def _git_commit(root: Path) -> str | None:
    """HEAD's commit, with '+dirty' when tracked files differ from it; None outside git."""
    try:
        head = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"],
                              capture_output=True, text=True, timeout=10)
        if head.returncode != 0:
            return None
        status = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
                                capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.TimeoutExpired):
        return None
    dirty = "+dirty" if status.returncode == 0 and status.stdout.strip() else ""
    return head.stdout.strip() + dirty


def current_provenance(root=None) -> dict:
    """What produced a golden: refrender and library versions, the git commit."""
    from refrender import __version__

    return {
        "refrender": __version__,
        "git_commit": _git_commit(Path(root or os.getcwd())),
        "python": platform.python_version(),
        "numpy": _version("numpy"),
        "numba": _version("numba"),
        "pillow": _version("pillow"),
    }


def jsonable(value):
    """Params as plain JSON values: numpy scalars and arrays, tuples and paths converted."""
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if hasattr(value, "tolist"):  # numpy scalar or array
        return jsonable(value.tolist())
    if isinstance(value, (str, int, float, bool)) or value is None:
        return value
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    raise UserError(f"golden params: value {value!r} of type {type(value).__name__} is not JSON-serialisable")
