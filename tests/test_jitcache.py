"""The numba cache's folder is named after every source compiled code can depend on
(refrender/jitcache.py): expected sets written by hand."""

from pathlib import Path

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
