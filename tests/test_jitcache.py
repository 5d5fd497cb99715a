"""The numba cache's folder is named after every source compiled code can depend on, and
holds a bounded number of versions (refrender/jitcache.py): expected sets written by hand."""

import json
import os
import time
from pathlib import Path

import pytest

from refrender import jitcache


def _tree(root: Path, files: dict) -> None:
    for name, text in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)


def test_the_digest_follows_module_level_imports_from_compiling_modules(tmp_path, monkeypatch):
    _tree(tmp_path, {
        "__init__.py": "",
        "kernel.py": "from numba import njit\nfrom refrender.consts import K\n"
                     "def later():\n    from refrender import lazy\n",
        "consts.py": "from refrender.pkg import deep\nK = 1\n",
        "pkg/__init__.py": "",
        "pkg/deep.py": "from . import sibling\n",
        "pkg/sibling.py": "",
        "lazy.py": "",                                 # imported inside a function only
        "command.py": "import numba\nprint(numba.__version__)\nfrom refrender import kernel\n",
        "overloads.py": "import numba\n@numba.extending.overload(len)\ndef f(x):\n    pass\n",
    })
    monkeypatch.setattr(jitcache, "PACKAGE_ROOT", tmp_path)
    got = {p.relative_to(tmp_path).as_posix() for p in jitcache.compiled_sources()}
    assert got == {"__init__.py", "kernel.py", "consts.py", "pkg/__init__.py", "pkg/deep.py",
                   "pkg/sibling.py", "overloads.py"}


def test_the_shipped_package_keys_the_pipeline_and_not_the_commands():
    names = {p.relative_to(jitcache.PACKAGE_ROOT).as_posix() for p in jitcache.compiled_sources()}
    assert {"raster/tiles.py", "raster/constants.py", "raster/engine/masks.py",
            "scene/shaders/final.py", "scene/shaders/glsl.py"} <= names
    assert not any(n.startswith("commands/") for n in names)
    assert "cli.py" not in names and "progress.py" not in names



def test_the_analysis_is_remembered_for_exactly_the_same_files(tmp_path, monkeypatch):
    """package_digest keeps compiled_sources' result under a hash of every package file: a
    record is used for the same files only; an edit anywhere, or a damaged record, recomputes."""
    root = tmp_path / "pkg"
    _tree(root, {"__init__.py": "", "kernel.py": "from numba import njit\nfrom refrender import consts\n",
                 "consts.py": "K = 1\n", "command.py": "from refrender import kernel\n"})
    monkeypatch.setattr(jitcache, "PACKAGE_ROOT", root)
    monkeypatch.setenv("REFRENDER_CACHE_DIR", str(tmp_path / "cache"))
    record = tmp_path / "cache" / jitcache.ANALYSIS_NAME

    def digest():
        jitcache.package_digest.cache_clear()
        return jitcache.package_digest()

    try:
        first = digest()
        assert json.loads(record.read_text())["sources"] == ["__init__.py", "consts.py", "kernel.py"]
        saved = json.loads(record.read_text())
        record.write_text(json.dumps(dict(saved, sources=["kernel.py"])))
        assert digest() != first                              # the record is what is used
        (root / "command.py").write_text("from refrender import kernel  # edited\n")
        assert digest() == first                              # other files: computed again
        assert json.loads(record.read_text())["key"] != saved["key"]
        record.write_text("{not json")
        assert digest() == first
        (root / "consts.py").write_text("K = 2\n")
        assert digest() != first
    finally:
        monkeypatch.undo()
        jitcache.package_digest.cache_clear()



def test_a_cache_file_is_written_whole_and_only_when_it_changes(tmp_path):
    path = tmp_path / "new" / "k.py"
    jitcache.write_cache_file(path, "a = 1\n")
    os.utime(path, (1000, 1000))
    jitcache.write_cache_file(path, "a = 1\n")                 # the same: mtime kept (numba keys on it)
    assert path.stat().st_mtime == 1000
    jitcache.write_cache_file(path, "a = 2\n")
    assert path.read_text() == "a = 2\n" and path.stat().st_mtime > 1000
    assert [p.name for p in path.parent.iterdir()] == ["k.py"]  # no temporary file left


# --- two processes saving to one numba cache (refrender.jitcache.lock_index_files) ----------

SAVER = """
import sys
import refrender                      # installs the lock before numba's caching is imported
from numba.core.caching import IndexDataCacheFile
folder, worker, count = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
index = IndexDataCacheFile(cache_path=folder, filename_base="f", source_stamp=(1.0, 2))
for i in range(count):
    index.save((worker, i), ("data", worker, i))
"""


