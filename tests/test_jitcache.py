"""numba's cache is kept per unit (refrender/jitcache.py): each module's entries are stamped
with a digest of its source and of every module it imports, generated kernels are named
after the units they bind, and the folder keeps the units of a bounded number of versions.
Expected sets written by hand."""

import json
import os
import shutil
import time
from pathlib import Path

import pytest

from refrender import jitcache


def _tree(root: Path, files: dict) -> None:
    for name, text in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)


def test_the_sources_follow_module_level_imports_from_compiling_modules(tmp_path, monkeypatch):
    """A package's __init__ is followed where a name it defines is imported from it, not
    where one of its submodules is (Python binds the package's attribute of a submodule's
    name to the submodule: test_no_package_rebinds_a_submodules_name)."""
    _tree(tmp_path, {
        "__init__.py": "",
        "kernel.py": "from numba import njit\nfrom refrender.consts import K\n"
                     "def later():\n    from refrender import lazy\n",
        "consts.py": "from refrender.pkg import deep\nK = 1\n",
        "pkg/__init__.py": "THING = 2\n",
        "pkg/deep.py": "from . import sibling\n",
        "pkg/sibling.py": "",
        "lazy.py": "",                                 # imported inside a function only
        "command.py": "import numba\nprint(numba.__version__)\nfrom refrender import kernel\n",
        "overloads.py": "import numba\n@numba.extending.overload(len)\ndef f(x):\n    pass\n",
        "user.py": "from numba import njit\nfrom refrender.pkg import THING\n",
    })
    monkeypatch.setattr(jitcache, "PACKAGE_ROOT", tmp_path)
    got = {p.relative_to(tmp_path).as_posix() for p in jitcache.compiled_sources()}
    assert got == {"kernel.py", "consts.py", "pkg/deep.py", "pkg/sibling.py", "overloads.py", "user.py",
                   "pkg/__init__.py"}


def test_the_shipped_package_keys_the_pipeline_and_not_the_commands():
    names = {p.relative_to(jitcache.PACKAGE_ROOT).as_posix() for p in jitcache.compiled_sources()}
    assert {"raster/tiles.py", "raster/constants.py", "raster/engine/masks.py",
            "scene/shaders/final.py", "scene/shaders/glsl.py"} <= names
    assert not any(n.startswith("commands/") for n in names)
    assert "cli.py" not in names and "progress.py" not in names


def test_no_package_rebinds_a_submodules_name():
    """The units follow ``from refrender.raster import constants`` to raster/constants.py and
    not to raster/__init__.py (which imports most of the raster): sound only while every
    package's attribute of a submodule's name is that submodule (or unset), which an
    __init__ could break by binding the name to something else."""
    import importlib
    import types

    root = jitcache.PACKAGE_ROOT
    packages = sorted({(root / rel).parent for rel in jitcache.units().sources()} - {root})
    assert packages
    for folder in packages:
        name = ".".join(["refrender", *folder.relative_to(root).parts])
        package = importlib.import_module(name)
        for sub in sorted(p.stem if p.suffix == ".py" else p.name for p in folder.iterdir()
                          if (p.suffix == ".py" and p.stem != "__init__") or (p / "__init__.py").is_file()):
            value = getattr(package, sub, None)
            assert value is None or (isinstance(value, types.ModuleType) and value.__name__ == f"{name}.{sub}"), \
                f"{name}.{sub}"


def test_the_analysis_is_remembered_for_exactly_the_same_files(tmp_path, monkeypatch):
    """The units' analysis is kept under a hash of every package file: a record is used for
    the same files only; an edit anywhere, or a damaged record, recomputes."""
    root = tmp_path / "pkg"
    _tree(root, {"__init__.py": "", "kernel.py": "from numba import njit\nfrom refrender import consts\n",
                 "consts.py": "K = 1\n", "command.py": "from refrender import kernel\n"})
    monkeypatch.setattr(jitcache, "PACKAGE_ROOT", root)
    monkeypatch.setenv("REFRENDER_CACHE_DIR", str(tmp_path / "cache"))
    record = tmp_path / "cache" / jitcache.ANALYSIS_NAME

    def digest():
        jitcache._units_of.cache_clear()
        return jitcache.package_digest()

    try:
        first = digest()
        saved = json.loads(record.read_text())
        assert saved["compiling"] == ["kernel.py"] and saved["imports"]["kernel.py"] == ["consts.py"]
        assert saved["registering"] == []
        assert jitcache.units().sources() == ["consts.py", "kernel.py"]
        record.write_text(json.dumps(dict(saved, imports=dict(saved["imports"], **{"kernel.py": []}))))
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
        jitcache._units_of.cache_clear()


