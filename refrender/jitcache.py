"""numba's on-disk cache, kept per unit, so that a cached kernel is never stale and an edit
recompiles only what depends on it.

numba's cache checks only the source file a function is defined in: a cached function
that calls one in another file, or reads a constant imported from one, keeps the old
callee or value after that file changes. refrender therefore gives every module of the
package a **unit digest**: a sha256 of the relative paths and contents of the module and
of every refrender module it imports at module level, transitively (its closure, found
from its import statements). That is everything a numba function of the module can
depend on: the globals it reads are bound by its module's own statements from the
modules it imports, the functions it calls are globals or attributes of imported
modules, and what numba puts of other modules into its machine code (a callee, an
``overload`` of a stub, a ``glsl_inline`` built-in, a ``glsl_body`` inlined before
typing) is defined in an imported module or in one that module imports. (That holds
while an ``overload`` or ``intrinsic`` is registered in the module that defines its stub,
as refrender's are, engine/masks.py and raster/sampling: a registration for a stub of
another module would reach code that never imports it.) An import inside a function
binds no global that compiled code could read. Registrations that act by type for every
function compiled in the process (an operator's typing and lowering for a type of
refrender's: engine/masks.py's ``&`` on lane masks, engine/lanes.py's data models and
casts) reach functions whose modules never import them, so the modules that make them
(and what they import) are in every unit's closure: an edit of masks.py or lanes.py
recompiles everything. ``from refrender.raster import
constants`` names the submodule, not ``raster/__init__.py`` (Python binds a package's
attribute of a submodule's name to that submodule; tests/test_jitcache.py checks that no
__init__ of the package rebinds one), so an edit of one raster module reaches the modules
that import it and not every importer of the package; a package's __init__ is in the
closure where a name it defines is imported from it.

``RelocatableLocator`` (put first among numba's locators) stamps each package module's
cache entries with its unit digest (numba's "source stamp", which it checks on every
load) and puts the digest's first 16 hex digits into the entries' file names (the
"disambiguator", beside the function's line): an edit of a module changes the digests of
that module and of the modules that import it, directly or not, and so exactly their
entries are missed and compiled again; every other module's entries are loaded as they
are. Two versions in use side by side (two branches, a test's edited copy of the
package) have files of their own and do not overwrite each other's. Modules that
refrender generates for numba to cache (refrender/raster/engine/specialize.py: a
program's kernels, specialised with its shaders) are named after a hash of the unit
digests of the kernel's module and of each shader's module, and name those units in
their second line: an edit of one program's shader module renames that program's
kernels only. So after an edit of one scene shader a render recompiles that program's
kernels and the few functions of that module: an eighth of a cold compile's functions,
about a fifth of its time or less (docs/performance.md, "What an edit recompiles").

The folder is one for every version of the sources: ``$REFRENDER_CACHE_DIR/numba/units``
(default ``~/.cache/refrender``), the generated kernel modules in ``kernels/units``
beside it. numba's index holds the rest of what machine code depends on: the entry's
key the signature, the target (triple, CPU name and features) and the function's
bytecode, the index the numba version (an index of another numba is overwritten) and
its name the Python version. A ``NUMBA_CACHE_DIR`` set by the user is left alone.

The cache is bounded. Every version of the sources (``version()``: a hash of every
source compiled code can depend on, ``compiled_sources()``, the union of the compiling
modules' closures; an edit of a command, the CLI or a page leaves it) has a record,
``numba/units/versions/<version>.json``, of the unit digests it uses, stamped (its
mtime) by every run. The first run of a new version writes its record and deletes what
no unit of the ``KEEP_VERSIONS`` most recently used versions needs (``prune``): numba's
files of package functions whose digest (in the file name) none of them uses, generated
kernel modules that bind such a unit and numba's files of kernel modules that are gone,
older records, and the folders of the layout before units (a folder per version). A
process still running an older version loses nothing it has loaded; numba recreates
what it saves again. ``cached_kernels`` counts the generated kernels of the current
version only (their modules' units all current), for the compile notice
(refrender/compile_notice.py) and the compile pool (refrender/precompile.py).

This runs when ``refrender`` is imported, before any numba function of it is defined.
Finding the imports means parsing every file of the package (0.4 s); the result is kept
in ``compiled-sources.json`` beside the cache folders, under a hash of every package
file's path and contents, so a command's start reads and hashes the files
(milliseconds) and parses them again only after an edit. The digests are those of the
files as this process read them at its start.

numba's cache is not safe for two processes that compile at once (numba issues #4807 and
#10128): ``IndexDataCacheFile.save`` reads a function's index, picks the first free data
file number, writes the index and then the data file, so two processes saving two
signatures of one function at the same moment can both take ``<name>.1.nbc``, and the
index one of them wrote can end up naming the data file the other wrote: the first
process to load that entry runs machine code compiled for another signature. Two test
workers (``pytest -n``), Dask workers or two refrender commands on a cold cache do
exactly that. So refrender holds an ``flock`` on ``refrender.lock`` in the function's
cache folder around numba's index-and-data save (exclusive) and load (shared):
``lock_index_files``, installed as soon as numba's caching module is imported (refrender
never imports numba itself at import time). Without ``fcntl`` (Windows) nothing is locked.

A cache folder can move (a CI cache restored into a fresh clone at another path, a
container, a second checkout). numba's own locator misses every entry there: it files a
module's cache under a folder named after a hash of the module's absolute folder, and
numba before 0.68 (numba PR #10659; pyproject allows 0.58) also rejects an index whose
source file's (mtime, size) differs, as every fresh checkout's does. So in refrender's
folder ``RelocatableLocator`` (with the lock) files each package module's cache under
``refrender/<its folder relative to the package>`` and every generated kernel module's
under ``kernels``, and its stamps are digests of contents and relative paths only
(a generated module's: its contents, its name hashing its units; tests/test_cache_restore.py
restores a cache into another clone). No compiled code depends on where the files lie.
Files of no such module (a test's kernels, a scratch kernel module) and a
``NUMBA_CACHE_DIR`` of the user's keep numba's own locator. What else the machine code
depends on (Python, numba, llvmlite, NumPy, the CPU) is ``refrender cache key``, a CI
cache's key with the version (refrender/commands/cache.py, docs/golden.md).

A ``NUMBA_CACHE_DIR`` that refrender itself set, in this process or a parent's (the
compile helper, Dask workers, a test's subprocess), is told apart from a user's by
``REFRENDER_SET_NUMBA_CACHE_DIR`` holding the same path: a child names its folder again
from its own ``REFRENDER_CACHE_DIR``, and keeps the relocatable layout.
"""

