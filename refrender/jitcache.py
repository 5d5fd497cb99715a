"""Where numba's on-disk cache lives, so that a cached kernel is never stale.

numba's cache checks only the source file a function is defined in: a cached
function that calls one in another file, or reads a constant imported from one,
keeps the old callee or value after that file changes. refrender therefore
points numba's cache (``NUMBA_CACHE_DIR``) at a folder named after a hash of the
source files compiled code can depend on: every module that uses one of numba's
compilers (njit, overload, ...), and every refrender module those import at module level, transitively (found from
their import statements; an import inside a function binds no global that
compiled code could read). An edit to one of them selects a fresh, empty cache, and compiled
code from one version is never mixed with another's; an edit to a module no
compiled code can see (the commands, the CLI, the web pages, the golden report and
summary pages) leaves the cache warm. (The golden harness's store, manifest and
comparisons are in: its fuzzy comparison is a numba kernel, and importing it runs the
package's ``__init__``, which imports them; likewise the port's run and variants.)
The folder is ``$REFRENDER_CACHE_DIR/numba/<hash>`` (default
``~/.cache/refrender``), and the modules refrender generates for numba to cache
(refrender/raster/engine/specialize.py) go to ``kernels/<hash>`` beside it. A
``NUMBA_CACHE_DIR`` set by the user is left alone.

Every edit of those sources would leave another 20-50 MB version behind, so the cache
is bounded: each run stamps its version's folder (its mtime), and the first run of a new
version deletes all but the ``KEEP_VERSIONS`` most recently used versions (``prune``).
A process still running an older version loses nothing it has loaded; numba recreates
the folder if it saves again.

This runs when ``refrender`` is imported, before any numba function of it is
defined. Finding those modules means parsing every file of the package (0.4 s); the
result is kept in ``compiled-sources.json`` beside the cache folders, under a hash of
every package file's path and contents, so a command's start reads and hashes the files
(milliseconds) and parses them again only after an edit.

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
source file's (mtime, size) differs, as every fresh checkout's does. So in refrender's own
versioned folder ``RelocatableLocator`` (put first among numba's locators, with the lock)
files each package module's cache under ``refrender/<its folder relative to the package>``
and every generated kernel module's under ``kernels``, and stamps a module by the sha256 of
its contents (tests/test_cache_restore.py restores a cache into another clone). A cached
kernel still cannot be stale: the version folder is named after the relative paths and the
contents of every source compiled code can depend on, so two trees that find the same
folder hold the same compiled sources wherever they lie; a module's stamp is its content;
a generated kernel module's name hashes its source, that digest and its shaders' files;
numba's index key still holds the signature, the target (triple, CPU name and features)
and the function's bytecode, and the index's name the Python version; and no compiled code
depends on where the files lie. Files of no such module (a test's kernels, a scratch kernel
module) and a ``NUMBA_CACHE_DIR`` of the user's keep numba's own locator. What else the
machine code depends on (Python, numba, llvmlite, NumPy, the CPU) is ``refrender cache
key``, a CI cache's key (refrender/commands/cache.py, docs/golden.md).

A ``NUMBA_CACHE_DIR`` that refrender itself set, in this process or a parent's (the
compile helper, Dask workers, a test's subprocess), is told apart from a user's by
``REFRENDER_SET_NUMBA_CACHE_DIR`` holding the same path: a child names its folder again
from its own ``REFRENDER_CACHE_DIR`` and sources, and keeps the relocatable layout.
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


def _imported_modules(path: Path) -> set[str]:
    """The refrender modules a file imports at module level (``import refrender.x``, ``from
    refrender.x import y`` and ``from refrender.x import submodule``, relative imports
    resolved), as dotted names."""
    import ast

    here = ["refrender", *path.relative_to(PACKAGE_ROOT).with_suffix("").parts]
    found = set()
    for node in _module_level(ast.parse(path.read_bytes())):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(here[:-node.level] + ([base] if base else []))
            found.add(base)
            found.update(f"{base}.{a.name}" for a in node.names)
    return {m for m in found if m == "refrender" or m.startswith("refrender.")}


def _module_file(name: str) -> Path | None:
    parts = name.split(".")[1:]
    if not parts:
        return PACKAGE_ROOT / "__init__.py"
    rel = Path(*parts)
    for candidate in (PACKAGE_ROOT / rel.with_suffix(".py"), PACKAGE_ROOT / rel / "__init__.py"):
        if candidate.is_file():
            return candidate
    return None


# numba's names that compile a function or give one a numba implementation
_COMPILERS = {"njit", "jit", "cfunc", "vectorize", "guvectorize", "overload", "overload_method",
              "overload_attribute", "intrinsic", "register_jitable", "generated_jit"}


def _compiles(path: Path) -> bool:
    """Whether the file uses one of numba's compilers (as a decorator, a call or an import)."""
    import ast

    for node in ast.walk(ast.parse(path.read_bytes())):
        if isinstance(node, ast.ImportFrom) and (node.module or "").split(".")[0] == "numba":
            if any(a.name in _COMPILERS for a in node.names):
                return True
        elif isinstance(node, ast.Attribute) and node.attr in _COMPILERS:   # numba.njit, numba.a.b
            root = node.value
            while isinstance(root, ast.Attribute):
                root = root.value
            if isinstance(root, ast.Name) and root.id == "numba":
                return True
    return False