# --- units: each module's digest covers what it imports, and nothing else ---------------------

UNITS = {
    "__init__.py": "",
    "shared.py": "from numba import njit\n\n\n@njit(cache=True)\ndef base(x):\n    return x + 1\n",
    "callee.py": "from numba import njit\nfrom refrender.shared import base\n\n\n"
                 "@njit(cache=True)\ndef g(x):\n    return base(x) * 2\n",
    "shade_a.py": "from numba import njit\nfrom refrender.callee import g\nA = 3\n\n\n"
                  "@njit(cache=True)\ndef shade(x):\n    return g(x) + A\n",
    "shade_b.py": "from numba import njit\nfrom refrender import shared\n\n\n"
                  "@njit(cache=True)\ndef shade(x):\n    return shared.base(x) + 10\n",
    "alone.py": "from numba import njit\n\n\n@njit(cache=True)\ndef h(x):\n    return x - 1\n",
    "command.py": "from refrender import shade_a, shade_b\n",
    "lanes.py": "from numba.extending import lower_builtin\nfrom refrender import lane_consts\n",  # by type: all
    "lane_consts.py": "WIDTH = 8\n",
}


def _digests(root: Path, monkeypatch) -> dict:
    monkeypatch.setattr(jitcache, "PACKAGE_ROOT", root)
    jitcache._units_of.cache_clear()
    try:
        u = jitcache.units()
        return {rel: u.digest(rel) for rel in u.shas}
    finally:
        jitcache._units_of.cache_clear()


def test_an_edit_changes_the_digests_of_exactly_the_units_that_import_it(tmp_path, monkeypatch):
    monkeypatch.setenv("REFRENDER_CACHE_DIR", str(tmp_path / "cache"))
    _tree(tmp_path / "p", UNITS)
    before = _digests(tmp_path / "p", monkeypatch)

    def changed(name, old, new):
        path = tmp_path / "p" / name
        path.write_text(path.read_text().replace(old, new))
        now = _digests(tmp_path / "p", monkeypatch)
        nonlocal before
        moved = {rel for rel in now if now[rel] != before[rel]}
        before = now
        return moved

    assert changed("shade_a.py", "A = 3", "A = 4") == {"shade_a.py", "command.py"}
    assert changed("callee.py", "* 2", "* 3") == {"callee.py", "shade_a.py", "command.py"}
    assert changed("shared.py", "x + 1", "x + 5") == {"shared.py", "callee.py", "shade_a.py", "shade_b.py",
                                                       "command.py"}
    assert changed("command.py", "shade_b", "shade_b  # edited") == {"command.py"}
    first = before["alone.py"]
    assert changed("alone.py", "x - 1", "x - 2") == {"alone.py"}
    assert changed("alone.py", "x - 2", "x - 1") == {"alone.py"} and before["alone.py"] == first  # by content
    # a registration by type (an operator's lowering for a type) reaches every function
    # compiled: what registers it, and what that imports, is in every unit
    assert changed("lane_consts.py", "8", "16") == set(UNITS)


def test_the_shipped_shaders_are_units_of_their_own():
    """An edit of one program's shader module moves the digests of the modules that import
    it (the program table, the history, the port's variants), never a raster module's, nor
    another program's shaders'. And the shader modules import the raster modules they use,
    not the package (whose __init__ imports every stage): an edit of the fragment stage
    recompiles the tile kernels, not every program's vertex kernels and shaders."""
    u = jitcache.units()
    for shader in ("scene/shaders/final.py", "scene/shaders/static.py", "scene/shaders/animated.py"):
        assert "raster/fragment_ops.py" not in u.closure(shader), shader
        dependents = {rel for rel in u.shas if shader in u.closure(rel)}
        assert not any(rel.startswith("raster/") for rel in dependents), shader
        assert not {"scene/shaders/final.py", "scene/shaders/static.py", "scene/shaders/animated.py",
                    "scene/shaders/glsl.py"} - {shader} & dependents, shader
    fragment_ops = {rel for rel in u.shas if "raster/fragment_ops.py" in u.closure(rel)}
    assert "raster/tiles.py" in fragment_ops and "raster/sampling/scalar.py" not in fragment_ops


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