from __future__ import annotations

import hashlib
import importlib.abc
import importlib.machinery
import json
import os
import re
import shutil
import sys
from contextlib import contextmanager
from functools import lru_cache
from pathlib import Path

PACKAGE_ROOT = Path(__file__).resolve().parent


def base_dir() -> Path:
    root = os.environ.get("REFRENDER_CACHE_DIR")
    return Path(root) if root else Path.home() / ".cache" / "refrender"


def _module_level(tree):
    """The module's own statements, through if/try/with blocks but not into functions or
    classes: only these bind the module globals a numba function can read."""
    import ast

    todo = list(tree.body)
    while todo:
        node = todo.pop()
        yield node
        if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            todo.extend(child for child in ast.iter_child_nodes(node) if isinstance(child, ast.stmt))


def _imported_modules(path: Path, root: Path | None = None) -> set[str]:
    """The refrender modules a file's module-level statements name, as dotted names: ``import
    refrender.x`` names refrender.x; ``from refrender.x import y`` names the module
    refrender.x.y where the package has one (Python binds a package's attribute of a
    submodule's name to that submodule: tests/test_jitcache.py checks that no __init__ of
    the package rebinds one) and refrender.x otherwise (a name its file defines, or ``*``).
    Relative imports are resolved (in a file outside the package they are left out)."""
    import ast

    root = root or PACKAGE_ROOT
    try:
        here = ["refrender", *path.relative_to(root).with_suffix("").parts]
    except ValueError:
        here = None
    found = set()
    for node in _module_level(ast.parse(path.read_bytes())):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                if here is None:
                    continue
                base = ".".join(here[:-node.level] + ([base] if base else []))
            for a in node.names:
                sub = f"{base}.{a.name}"
                found.add(sub if a.name != "*" and _module_file(sub, root) is not None else base)
    return {m for m in found if m == "refrender" or m.startswith("refrender.")}