def compiled_sources() -> list[Path]:
    """Every module that uses a numba compiler and every refrender module it imports,
    transitively, with the packages' __init__ files on the way (importing a.b.c runs a and
    a.b first)."""
    todo = [p for p in PACKAGE_ROOT.rglob("*.py") if _compiles(p)]
    seen: set[Path] = set()
    while todo:
        path = todo.pop()
        if path in seen:
            continue
        seen.add(path)
        for name in _imported_modules(path):
            parts = name.split(".")
            for k in range(1, len(parts) + 1):
                f = _module_file(".".join(parts[:k]))
                if f is not None and f not in seen:
                    todo.append(f)
    return sorted(seen)


ANALYSIS_NAME = "compiled-sources.json"


def _package_files() -> dict[Path, bytes]:
    return {path: path.read_bytes() for path in sorted(PACKAGE_ROOT.rglob("*.py"))}


def _files_key(files: dict[Path, bytes]) -> str:
    """sha256 of every package file's path and contents, each length-prefixed."""
    h = hashlib.sha256()
    for path, data in files.items():
        for part in (path.relative_to(PACKAGE_ROOT).as_posix().encode(), data):
            h.update(len(part).to_bytes(8, "little"))
            h.update(part)
    return h.hexdigest()


def _remembered_compiled_sources(files: dict[Path, bytes]) -> list[Path]:
    """compiled_sources(), kept in ``base_dir()/compiled-sources.json`` under _files_key: the
    result depends on nothing but those files, and parsing them all took 0.4 s of every
    command's start (``refrender --help`` included), where reading and hashing them takes
    a few milliseconds. A record that is missing, unreadable or for other files is
    recomputed and rewritten (atomically; not at all where the folder cannot be written)."""
    key = _files_key(files)
    record = base_dir() / ANALYSIS_NAME
    try:
        saved = json.loads(record.read_text(encoding="utf-8"))
        if saved["key"] == key:
            paths = [PACKAGE_ROOT / rel for rel in saved["sources"]]
            if all(path in files for path in paths):
                return paths
    except (OSError, ValueError, KeyError, TypeError):
        pass
    paths = compiled_sources()
    try:
        write_cache_file(record, json.dumps({"key": key, "sources": [p.relative_to(PACKAGE_ROOT).as_posix()
                                                                      for p in paths]}))
    except OSError:
        pass
    return paths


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


@lru_cache(maxsize=None)
def package_digest() -> str:
    """sha256 of the sources compiled code can depend on (compiled_sources: paths and contents)."""
    files = _package_files()
    h = hashlib.sha256()
    for path in _remembered_compiled_sources(files):
        h.update(str(path.relative_to(PACKAGE_ROOT)).encode())
        h.update(files[path])
    return h.hexdigest()


def version() -> str:
    """The cache's name for this version of the compiled sources (package_digest, shortened)."""
    return package_digest()[:16]


def kernels_dir() -> Path:
    """Where this version's generated kernel modules go (refrender/raster/engine/specialize.py)."""
    return base_dir() / "kernels" / version()


# --- a bounded cache: the most recently used versions only ------------------------------------

KEEP_VERSIONS = 4
_VERSION_NAME = re.compile(r"[0-9a-f]{16}")
_FLAT_KERNEL = re.compile(r"\w+_[0-9a-f]{24}\.py")   # kernels/<stem>.py, the layout before versions


def prune(base: Path, current: str, keep: int = KEEP_VERSIONS) -> None:
    """Stamp ``base/numba/current`` as used now; when it is new, delete the versions
    (``numba/<v>`` and ``kernels/<v>``) beyond the ``keep`` most recently used, counting the
    current one, kernel folders whose version has no numba folder, and flat kernel files of
    the older layout. Names that are not a version's are left alone; errors are ignored
    (a cache that cannot be tidied still works)."""
    numba_root, kernels_root = base / "numba", base / "kernels"
    mine = numba_root / current
    try:
        if mine.is_dir():
            os.utime(mine)
            return
        mine.mkdir(parents=True, exist_ok=True)
        used = []
        for entry in numba_root.iterdir():
            if entry.name != current and _VERSION_NAME.fullmatch(entry.name) and entry.is_dir():
                used.append((entry.stat().st_mtime, entry.name))
    except OSError:
        return
    for _, name in sorted(used, reverse=True)[keep - 1:]:
        shutil.rmtree(numba_root / name, ignore_errors=True)
    try:
        entries = list(kernels_root.iterdir())
    except OSError:
        return
    for entry in entries:
        if _VERSION_NAME.fullmatch(entry.name) and entry.name != current:
            if not (numba_root / entry.name).is_dir():
                shutil.rmtree(entry, ignore_errors=True)
        elif _FLAT_KERNEL.fullmatch(entry.name) and entry.is_file():
            try:
                entry.unlink()
            except OSError:
                pass


SET_MARK = "REFRENDER_SET_NUMBA_CACHE_DIR"   # NUMBA_CACHE_DIR's value where refrender set it
_configured: str | None = None                # the NUMBA_CACHE_DIR configure() chose


def numba_folder() -> Path:
    """This version's numba cache folder under base_dir()."""
    return base_dir() / "numba" / version()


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
    prune(base_dir(), version())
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

        def get_cache_path(self):
            return self._cache_path

        def get_source_stamp(self):
            st = os.stat(self._py_file)
            return _content_stamp(self._py_file, st.st_mtime_ns, st.st_size)

        def get_disambiguator(self):
            return str(self._lineno)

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
