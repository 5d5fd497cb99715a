"""refrender imports where POSIX-only modules do not exist, declares the Python it needs, and
ships its licence (issue 27).

- Every module of the package imports with ``fcntl`` hidden (Windows has none): compare, the
  golden harness and everything that judges a port import the manifest's lock. Where fcntl is
  missing the manifest is locked through ``msvcrt.locking`` (Windows' byte-range lock).
- ``requires-python`` is at least the first Python whose standard library has every module
  refrender imports (``tomllib``: Python 3.11, "What's New In Python 3.11").
- The wheel holds LICENSE and says its licence (PEP 639: ``License-Expression``, the file under
  ``.dist-info/licenses/``).
"""

import json
import re
import shutil
import subprocess
import sys
import textwrap
import tomllib
import zipfile
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow  # builds a wheel; imports every module in a subprocess

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("refrender", "refrender_pytest")

# Run first in each subprocess: a meta-path finder that refuses fcntl, as on Windows.
HIDE_FCNTL = textwrap.dedent("""\
    import sys

    class NoFcntl:
        def find_spec(self, name, path=None, target=None):
            if name == "fcntl":
                raise ImportError("No module named 'fcntl' (hidden: as on Windows)")
            return None

    sys.modules.pop("fcntl", None)
    sys.meta_path.insert(0, NoFcntl())
    """)


def run_python(code: str, cwd=None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", HIDE_FCNTL + textwrap.dedent(code)], cwd=cwd,
                          capture_output=True, text=True, timeout=300)


def test_every_module_imports_without_fcntl():
    done = run_python(f"""
        import importlib, json, pkgutil
        failed = {{}}
        for top in {PACKAGES!r}:
            package = importlib.import_module(top)
            names = [top] + [m.name for m in pkgutil.walk_packages(package.__path__, top + ".",
                                                                   onerror=lambda name: None)]
            for name in names:
                if name.rsplit(".", 1)[-1] == "__main__":  # runs the command line
                    continue
                try:
                    importlib.import_module(name)
                except Exception as exc:
                    failed[name] = f"{{type(exc).__name__}}: {{exc}}"
        assert "fcntl" not in sys.modules
        print(json.dumps({{"failed": failed, "imported": sorted(m for m in sys.modules
                                                              if m.split(".")[0] in {PACKAGES!r})}}))
        """)
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout.splitlines()[-1])
    assert result["failed"] == {}, "\n".join(f"{k}: {v}" for k, v in result["failed"].items())
    # the walk reached the modules that judge a port and the golden harness
    for name in ("refrender.golden.manifest", "refrender.golden.pytest_plugin", "refrender.port.compare",
                 "refrender.commands.compare", "refrender.distributed.sweep_spec"):
        assert name in result["imported"], name


# A stand-in msvcrt that records its calls; its first LK_LOCK gives up, as after 10 s of waiting.
FAKE_MSVCRT = """
    import errno, json, os, types
    calls = []
    failures = [OSError(errno.EDEADLK, "Resource deadlock avoided")]

    def locking(fd, mode, nbytes):
        calls.append((mode, nbytes, os.lseek(fd, 0, os.SEEK_CUR)))
        if mode == msvcrt.LK_LOCK and failures:
            raise failures.pop()

    msvcrt = types.ModuleType("msvcrt")
    msvcrt.LK_LOCK, msvcrt.LK_UNLCK, msvcrt.locking = 1, 0, locking
"""


def test_without_fcntl_the_manifest_is_locked_with_msvcrt(tmp_path):
    """The Windows path: the first byte of the lock file is locked (LK_LOCK, tried again until
    it holds, as flock waits) around the manifest's read-modify-write, and unlocked after it."""
    done = run_python(FAKE_MSVCRT + """
    from refrender.golden import manifest as module
    from refrender.golden.manifest import Manifest
    assert module.fcntl is None
    module.msvcrt = msvcrt  # not in sys.modules: the standard library tells Windows by it
    manifest = Manifest("golden/manifest.json")
    manifest.set("suite/a", {"params": {"n": 1}})
    manifest.set("suite/b", {"params": {"n": 2}})
    print(json.dumps({"calls": calls, "cases": Manifest("golden/manifest.json").cases()}))
    """, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout.splitlines()[-1])
    lock, unlock = [1, 1, 0], [0, 1, 0]  # (mode, bytes, file position)
    assert result["calls"] == [lock, lock, unlock, lock, unlock]
    assert result["cases"] == ["suite/a", "suite/b"]


def test_requires_python_has_the_standard_library_refrender_imports():
    declared = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]["requires-python"]
    lowest = tuple(int(p) for p in re.fullmatch(r">=\s*(\d+)\.(\d+)", declared).groups())
    sources = "\n".join(p.read_text(encoding="utf-8") for p in (ROOT / "refrender").rglob("*.py"))
    if re.search(r"^\s*import tomllib\b", sources, re.M):
        assert lowest >= (3, 11), f"requires-python {declared}: tomllib is new in Python 3.11"
    assert sys.version_info[:2] >= lowest


def test_the_wheel_ships_the_license(tmp_path):
    """`pip wheel --no-deps` of a copy of the sources (so that the build leaves nothing in the
    clone); the build backend comes from the package index, as for any user's install."""
    src = tmp_path / "src"
    src.mkdir()
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy2(ROOT / name, src / name)
    for package in PACKAGES:
        shutil.copytree(ROOT / package, src / package, ignore=shutil.ignore_patterns("__pycache__"))
    done = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp_path / "out"),
                           str(src)], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stdout + done.stderr
    (wheel,) = (tmp_path / "out").glob("refrender-*.whl")
    with zipfile.ZipFile(wheel) as z:
        names = z.namelist()
        (dist_info,) = {n.split("/")[0] for n in names if n.split("/")[0].endswith(".dist-info")}
        assert f"{dist_info}/licenses/LICENSE" in names, names
        assert z.read(f"{dist_info}/licenses/LICENSE") == (ROOT / "LICENSE").read_bytes()
        metadata = z.read(f"{dist_info}/METADATA").decode()
    assert "License-Expression: MIT" in metadata.splitlines()
    assert "License-File: LICENSE" in metadata.splitlines()
    assert "Requires-Python: >=3.11" in metadata.splitlines()


def test_the_license_is_mit_by_the_refrender_authors():
    text = (ROOT / "LICENSE").read_text(encoding="utf-8")
    assert text.startswith("MIT License\n\nCopyright (c) ") and "the refrender authors\n" in text
    assert "Permission is hereby granted, free of charge" in text
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    assert project["license"] == "MIT" and project["license-files"] == ["LICENSE"]