def _module_file(name: str, root: Path | None = None) -> Path | None:
    root = root or PACKAGE_ROOT
    parts = name.split(".")[1:]
    if not parts:
        return root / "__init__.py"
    rel = Path(*parts)
    for candidate in (root / rel.with_suffix(".py"), root / rel / "__init__.py"):
        if candidate.is_file():
            return candidate
    return None


# numba's names that compile a function or give one a numba implementation
_COMPILERS = {"njit", "jit", "cfunc", "vectorize", "guvectorize", "overload", "overload_method",
              "overload_attribute", "intrinsic", "register_jitable", "generated_jit"}


def _compiles(path: Path) -> bool:
    """Whether the file uses one of numba's compilers (as a decorator, a call or an import)."""
    return _uses_numba(path, _COMPILERS)


# numba's registrations that act by type, for every function compiled in the process: an
# operator's typing and lowering for a type of refrender's (engine/masks.py's ``&`` on
# masks), a type's data model, a cast. A function handed such a value compiles with them
# though its module need not import the registering one.
_REGISTRATIONS = {"lower_builtin", "infer_global", "register_model", "typeof_impl", "lower_cast", "type_callable",
                  "infer_getattr", "lower_getattr", "lower_getattr_generic", "lower_setattr",
                  "make_attribute_wrapper", "overload_method", "overload_attribute", "infer", "lower_constant",
                  "box", "unbox"}


def _uses_numba(path: Path, names: set[str]) -> bool:
    """Whether the file uses one of numba's ``names`` (imported from numba, or as numba.x.name)."""
    import ast

    for node in ast.walk(ast.parse(path.read_bytes())):
        if isinstance(node, ast.ImportFrom) and (node.module or "").split(".")[0] == "numba":
            if any(a.name in names for a in node.names):
                return True
        elif isinstance(node, ast.Attribute) and node.attr in names:   # numba.njit, numba.a.b
            root = node.value
            while isinstance(root, ast.Attribute):
                root = root.value
            if isinstance(root, ast.Name) and root.id == "numba":
                return True
    return False


def _analyse(root: Path, paths) -> tuple[list[str], list[str], dict[str, list[str]]]:
    """(the files that use a numba compiler, those that register typing or lowering by type
    (_REGISTRATIONS), each file's module-level imports as files), by paths relative to
    ``root``."""
    rel = lambda p: p.relative_to(root).as_posix()   # noqa: E731
    compiling = sorted(rel(p) for p in paths if _compiles(p))
    registering = sorted(rel(p) for p in paths if _uses_numba(p, _REGISTRATIONS))
    imports = {}
    for path in paths:
        deps = {_module_file(m, root) for m in _imported_modules(path, root)}
        imports[rel(path)] = sorted(rel(f) for f in deps if f is not None and f != path)
    return compiling, registering, imports


def _closure(imports: dict[str, list[str]], start: str, registering=()) -> list[str]:
    """``start`` and every file it imports at module level, and the files that register
    typing or lowering by type with theirs, transitively (sorted)."""
    seen, todo = set(), [start, *registering]
    while todo:
        name = todo.pop()
        if name not in seen:
            seen.add(name)
            todo.extend(imports.get(name, ()))
    return sorted(seen)


def compiled_sources() -> list[Path]:
    """Every module that uses a numba compiler and every refrender module it imports at
    module level, transitively (the union of their units' closures; computed afresh)."""
    paths = sorted(PACKAGE_ROOT.rglob("*.py"))
    compiling, registering, imports = _analyse(PACKAGE_ROOT, paths)
    return sorted({PACKAGE_ROOT / f for c in compiling for f in _closure(imports, c, registering)})


ANALYSIS_NAME = "compiled-sources.json"
DIGEST_LEN = 16    # a unit digest's length in file names and records (64 bits)


def _length_prefixed(h, *parts: bytes) -> None:
    for part in parts:
        h.update(len(part).to_bytes(8, "little"))
        h.update(part)


