"""A CI cache of the kernels (docs/golden.md, "Keeping the kernel cache in CI"):
``refrender cache key`` and ``refrender cache path`` (refrender/commands/cache.py), and the
recipe played out, a cache restored into a fresh clone at another path and used as it is
(refrender/jitcache.py's RelocatableLocator)."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from refrender import jitcache
from refrender.cli import main
from refrender.commands import cache as cache_command
from refrender.compile_notice import MESSAGE

ROOT = Path(__file__).resolve().parents[1]


def test_the_path_is_the_cache_root(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("REFRENDER_CACHE_DIR", str(tmp_path / "ci-cache"))
    assert main(["cache", "path"]) == 0
    assert capsys.readouterr().out == f"{tmp_path / 'ci-cache'}\n"


def test_the_path_refuses_a_numba_cache_dir_of_the_users_own(tmp_path, monkeypatch, capsys):
    """numba's files are then outside the folder a CI job would save: one line, status 2."""
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "mine"))
    assert main(["cache", "path"]) == 2
    out = capsys.readouterr()
    assert out.out == "" and out.err.startswith("refrender: error: NUMBA_CACHE_DIR is set")
    assert len(out.err.splitlines()) == 1


def test_the_key_names_the_sources_the_versions_and_the_target(monkeypatch):
    parts = dict(cache_command.key_parts())
    key = cache_command.cache_key()
    assert key.startswith("refrender-") and key.endswith(f"-{jitcache.version()}")   # the sources last
    for name in ("numba", "llvmlite", "numpy"):
        assert f"-{name}{parts[name]}-" in key
    assert parts["cpu"] in key.split("-") and "," not in key and len(key) < 512   # a usable actions/cache key
    monkeypatch.setattr(jitcache, "version", lambda: "0" * 16)                     # an edit of compiled code
    assert cache_command.cache_key() != key


def test_a_generic_target_has_a_key_of_its_own():
    """NUMBA_CPU_NAME=generic (a cache for runners of mixed CPUs) must not share the host
    cache's key: the key differs in the CPU name and features and nowhere else."""
    def key(**env):
        run_env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_CPU_")}
        return subprocess.run([sys.executable, "-m", "refrender", "cache", "key"], env=dict(run_env, **env),
                              capture_output=True, text=True, check=True, cwd=ROOT).stdout.strip()

    host, generic = key(), key(NUMBA_CPU_NAME="generic")
    assert generic.split("-")[-3] == "generic" and host.split("-")[-3] != "generic"
    assert host.split("-")[:-3] == generic.split("-")[:-3] and host.split("-")[-1] == generic.split("-")[-1]


# --- the recipe: restore into another clone -----------------------------------------------------

def _copy(src: Path, dst: Path) -> None:
    """src to dst as ``cp -r`` copies (new mtimes), leaving out the files of saves in flight
    (another test worker may be saving to the suite's cache)."""
    shutil.copytree(src, dst, copy_function=shutil.copyfile,
                    ignore=shutil.ignore_patterns("*.tmp.*", ".*.tmp", jitcache.LOCK_NAME, "__pycache__"))


def _render(tree: Path, out: Path, env: dict) -> subprocess.CompletedProcess:
    """``python -m refrender render --size 16`` run from ``tree`` (so its package is the one
    imported), with the compile notice on (it speaks on stderr at numba's first compile)."""
    r = subprocess.run([sys.executable, "-m", "refrender", "render", "--size", "16", "-o", str(out)],
                       cwd=tree, env=env, capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr
    return r


def _entries(folder: Path) -> set[str]:
    return {p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.suffix in (".nbi", ".nbc")}


def test_a_cache_restored_into_a_clone_at_another_path_compiles_nothing(tmp_path):
    """docs/golden.md's CI recipe: a render fills the cache (the suite's own: warm after the
    scene's tests, else this render compiles it, about a minute), the cache folder is copied
    (as actions/cache restores it: new mtimes, another path) and the repository cloned to
    another path (new mtimes). A render in the clone with the copied cache compiles nothing
    (no compile notice, no new cache entry) and writes the same bytes.

    The clone's package is made the tested tree's (a copy of refrender/ over the clone's,
    new mtimes again), so that uncommitted edits are what both renders run. It runs with
    this interpreter and PYTHONPATH pointing at the clone, not a fresh virtual environment
    (an install per test would cost more than the rest of the test)."""
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("needs git and this repository's clone")
    env = dict(os.environ, REFRENDER_COMPILE_HELPER="0", PYTHONPATH=str(ROOT))
    env.pop("REFRENDER_PROGRESS", None)
    _render(ROOT, tmp_path / "here.png", env)

    layout, source = jitcache.LAYOUT, jitcache.base_dir()
    restored = tmp_path / "restored-cache"
    for part in ("numba", "kernels"):
        _copy(source / part / layout, restored / part / layout)
    clone = tmp_path / "elsewhere" / "clone"
    subprocess.run(["git", "clone", "--quiet", "--no-hardlinks", str(ROOT), str(clone)], check=True,
                   capture_output=True)
    shutil.rmtree(clone / "refrender")
    _copy(ROOT / "refrender", clone / "refrender")

    there = dict(env, REFRENDER_CACHE_DIR=str(restored), PYTHONPATH=str(clone))
    imported = subprocess.run([sys.executable, "-c", "import refrender; print(refrender.__file__)"], cwd=clone,
                              env=there, capture_output=True, text=True, check=True).stdout.strip()
    assert Path(imported) == clone / "refrender" / "__init__.py"

    before = _entries(restored / "numba" / layout)
    r = _render(clone, tmp_path / "there.png", there)
    assert MESSAGE not in r.stderr
    assert _entries(restored / "numba" / layout) == before                  # nothing compiled, nothing saved
    assert (tmp_path / "there.png").read_bytes() == (tmp_path / "here.png").read_bytes()
    assert (restored / "numba" / layout / "refrender").is_dir()             # the relative layout