def _unit(i: int) -> str:
    return f"{0xabc0 + i:016x}"


def _cache(base: Path, count: int) -> None:
    """Versions 0..count-1, version i last used at time 1000 + i and using units i and 99
    (99: a unit no edit has changed): for each unit a package function's index and data
    files, and a generated kernel module binding it and unit 99, with its numba files."""
    folder, kernels = base / "numba" / jitcache.LAYOUT, base / "kernels" / jitcache.LAYOUT
    for i in [*range(count), 99]:
        entries = folder / "refrender" / "raster"
        entries.mkdir(parents=True, exist_ok=True)
        for name in (f"tiles.f-10.{_unit(i)}.py311.nbi", f"tiles.f-10.{_unit(i)}.py311.1.nbc"):
            (entries / name).write_text("x")
        if i == 99:
            continue
        kernels.mkdir(parents=True, exist_ok=True)
        (kernels / f"shade_tiles_{i:024x}.py").write_text(
            f"# Generated\n{jitcache.UNITS_MARK} {_unit(i)} {_unit(99)}\nfrom numba import njit\n")
        (folder / "kernels").mkdir(exist_ok=True)
        for name in (f"shade_tiles_{i:024x}.run-9.{'0' * 16}.py311.nbi", f"shade_tiles_{i:024x}.run-9.{'0' * 16}.py311.1.nbc"):
            (folder / "kernels" / name).write_text("x")
        record = folder / jitcache.RECORDS / f"{_version(i)}.json"
        record.parent.mkdir(parents=True, exist_ok=True)
        record.write_text(json.dumps([_unit(i), _unit(99)]))
        os.utime(record, (1000 + i, 1000 + i))


def _units_left(base: Path) -> dict:
    folder = base / "numba" / jitcache.LAYOUT
    return {
        "entries": sorted({p.name.split(".")[2] for p in (folder / "refrender").rglob("*.nb?")}),
        "kernels": sorted(p.stem for p in (base / "kernels" / jitcache.LAYOUT).glob("*.py")),
        "kernel_entries": sorted({p.name.split(".")[0] for p in (folder / "kernels").glob("*.nb?")}),
        "records": sorted(p.stem for p in (folder / jitcache.RECORDS).iterdir()),
    }


def test_a_new_version_keeps_the_units_of_the_three_most_recently_used_before_it(tmp_path):
    _cache(tmp_path, 6)
    stray = tmp_path / "kernels" / jitcache.LAYOUT / "shade_tiles_unmarked.py"   # no units line
    stray.write_text("from numba import njit\n")
    orphan = tmp_path / "numba" / jitcache.LAYOUT / "kernels" / "run_gone_0.run-9.x.py311.nbi"
    orphan.write_text("x")                                                     # its module is gone
    mine = "f" * 16
    jitcache.prune(tmp_path, mine, {_unit(7), _unit(99)}, keep=4)
    left = _units_left(tmp_path)
    assert left["entries"] == sorted([_unit(3), _unit(4), _unit(5), _unit(99)])   # 7: not compiled yet
    assert left["kernels"] == [f"shade_tiles_{i:024x}" for i in (3, 4, 5)]
    assert left["kernel_entries"] == left["kernels"]
    assert left["records"] == sorted([_version(3), _version(4), _version(5), mine])
    assert json.loads((tmp_path / "numba" / jitcache.LAYOUT / jitcache.RECORDS / f"{mine}.json").read_text()) \
        == sorted([_unit(7), _unit(99)])


def test_the_order_is_last_use_not_name(tmp_path):
    _cache(tmp_path, 3)
    os.utime(tmp_path / "numba" / jitcache.LAYOUT / jitcache.RECORDS / f"{_version(0)}.json", (5000, 5000))
    jitcache.prune(tmp_path, "f" * 16, set(), keep=2)
    assert _units_left(tmp_path)["entries"] == sorted([_unit(0), _unit(99)])