class _Units:
    """The package's files as this process found them: each file's sha256, the files that
    use a numba compiler, those that register typing or lowering by type, and each file's
    module-level imports, and from them each file's unit digest (``digest``)."""

    def __init__(self, root: Path, shas: dict[str, str], compiling: list[str], registering: list[str],
                 imports: dict[str, list[str]]):
        self.root, self.shas, self.compiling, self.registering, self.imports = root, shas, compiling, registering, imports
        self._digests: dict[str, str] = {}

    def closure(self, rel: str) -> list[str]:
        return _closure(self.imports, rel, self.registering)

    def digest(self, rel: str) -> str | None:
        """sha256 of the relative paths and contents (their sha256) of the file and every file
        of its closure; None for a file this process did not find."""
        if rel not in self.shas:
            return None
        if rel not in self._digests:
            h = hashlib.sha256(b"refrender unit 1")
            for name in self.closure(rel):
                _length_prefixed(h, name.encode(), self.shas[name].encode())
            self._digests[rel] = h.hexdigest()
        return self._digests[rel]

    def sources(self) -> list[str]:
        return sorted({f for c in self.compiling for f in self.closure(c)})


def _read_units(root: Path) -> _Units:
    """The package's files read and hashed (milliseconds) and their analysis, kept in
    ``base_dir()/compiled-sources.json`` under a hash of every file's path and contents: the
    analysis depends on nothing but those files, and parsing them all took 0.4 s of every
    command's start (``refrender --help`` included). A record that is missing, unreadable
    or for other files is recomputed and rewritten (atomically; not at all where the folder
    cannot be written)."""
    paths = sorted(root.rglob("*.py"))
    shas = {p.relative_to(root).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest() for p in paths}
    h = hashlib.sha256()
    for rel, sha in shas.items():
        _length_prefixed(h, rel.encode(), sha.encode())
    key = h.hexdigest()
    record = base_dir() / ANALYSIS_NAME
    try:
        saved = json.loads(record.read_text(encoding="utf-8"))
        if saved["key"] == key and set(saved["imports"]) == set(shas):
            compiling, registering = list(saved["compiling"]), list(saved["registering"])
            imports = {k: list(v) for k, v in saved["imports"].items()}
            if all(c in shas for c in compiling + registering) and all(d in shas for v in imports.values() for d in v):
                return _Units(root, shas, compiling, registering, imports)
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        pass
    compiling, registering, imports = _analyse(root, paths)
    try:
        write_cache_file(record, json.dumps({"key": key, "compiling": compiling, "registering": registering,
                                             "imports": imports}))
    except OSError:
        pass
    return _Units(root, shas, compiling, registering, imports)


@lru_cache(maxsize=None)
def _units_of(root: Path, base: str) -> _Units:
    return _read_units(root)


def units() -> _Units:
    """This process's _Units of PACKAGE_ROOT (read once; ``_units_of.cache_clear()`` reads again)."""
    return _units_of(PACKAGE_ROOT, str(base_dir()))


def write_cache_file(path: Path, text: str) -> None:
    """Write one of refrender's cache files: only when its content differs (numba's cache
    keys a generated module on its mtime), creating its folder, and atomically
    (refrender.atomicfile: a temporary file beside it, then os.replace), so that another
    process never reads half of it.
    Raises OSError where it cannot be written."""
    try:
        if path.read_text(encoding="utf-8") == text:
            return
    except (OSError, UnicodeDecodeError):
        pass
    from refrender.atomicfile import write_atomic

    write_atomic(path, text)


def package_digest() -> str:
    """sha256 of every source compiled code can depend on (the union of the units'
    closures: paths and contents): the whole pipeline's version."""
    u = units()
    h = hashlib.sha256(b"refrender sources 2")
    for rel in u.sources():
        _length_prefixed(h, rel.encode(), u.shas[rel].encode())
    return h.hexdigest()


def version() -> str:
    """The name of this version of the compiled sources (package_digest, shortened): what
    ``refrender cache key`` holds, and the record of the units it uses (prune)."""
    return package_digest()[:16]


def unit_digest(py_file: str | os.PathLike) -> str | None:
    """A package file's unit digest (_Units.digest); None for a file outside the package or
    one this process did not find."""
    path = Path(os.path.realpath(py_file))
    u = units()
    if not path.is_relative_to(u.root):
        return None
    return u.digest(path.relative_to(u.root).as_posix())


@lru_cache(maxsize=None)
def _outside_digest(path: str) -> str:
    """For a module outside the package (a test's shaders): sha256 of its contents and of
    the unit digests of the package modules it imports at module level."""
    file = Path(path)
    h = hashlib.sha256(b"refrender outside unit 1")
    _length_prefixed(h, file.read_bytes())
    for name in sorted(_imported_modules(file)):
        dep = _module_file(name)
        if dep is not None:
            _length_prefixed(h, name.encode(), (unit_digest(dep) or "").encode())
    for rel in units().registering:
        _length_prefixed(h, rel.encode(), units().digest(rel).encode())
    return h.hexdigest()


