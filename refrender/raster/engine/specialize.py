"""Per-program kernels that numba can cache on disk.

A pipeline stage whose hot loop calls a user shader (vertex, geometry, tiles) is
an ``@njit`` kernel taking the shader(s) as its first arguments. numba compiles
it once per shader, but cannot disk-cache a function that receives a dispatcher
from Python, so every process would recompile every program (tens of seconds
for the scene). ``bind(kernel, shader, ...)`` writes a module holding a copy of
the kernel's source in which the shader parameters are module globals imported
from the shaders' own modules (everything else the kernel uses comes from the
kernel's module), and returns its ``run(<the other parameters>)``: numba caches
it like any module-level function and a second process loads it from disk. The
shader calls stay static calls, as fast as when the shader was an argument.
(Passing the shader on as a *value* from a cached function would also cache,
but numba then calls it through a pointer, several times slower.)

The generated file's name hashes the kernel's source, its constants and the unit
digests (refrender/jitcache.py) of the kernel's module and of each shader's module:
a module's contents with those of every module it imports at module level, so the
shaders' callees and the stages the kernel calls. An edit of one program's shader
module renames that program's kernels and no other's; an edit of a raster module
renames the kernels whose kernel or shader modules import it (numba's cache only
watches the file a function is defined in, so a new name is what makes it compile
again). The file's second line names those units (``# refrender units: ...``), by
which jitcache prunes the kernels of versions no longer used and counts the cached
ones that are current. Shaders that cannot be imported by name (defined in
``__main__`` or inside a function) are bound directly and that instance is not
cached on disk. Files go to ``$REFRENDER_CACHE_DIR/kernels/units`` (default
``~/.cache/refrender``); numba's compiled code goes to its cache folder.

Kernels are compiled ``nogil`` and not ``parallel``: stages run them on threads
(refrender/raster/engine/threads.py).
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import inspect
import os
import re
import sys
import tempfile
from pathlib import Path

from refrender.jitcache import DIGEST_LEN, UNITS_MARK, kernels_dir, module_digest, write_cache_file

_BOUND: dict[str, tuple] = {}  # shaders bound directly (not importable), by module stem
_RUNNERS: dict[tuple, object] = {}


def _importable(fn) -> tuple[str, str] | None:
    """(module, name) when the function is the module-level object of that name."""
    py = getattr(fn, "py_func", fn)
    module, name = getattr(py, "__module__", None), getattr(py, "__qualname__", "")
    if not module or module == "__main__" or not name.isidentifier():
        return None
    try:
        if getattr(importlib.import_module(module), name) is not fn:
            return None
        inspect.getfile(py)
    except (ImportError, AttributeError, TypeError):
        return None
    return module, name


def _scratch_dir() -> Path:
    """A per-user temporary folder for generated modules that are not (or cannot be) kept."""
    return Path(tempfile.gettempdir()) / f"refrender-kernels-{os.getuid() if hasattr(os, 'getuid') else 0}"


def bind(kernel, *shaders, constants=None):
    """``run(*rest)`` = ``kernel(*shaders, *rest)``, compiled and disk-cached by numba.

    The generated module holds a copy of the kernel's source without the shader
    parameters, which become module globals imported from the shaders' modules:
    the kernel then calls them as ordinary global functions (static calls that
    LLVM inlines, as when they were arguments), and numba can cache it.
    ``constants`` (name -> bool or int) replace the kernel module's globals of those
    names in the copy: a compile-time variant key (numba prunes the branches they
    decide before typing, so a branch that does not apply need not even compile).
    """
    constants = dict(constants or {})
    for name, value in constants.items():
        if not name.isidentifier() or type(value) not in (bool, int):
            raise ValueError(f"bind: constant {name}={value!r} must be a bool or an int")
    key = (id(kernel),) + tuple(id(s) for s in shaders) + tuple(sorted(constants.items()))
    if key in _RUNNERS:
        return _RUNNERS[key][0]
    py = kernel.py_func
    params = list(inspect.signature(py).parameters)
    bound_names = params[:len(shaders)]
    src = inspect.getsource(py)
    lines = src.splitlines()
    while lines and not lines[0].startswith("def "):
        lines.pop(0)  # the decorator: replaced below
    body = "\n".join(lines)
    head = re.match(r"def " + py.__name__ + r"\(" + "".join(rf"\s*{n}\s*,\s*" for n in bound_names), body)
    if head is None:
        raise ValueError(f"{py.__name__}: the shader parameters must come first")
    body = "def run(" + body[head.end():]
    # The name hashes the units the module's code is made of: the kernel module's (the
    # kernel's source, and through its imports every function it calls) and each shader
    # module's, so an edit of one program's shaders renames that program's kernels only.
    kernel_unit = module_digest(inspect.getfile(py))
    h = hashlib.sha256(src.encode())
    h.update(kernel_unit.encode())
    h.update(repr(sorted(constants.items())).encode())
    where = [_importable(s) for s in shaders]
    cacheable = all(w is not None for w in where)
    bound_units = {kernel_unit[:DIGEST_LEN]}
    header = ["# Generated by refrender.raster.engine.specialize; do not edit.",
              "from numba import njit",
              f"import {py.__module__} as _kernel_module",
              "globals().update({k: v for k, v in vars(_kernel_module).items() if not k.startswith('__')})"]
    header += [f"{name} = {value!r}" for name, value in sorted(constants.items())]
    if cacheable:
        for name, (module, qualname), s in zip(bound_names, where, shaders):
            unit = module_digest(inspect.getfile(s.py_func))
            h.update(f"{module}.{qualname}:{unit}".encode())
            bound_units.add(unit[:DIGEST_LEN])
            header.append(f"from {module} import {qualname} as {name}")
        header.insert(1, f"{UNITS_MARK} {' '.join(sorted(bound_units))}")   # for prune and the count
    stem = f"{py.__name__}_{h.hexdigest()[:24]}"
    if not cacheable:
        stem += f"_bound{len(_BOUND)}"
        _BOUND[stem] = shaders
        header.append("from refrender.raster.engine.specialize import _BOUND")
        header += [f"{name} = _BOUND[{stem!r}][{i}]" for i, name in enumerate(bound_names)]
    text = "\n".join(header + ["", "", f'@njit(cache={cacheable}, nogil=True, error_model="numpy")', body, ""])
    folder = kernels_dir() if cacheable else _scratch_dir()
    path = folder / f"{stem}.py"
    try:
        write_cache_file(path, text)
    except OSError:  # an unwritable cache folder: keep working, from a scratch folder
        path = _scratch_dir() / f"{stem}.py"
        write_cache_file(path, text)
    name = f"refrender_kernels.{stem}"
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    _RUNNERS[key] = (module.run, kernel, shaders)  # keeps the objects (and so their ids) alive
    return module.run
