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