def module_digest(py_file: str | os.PathLike) -> str:
    """What compiled code of the module in ``py_file`` can depend on, as a digest: a package
    module's unit digest, else _outside_digest."""
    return unit_digest(py_file) or _outside_digest(os.path.realpath(py_file))


def current_units() -> frozenset[str]:
    """The unit digests (shortened) of every file of this process's package (not only the
    compiled sources: a module whose functions are compiled by a decorator it imports, a
    shader module, need not be imported by one that uses numba's compilers itself)."""
    u = units()
    return frozenset(u.digest(rel)[:DIGEST_LEN] for rel in u.shas)


LAYOUT = "units"   # the folder under numba/ and kernels/ that holds every version's units


def numba_folder() -> Path:
    """numba's cache folder under base_dir(): one for every version of the sources."""
    return base_dir() / "numba" / LAYOUT


def kernels_dir() -> Path:
    """Where the generated kernel modules go (refrender/raster/engine/specialize.py)."""
    return base_dir() / "kernels" / LAYOUT


# --- generated kernel modules: which units each was made from ------------------------------------

UNITS_MARK = "# refrender units:"   # a generated kernel module's line naming the units it binds


def kernel_units(py_file: Path) -> frozenset[str] | None:
    """The (shortened) unit digests a generated kernel module's line UNITS_MARK names; None
    where the file is missing or has no such line."""
    try:
        with open(py_file, encoding="utf-8") as f:
            head = [f.readline() for _ in range(4)]
    except (OSError, UnicodeDecodeError):
        return None
    for line in head:
        if line.startswith(UNITS_MARK):
            return frozenset(line[len(UNITS_MARK):].split())
    return None


def cached_kernels(prefix: str) -> int:
    """How many generated kernel modules named ``prefix...`` numba's cache folder
    (``NUMBA_CACHE_DIR``) holds an index file of whose units are all this version's: a
    kernel of an older version (its module binds a unit since edited) is not counted."""
    folder = os.environ.get("NUMBA_CACHE_DIR")
    if not folder or not os.path.isdir(folder):
        return 0
    live, kernels, current = current_units(), kernels_dir(), set()
    for index in Path(folder).rglob(f"{prefix}*.nbi"):
        stem = index.name.split(".")[0]
        if stem not in current:
            bound = kernel_units(kernels / f"{stem}.py")
            if bound and bound <= live:
                current.add(stem)
    return len(current)


# --- a bounded cache: the units of the most recently used versions only --------------------------

KEEP_VERSIONS = 4
_VERSION_NAME = re.compile(r"[0-9a-f]{16}")
_FLAT_KERNEL = re.compile(r"\w+_[0-9a-f]{24}\.py")   # kernels/<stem>.py, the layout before versions
# a package function's numba files: <qualname>-<line>.<unit digest>.py<version>....nbi / .<n>.nbc
_ENTRY_UNIT = re.compile(r"-\d+\.([0-9a-f]{%d})\.py\d" % DIGEST_LEN)
RECORDS = "versions"   # numba/units/versions/<version>.json: the units a version uses


def prune(base: Path, current: str, live, keep: int = KEEP_VERSIONS) -> None:
    """Stamp the record of version ``current`` (``numba/units/versions/<current>.json``, the
    unit digests ``live`` it uses) as used now; when it is new, write it and delete what no
    unit of the ``keep`` most recently used versions (this one included) needs: numba's
    files of package functions whose unit digest (in the file name) none of them uses,
    generated kernel modules binding a unit none of them uses and numba's files of kernel
    modules that are gone, older records, and the folders of the layout before units (a
    folder per version, flat kernel files). Names that are not refrender's are left alone;
    errors are ignored (a cache that cannot be tidied still works)."""
    records = base / "numba" / LAYOUT / RECORDS
    mine = records / f"{current}.json"
    try:
        if mine.is_file():
            os.utime(mine)
            return
        write_cache_file(mine, json.dumps(sorted(live)))
        used = sorted(((p.stat().st_mtime, p.name), p) for p in records.glob("*.json")
                      if _VERSION_NAME.fullmatch(p.stem) and p != mine)
    except OSError:
        return
    kept = {str(d) for d in live}
    for _, record in used[::-1][:keep - 1]:
        try:
            kept.update(str(d) for d in json.loads(record.read_text(encoding="utf-8")))
        except (OSError, ValueError, TypeError):
            pass
    for _, record in used[::-1][keep - 1:]:
        _unlink(record)
    _sweep(base, kept)