def test_a_known_version_is_stamped_and_nothing_is_deleted(tmp_path):
    _cache(tmp_path, 6)
    before = time.time()
    left = _units_left(tmp_path)
    jitcache.prune(tmp_path, _version(0), set(), keep=2)
    assert _units_left(tmp_path) == left
    assert (tmp_path / "numba" / jitcache.LAYOUT / jitcache.RECORDS / f"{_version(0)}.json").stat().st_mtime \
        >= before - 1


def test_the_layout_before_units_is_removed_and_names_not_refrenders_are_kept(tmp_path):
    for root in ("numba", "kernels"):
        (tmp_path / root / _version(1)).mkdir(parents=True)                  # a folder per version
        (tmp_path / root / _version(1) / "entry").write_text("x")
    (tmp_path / "kernels" / f"run_tiles_{'a' * 24}.py").write_text("")        # the flat layout
    (tmp_path / "numba" / "notes").mkdir()
    (tmp_path / "kernels" / "README.txt").write_text("")
    jitcache.prune(tmp_path, "f" * 16, set())
    assert sorted(p.name for p in (tmp_path / "numba").iterdir()) == sorted([jitcache.LAYOUT, "notes"])
    assert sorted(p.name for p in (tmp_path / "kernels").iterdir()) == ["README.txt"]


def test_configure_names_and_prunes_the_cache_under_refrender_cache_dir(tmp_path, monkeypatch):
    import numba.core.config

    _cache(tmp_path, jitcache.KEEP_VERSIONS + 2)
    monkeypatch.setenv("REFRENDER_CACHE_DIR", str(tmp_path))
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    monkeypatch.setattr(numba.core.config, "CACHE_DIR", numba.core.config.CACHE_DIR)
    monkeypatch.setattr(jitcache, "_configured", jitcache._configured)
    monkeypatch.setenv(jitcache.SET_MARK, os.environ.get(jitcache.SET_MARK, ""))
    jitcache.configure()
    mine = tmp_path / "numba" / jitcache.LAYOUT
    assert os.environ["NUMBA_CACHE_DIR"] == str(mine) == numba.core.config.CACHE_DIR
    records = _units_left(tmp_path)["records"]
    assert len(records) == jitcache.KEEP_VERSIONS and jitcache.version() in records


def test_a_numba_cache_dir_of_the_users_own_is_not_pruned(tmp_path, monkeypatch):
    _cache(tmp_path, 6)
    left = _units_left(tmp_path)
    monkeypatch.setenv("REFRENDER_CACHE_DIR", str(tmp_path))
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "mine"))
    jitcache.configure()
    assert _units_left(tmp_path) == left


# --- units end to end: the real cache code in a small package of its own ----------------------

KERNELS = {
    "shared.py": "from numba import njit\n\n\n@njit(cache=True)\ndef base(x):\n    return x + 1\n",
    "callee.py": "from numba import njit\nfrom refrender.shared import base\n\n\n"
                 "@njit(cache=True)\ndef g(x):\n    return base(x) * 2\n",
    "kernel.py": "from numba import njit\nfrom refrender.callee import g\n\n\n"
                 "@njit(cache=True)\ndef tile(shade, x):\n    return shade(x) + g(x)\n",
    "shade_a.py": "from numba import njit\nA = 3\n\n\n@njit(cache=True)\ndef shade(x):\n    return x * A\n",
    "shade_b.py": "from numba import njit\n\n\n@njit(cache=True)\ndef shade(x):\n    return x + 100\n",
    "alone.py": "from numba import njit\n\n\n@njit(cache=True)\ndef h(x):\n    return x - 1\n",
}