def test_processes_saving_at_once_keep_every_entry_with_its_own_data(tmp_path):
    """numba's save reads the index, takes the first free data file number and writes both:
    unlocked, four processes saving 150 signatures each lost about a quarter of the entries
    and left about 130 naming another signature's data (numba issue #4807). Locked: all 600,
    each with its own data."""
    import subprocess
    import sys

    workers, count = 4, 150
    procs = [subprocess.Popen([sys.executable, "-c", SAVER, str(tmp_path), str(w), str(count)])
             for w in range(workers)]
    assert all(p.wait(timeout=120) == 0 for p in procs)
    from numba.core.caching import IndexDataCacheFile

    index = IndexDataCacheFile(cache_path=str(tmp_path), filename_base="f", source_stamp=(1.0, 2))
    entries = index._load_index()
    assert set(entries) == {(w, i) for w in range(workers) for i in range(count)}
    assert all(index.load(key) == ("data", *key) for key in entries)


def test_the_lock_is_installed_whichever_is_imported_first():
    import subprocess
    import sys

    check = "from numba.core.caching import IndexDataCacheFile as I; assert I._refrender_locked"
    for first in ("import refrender; import numba", "import numba.core.caching; import refrender"):
        subprocess.run([sys.executable, "-c", f"{first}; {check}"], check=True)


# --- a cache that moves (refrender.jitcache.RelocatableLocator) -----------------------------

RELOCATED = """
import importlib.util, os, sys
from pathlib import Path
if os.environ.get("FAKE_HOST_CPU"):        # another CPU model, as numba asks llvmlite for it
    import llvmlite.binding
    llvmlite.binding.get_host_cpu_name = lambda: os.environ["FAKE_HOST_CPU"]
import refrender
from refrender import jitcache
jitcache.PACKAGE_ROOT = Path(sys.argv[1]).resolve()   # this test's one-module package
spec = importlib.util.spec_from_file_location("relocated", jitcache.PACKAGE_ROOT / "sub" / "mod.py")
mod = sys.modules["relocated"] = importlib.util.module_from_spec(spec)
spec.loader.exec_module(mod)
value = mod.f(1)
print(value, sum(mod.f.stats.cache_hits.values()), os.environ["NUMBA_CACHE_DIR"])
"""


MODULE = {"sub/mod.py": "from numba import njit\n\n\n@njit(cache=True)\ndef f(x):\n    return x + 1\n"}


def run(package, cache, **env):
    """RELOCATED in a process of its own, with NUMBA_CACHE_DIR as a refrender parent leaves it:
    (f(1), cache hits, its NUMBA_CACHE_DIR)."""
    import subprocess
    import sys

    env = dict(os.environ, REFRENDER_CACHE_DIR=str(cache), NUMBA_CACHE_DIR="/parent/numba/0",
               **{jitcache.SET_MARK: "/parent/numba/0"}, **env)
    for name in ("NUMBA_CPU_NAME", "NUMBA_CPU_FEATURES", "FAKE_HOST_CPU"):
        if not env.get(name):
            env.pop(name, None)
    out = subprocess.run([sys.executable, "-c", RELOCATED, str(package)], env=env, capture_output=True,
                         text=True, check=True).stdout.split()
    return int(out[0]), int(out[1]), out[2]


def test_a_cache_copied_beside_a_copied_package_is_used_and_checked_by_content(tmp_path):
    """A module's cache is filed by its folder relative to the package and stamped by its
    contents: a copy of the package at another path with new mtimes loads what the first
    compiled (numba's own locator, keyed by the absolute folder, would compile again), and
    an edit that keeps the size and the mtime is still seen. A NUMBA_CACHE_DIR inherited
    from a refrender parent is named again from the child's own REFRENDER_CACHE_DIR."""
    import shutil

    def copy(src, dst):   # fresh mtimes, as a clone and cp -r give
        shutil.copytree(src, dst, copy_function=shutil.copyfile)

    _tree(tmp_path / "a", MODULE)
    value, hits, folder = run(tmp_path / "a", tmp_path / "cache-a")
    assert (value, hits) == (2, 0) and folder.startswith(str(tmp_path / "cache-a" / "numba"))
    assert [p.name.split("-")[0] for p in Path(folder, "refrender", "sub").glob("*.nbi")] == ["mod.f"]
    copy(tmp_path / "a", tmp_path / "b")
    copy(tmp_path / "cache-a", tmp_path / "cache-b")
    moved = tmp_path / "b" / "sub" / "mod.py"
    os.utime(moved, (1000, 1000))
    assert run(tmp_path / "b", tmp_path / "cache-b")[:2] == (2, 1)           # loaded, not compiled
    moved.write_text(moved.read_text().replace("x + 1", "x + 2"))           # same size
    os.utime(moved, (1000, 1000))                                           # same mtime
    assert run(tmp_path / "b", tmp_path / "cache-b")[:2] == (3, 0)           # compiled again