def _unlink(path: Path) -> None:
    try:
        path.unlink()
    except OSError:
        pass


def _sweep(base: Path, kept: set[str]) -> None:
    numba_units, kernels = base / "numba" / LAYOUT, base / "kernels" / LAYOUT
    for entry in (numba_units / "refrender").rglob("*.nb[ic]"):
        unit = _ENTRY_UNIT.search(entry.name)
        if unit and unit.group(1) not in kept:
            _unlink(entry)
    alive = set()
    for module in kernels.glob("*.py") if kernels.is_dir() else ():
        bound = kernel_units(module)
        if bound is not None and bound <= kept:
            alive.add(module.stem)
        else:
            _unlink(module)
    for entry in (numba_units / "kernels").glob("*.nb[ic]"):
        if entry.name.split(".")[0] not in alive:
            _unlink(entry)
    for root in (base / "numba", base / "kernels"):   # the layout before units
        try:
            entries = list(root.iterdir())
        except OSError:
            continue
        for entry in entries:
            if _VERSION_NAME.fullmatch(entry.name) and entry.is_dir():
                shutil.rmtree(entry, ignore_errors=True)
            elif root.name == "kernels" and _FLAT_KERNEL.fullmatch(entry.name) and entry.is_file():
                _unlink(entry)


SET_MARK = "REFRENDER_SET_NUMBA_CACHE_DIR"   # NUMBA_CACHE_DIR's value where refrender set it
_configured: str | None = None                # the NUMBA_CACHE_DIR configure() chose


def users_numba_cache_dir() -> str | None:
    """``NUMBA_CACHE_DIR`` where the user set it (not refrender, here or in a parent)."""
    given = os.environ.get("NUMBA_CACHE_DIR")
    if given and given != os.environ.get(SET_MARK) and given != _configured:
        return given
    return None


def configure() -> None:
    """Name numba's cache folder (unless the user did), keep the cache bounded (prune),
    lock its files and find them by relative path and content (always)."""
    global _configured
    _adapt_when_imported()
    if users_numba_cache_dir():
        return
    prune(base_dir(), version(), current_units())
    folder = str(numba_folder())
    _configured = os.environ["NUMBA_CACHE_DIR"] = os.environ[SET_MARK] = folder
    config = sys.modules.get("numba.core.config")
    if config is not None:  # numba was imported first: tell it too
        config.CACHE_DIR = folder


# --- numba's cache files, one writer at a time (see the module docstring) -------------------

LOCK_NAME = "refrender.lock"


@contextmanager
def _held(folder: str, exclusive: bool):
    """An flock on ``folder/refrender.lock`` for the block; none where the folder does not
    exist or cannot be written (nothing can be saved there either) or without fcntl."""
    try:
        import fcntl
    except ImportError:
        yield
        return
    try:
        f = open(os.path.join(folder, LOCK_NAME), "ab")
    except OSError:
        yield
        return
    with f:   # closing the file releases the lock
        fcntl.flock(f.fileno(), fcntl.LOCK_EX if exclusive else fcntl.LOCK_SH)
        yield


def lock_index_files(caching) -> None:
    """Make ``caching.IndexDataCacheFile``'s save, load and flush hold the folder's lock
    (``caching`` is numba.core.caching). Idempotent."""
    cls = caching.IndexDataCacheFile
    if getattr(cls, "_refrender_locked", False):
        return
    save, load, flush = cls.save, cls.load, cls.flush

    def locked_save(self, key, data):
        with _held(self._cache_path, exclusive=True):
            return save(self, key, data)

    def locked_load(self, key):
        with _held(self._cache_path, exclusive=False):
            return load(self, key)

    def locked_flush(self):
        with _held(self._cache_path, exclusive=True):
            return flush(self)

    cls.save, cls.load, cls.flush = locked_save, locked_load, locked_flush
    cls._refrender_locked = True


# --- a cache that can move: entries found by relative path and content (module docstring) ------