PROGRAMS = """
import json
from numba.core import event
compiled = []
class Listener(event.Listener):
    def on_start(self, ev):
        pass
    def on_end(self, ev):
        py = ev.data["dispatcher"].py_func
        module = py.__module__.rsplit(".", 1)[-1]
        compiled.append(module.split("_")[0] if module.startswith("tile_") else f"{module}.{py.__name__}")
event.register("numba:compile", Listener())
import refrender
from refrender import alone, kernel, shade_a, shade_b
from refrender.jitcache import cached_kernels
from refrender.raster.engine.specialize import bind
cached = cached_kernels("tile_")          # before this run binds (and so saves) any
a, b = bind(kernel.tile, shade_a.shade), bind(kernel.tile, shade_b.shade)
print(json.dumps({"values": [a(2), b(2), alone.h(2)], "compiled": sorted(compiled), "cached": cached,
                  "stems": [f.py_func.__module__.rsplit(".", 1)[-1] for f in (a, b)]}))
"""


def test_an_edit_recompiles_the_units_that_depend_on_it_and_serves_nothing_stale(tmp_path):
    """A package of its own (refrender's jitcache, atomicfile and kernel specialisation, and
    kernel, shader and callee modules), each run a fresh process on one cache folder: an edit
    of one program's shader recompiles that program's kernel and the shader only; an edit of
    a callee the kernel imports recompiles both programs' kernels and the callee, with the new
    value; an edit of what the callee imports, the callee too; the independent function is
    never compiled again."""
    import subprocess
    import sys

    tree = tmp_path / "tree"
    _tree(tree / "refrender", dict(KERNELS, **{"raster/__init__.py": "", "raster/engine/__init__.py": ""}))
    for rel in ("__init__.py", "jitcache.py", "atomicfile.py", "raster/engine/specialize.py"):
        shutil.copyfile(jitcache.PACKAGE_ROOT / rel, tree / "refrender" / rel)
    env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", jitcache.SET_MARK)}
    env.update(PYTHONPATH=str(tree), REFRENDER_CACHE_DIR=str(tmp_path / "cache"))

    def run():
        out = subprocess.run([sys.executable, "-c", PROGRAMS], env=env, cwd=tmp_path, capture_output=True,
                             text=True, check=True).stdout
        return json.loads(out)

    def edit(name, old, new):
        path = tree / "refrender" / name
        path.write_text(path.read_text().replace(old, new))

    first = run()
    assert first["values"] == [6 + 6, 102 + 6, 1] and first["cached"] == 0
    assert first["compiled"] == ["alone.h", "callee.g", "shade_a.shade", "shade_b.shade", "shared.base", "tile", "tile"]
    warm = run()
    assert warm == dict(first, compiled=[], cached=2)
    edit("shade_a.py", "A = 3", "A = 4")
    shader = run()
    assert shader["values"] == [8 + 6, 108, 1] and shader["compiled"] == ["shade_a.shade", "tile"]
    assert shader["stems"][0] != first["stems"][0] and shader["stems"][1] == first["stems"][1]
    assert shader["cached"] == 1                            # the old kernel of shade_a is not current
    edit("callee.py", "* 2", "* 3")
    callee = run()
    assert callee["values"] == [8 + 9, 102 + 9, 1] and callee["compiled"] == ["callee.g", "tile", "tile"]
    assert not set(callee["stems"]) & set(shader["stems"])
    edit("shared.py", "x + 1", "x + 2")
    deeper = run()
    assert deeper["values"] == [8 + 12, 102 + 12, 1]
    assert deeper["compiled"] == ["callee.g", "shared.base", "tile", "tile"]
    assert run()["compiled"] == []


def test_every_overload_is_registered_beside_its_stub():
    """A unit holds what its module imports; an ``@overload(stub)`` registered in another
    module than the stub's would change the machine code of callers that never import it
    (refrender/jitcache.py): every decorator overload of the package names a function its
    own module defines (engine/masks.py registers its own stubs' in a loop, by call)."""
    import ast

    found = 0
    for path in sorted(jitcache.PACKAGE_ROOT.rglob("*.py")):
        tree = ast.parse(path.read_bytes())
        defined = {n.name for n in tree.body if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
        for node in ast.walk(tree):
            for deco in getattr(node, "decorator_list", ()):
                if isinstance(deco, ast.Call) and getattr(deco.func, "id", getattr(deco.func, "attr", "")) == "overload":
                    target = deco.args[0] if deco.args else None
                    found += 1
                    assert isinstance(target, ast.Name) and target.id in defined, \
                        f"{path.relative_to(jitcache.PACKAGE_ROOT)}:{deco.lineno}"
    assert found >= 5