def test_a_generic_cache_is_used_on_another_cpu_model_and_a_hosts_is_not(tmp_path):
    """NUMBA_CPU_NAME=generic (numba's own setting; its features are then none) compiles for
    any CPU of the architecture: numba keys an entry on the CPU name and features it compiled
    for, so a cache built so on one runner is loaded on a runner of another model, where a
    host cache names its CPU and misses. (Another model: the CPU name llvmlite gives numba
    faked, to one LLVM can compile for here.)"""
    import llvmlite.binding as ll

    if not ll.get_process_triple().startswith("x86_64"):
        pytest.skip("the other CPU model is an x86-64 one")
    other = "skylake" if ll.get_host_cpu_name() == "haswell" else "haswell"
    _tree(tmp_path / "a", MODULE)
    cache = tmp_path / "cache"
    assert run(tmp_path / "a", cache, NUMBA_CPU_NAME="generic")[:2] == (2, 0)
    assert run(tmp_path / "a", cache, NUMBA_CPU_NAME="generic", FAKE_HOST_CPU=other)[:2] == (2, 1)
    assert run(tmp_path / "a", cache)[:2] == (2, 0)                              # the host's own
    assert run(tmp_path / "a", cache)[:2] == (2, 1)
    assert run(tmp_path / "a", cache, FAKE_HOST_CPU=other)[:2] == (2, 0)       # not another's


def test_the_locator_is_installed_once_and_not_at_all_on_a_numba_without_its_hooks():
    import types

    from numba.core import caching

    jitcache.install_locator(caching)
    names = [c.__name__ for c in caching.CacheImpl._locator_classes]
    assert names[0] == "RelocatableLocator" and names.count("RelocatableLocator") == 1
    jitcache.install_locator(types.SimpleNamespace())                     # another numba: left alone
    jitcache.install_locator(types.SimpleNamespace(_CacheImpl=types.SimpleNamespace(_locator_classes=[])))


# --- a bounded cache (refrender.jitcache.prune) ------------------------------------------------

def _version(i: int) -> str:
    return f"{i:016x}"


def _versions(base: Path, count: int, kernels: bool = True) -> None:
    """numba/<v> (and kernels/<v>) for v = 0..count-1, version i last used at time 1000 + i."""
    for i in range(count):
        for root in ("numba", "kernels") if kernels else ("numba",):
            folder = base / root / _version(i)
            folder.mkdir(parents=True)
            (folder / "entry").write_text("x")
        os.utime(base / "numba" / _version(i), (1000 + i, 1000 + i))


def test_a_new_version_keeps_the_three_most_recently_used_before_it(tmp_path):
    _versions(tmp_path, 6)
    (tmp_path / "kernels" / _version(99)).mkdir()                        # no numba folder
    (tmp_path / "kernels" / f"run_tiles_{'a' * 24}.py").write_text("")    # the flat layout
    (tmp_path / "numba" / "notes").mkdir()                               # not a version: kept
    (tmp_path / "kernels" / "README.txt").write_text("")
    new = "f" * 16
    jitcache.prune(tmp_path, new, keep=4)
    assert sorted(p.name for p in (tmp_path / "numba").iterdir()) == sorted(
        [_version(3), _version(4), _version(5), new, "notes"])
    assert sorted(p.name for p in (tmp_path / "kernels").iterdir()) == sorted(
        [_version(3), _version(4), _version(5), "README.txt"])


def test_the_order_is_last_use_not_name(tmp_path):
    _versions(tmp_path, 3)
    os.utime(tmp_path / "numba" / _version(0), (5000, 5000))   # the oldest name, used last
    jitcache.prune(tmp_path, "f" * 16, keep=2)
    assert sorted(p.name for p in (tmp_path / "numba").iterdir()) == [_version(0), "f" * 16]


def test_a_known_version_is_stamped_and_nothing_is_deleted(tmp_path):
    _versions(tmp_path, 6)
    before = time.time()
    jitcache.prune(tmp_path, _version(0), keep=2)
    assert len(list((tmp_path / "numba").iterdir())) == 6
    assert len(list((tmp_path / "kernels").iterdir())) == 6
    assert (tmp_path / "numba" / _version(0)).stat().st_mtime >= before - 1


def test_configure_names_and_prunes_the_cache_under_refrender_cache_dir(tmp_path, monkeypatch):
    import numba.core.config

    _versions(tmp_path, jitcache.KEEP_VERSIONS + 2)
    monkeypatch.setenv("REFRENDER_CACHE_DIR", str(tmp_path))
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    monkeypatch.setattr(numba.core.config, "CACHE_DIR", numba.core.config.CACHE_DIR)
    monkeypatch.setattr(jitcache, "_configured", jitcache._configured)
    monkeypatch.setenv(jitcache.SET_MARK, os.environ.get(jitcache.SET_MARK, ""))
    jitcache.configure()
    mine = tmp_path / "numba" / jitcache.version()
    assert os.environ["NUMBA_CACHE_DIR"] == str(mine) == numba.core.config.CACHE_DIR
    assert mine.is_dir() and len(list((tmp_path / "numba").iterdir())) == jitcache.KEEP_VERSIONS


def test_a_numba_cache_dir_of_the_users_own_is_not_pruned(tmp_path, monkeypatch):
    _versions(tmp_path, 6)
    monkeypatch.setenv("REFRENDER_CACHE_DIR", str(tmp_path))
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "mine"))
    jitcache.configure()
    assert len(list((tmp_path / "numba").iterdir())) == 6