@lru_cache(maxsize=None)
def _content_stamp(path: str, mtime_ns: int, size: int) -> str:
    """sha256 of a file's contents (remembered for as long as its mtime and size stay)."""
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def relocatable_subpath(py_file: str) -> str | None:
    """Where in refrender's numba folder a module's cache goes: ``refrender/<folder relative
    to the package>`` for a package module, ``kernels`` for a generated kernel module of
    this version; None for any other file, or where refrender did not name the folder."""
    from numba.core import config

    if _configured is None or config.CACHE_DIR != _configured:
        return None
    path = Path(os.path.realpath(py_file)).parent
    if path == Path(os.path.realpath(kernels_dir())):
        return "kernels"
    if path.is_relative_to(PACKAGE_ROOT):
        return Path("refrender", path.relative_to(PACKAGE_ROOT)).as_posix()
    return None


def _locator_class(caching):
    """RelocatableLocator, built on numba.core.caching's locator base (numba is imported by now)."""

    class RelocatableLocator(caching._CacheLocator):
        """A package or generated kernel module's cache, filed by relative path and stamped by content."""

        def __init__(self, py_func, py_file, subpath):
            self._py_file = py_file
            self._lineno = py_func.__code__.co_firstlineno
            self._cache_path = os.path.join(_configured, *subpath.split("/"))
            self._subpath = subpath

        def get_cache_path(self):
            return self._cache_path

        def get_source_stamp(self):
            """A package module's unit digest: its contents and those of every module it
            imports, so that an edit of a callee's module invalidates the caller's entries
            too; a generated kernel module's contents (its name hashes its units)."""
            digest = None if self._subpath == "kernels" else unit_digest(self._py_file)
            if digest is None:
                st = os.stat(self._py_file)
                digest = _content_stamp(self._py_file, st.st_mtime_ns, st.st_size)
            return digest

        def get_disambiguator(self):
            """The line, and the stamp (shortened): each version of a unit has index and data
            files of its own, so that versions in use side by side (two branches, a test's
            edited copy) do not overwrite each other's, and prune can tell them apart."""
            return f"{self._lineno}.{self.get_source_stamp()[:DIGEST_LEN]}"

        @classmethod
        def from_function(cls, py_func, py_file):
            subpath = relocatable_subpath(py_file) if os.path.isfile(py_file) else None
            if subpath is None:
                return None
            self = cls(py_func, py_file, subpath)
            try:
                self.ensure_cache_path()
            except OSError:   # cannot write there: numba's next locator decides
                return None
            return self

    return RelocatableLocator


def install_locator(caching) -> None:
    """Put RelocatableLocator first among numba's cache locators (``caching`` is
    numba.core.caching; the class holding them is CacheImpl, or _CacheImpl in older numba).
    Idempotent. A numba with neither, or without _CacheLocator, keeps its own locators: a
    moved cache is then compiled again, and nothing else changes."""
    impl = getattr(caching, "CacheImpl", None) or getattr(caching, "_CacheImpl", None)
    classes = getattr(impl, "_locator_classes", None)
    if not isinstance(classes, list) or not hasattr(caching, "_CacheLocator"):
        return
    if not any(getattr(c, "__name__", "") == "RelocatableLocator" for c in classes):
        classes.insert(0, _locator_class(caching))


def _adapt(caching) -> None:
    lock_index_files(caching)
    install_locator(caching)


class _AdaptingLoader(importlib.abc.Loader):
    """numba.core.caching's own loader, then _adapt on the new module."""

    def __init__(self, loader):
        self.loader = loader

    def create_module(self, spec):
        return self.loader.create_module(spec)

    def exec_module(self, module):
        self.loader.exec_module(module)
        _adapt(module)


class _AdaptOnImport(importlib.abc.MetaPathFinder):
    """Finds numba.core.caching as the path finder does, with _AdaptingLoader around its loader."""

    def find_spec(self, name, path=None, target=None):
        if name != "numba.core.caching":
            return None
        spec = importlib.machinery.PathFinder.find_spec(name, path)
        if spec is not None and spec.loader is not None:
            spec.loader = _AdaptingLoader(spec.loader)
        return spec


def _adapt_when_imported() -> None:
    caching = sys.modules.get("numba.core.caching")
    if caching is not None:
        _adapt(caching)
    elif not any(isinstance(f, _AdaptOnImport) for f in sys.meta_path):
        sys.meta_path.insert(0, _AdaptOnImport())
