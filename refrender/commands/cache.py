"""``refrender cache``: the kernel cache's key and folder, for a CI cache (docs/golden.md).

The cache itself is refrender/jitcache.py's: numba's compiled code under
``$REFRENDER_CACHE_DIR/numba/units`` and the generated kernel modules under
``kernels/units``, one folder for every version of the sources, each module's entries
stamped with its unit digest (its source and every module it imports) and filed by paths
relative to the package, so that a copy restored into a clone at another path is used as
it stands, and a copy made for other sources still serves every unit they share.
"""

from __future__ import annotations

import argparse
import hashlib
import sys

from refrender.errors import UserError, shown

HELP = "print the kernel cache's key or folder (for a CI cache)"

DESCRIPTION = """\
The first run on an empty cache compiles the pipeline (docs/performance.md) into a
cache folder; later runs load it, and after an edit recompile only what depends on the
edited files. A CI job can keep that folder between runs: restore 'refrender cache
path' under the key 'refrender cache key' (or, where that misses, the newest cache whose
key differs in the sources alone: the key without its last part), and save it after the
job when the key missed. The folder may be restored into a clone at another path: what
it holds is filed by paths relative to the package and checked against the sources'
contents, never their paths or mtimes.
"""

EPILOG = """\
examples:
  refrender cache key                      # refrender-cpython3.11-numba...-<cpu>-<features>-<sources>
  refrender cache path                     # ~/.cache/refrender, or $REFRENDER_CACHE_DIR
  NUMBA_CPU_NAME=generic refrender cache key   # a cache for any CPU of this architecture

The key changes exactly when some compiled code would: Python, numba, llvmlite, NumPy,
the target numba compiles for (triple, CPU name, CPU features), and last the version of
the sources compiled code can see (a cache of another version still holds the units the
two share: numba checks each module's entries against its own sources). A cache built
on one CPU model is reused only on the same one; for runners of mixed CPUs, set
NUMBA_CPU_NAME=generic for the whole job (its key says 'generic'; the images are the
same bytes, the renders about 2% slower).
A recipe for GitHub Actions: docs/golden.md, "Keeping the kernel cache in CI".
"""


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser(
        "cache", help=HELP, description=DESCRIPTION, epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.set_defaults(run=lambda args: _help(parser))   # no ACTION (an ACTION's run replaces it)
    actions = parser.add_subparsers(dest="action", metavar="ACTION")
    key = actions.add_parser(
        "key", help="print the key naming this machine's compiled pipeline",
        description="Print one line naming what the cached machine code depends on: Python, "
                    "numba, llvmlite, NumPy, the target (LLVM triple, CPU name, a hash of the CPU "
                    "features; NUMBA_CPU_NAME and NUMBA_CPU_FEATURES where set) and last the version "
                    "of the sources compiled code can see. Two machines with the same key can share "
                    "a cache folder; a folder of a key that differs in the last part alone serves "
                    "every unit of the sources the two versions share.",
    )
    key.set_defaults(run=_key)
    path = actions.add_parser(
        "path", help="print the cache folder (to save and restore)",
        description="Print the cache root, $REFRENDER_CACHE_DIR (default ~/.cache/refrender), as an "
                    "absolute path. It holds the units of the most recently used few versions; "
                    "restore it as a whole. An error (exit status 2) where NUMBA_CACHE_DIR is set "
                    "by hand: numba's files are then not under this folder.",
    )
    path.set_defaults(run=_path)


def _help(parser):
    parser.print_help()
    return 0


def key_parts() -> list[tuple[str, str]]:
    """(name, value) for what the machine code in the cache depends on: the interpreter,
    numba, llvmlite and NumPy, the target as numba compiles for it (LLVM's triple, the CPU
    name and a hash of its features: NUMBA_CPU_NAME and NUMBA_CPU_FEATURES where set, else
    the host's), and last the compiled sources' version (jitcache.version), so that the key
    less its last part names every cache this machine's toolchain can share units with."""
    import llvmlite
    import llvmlite.binding as ll
    import numba
    import numpy
    from numba.core import config
    from numba.core.codegen import get_host_cpu_features

    from refrender.jitcache import version

    features = config.CPU_FEATURES if config.CPU_FEATURES is not None else get_host_cpu_features()
    python = f"{sys.implementation.name}{sys.version_info[0]}.{sys.version_info[1]}{getattr(sys, 'abiflags', '')}"
    return [("python", python), ("numba", numba.__version__),
            ("llvmlite", llvmlite.__version__), ("numpy", numpy.__version__),
            ("target", ll.get_process_triple()), ("cpu", config.CPU_NAME or ll.get_host_cpu_name()),
            ("features", hashlib.sha256(features.encode()).hexdigest()[:12]), ("sources", version())]


NAMED = ("numba", "llvmlite", "numpy")   # versions that say whose they are in the key


def cache_key() -> str:
    """key_parts as one name: refrender-cpython3.11-numba0.68.1-...-<cpu>-<features>-<sources>."""
    return "-".join(["refrender", *(name + value if name in NAMED else value for name, value in key_parts())])


def _key(args) -> int:
    print(cache_key())
    return 0


def _path(args) -> int:
    from refrender.jitcache import base_dir, users_numba_cache_dir

    numba_dir = users_numba_cache_dir()
    if numba_dir:
        raise UserError(f"NUMBA_CACHE_DIR is set ({shown(numba_dir)}): numba's cache is there, not under "
                        "refrender's cache folder; unset it and set REFRENDER_CACHE_DIR instead")
    print(base_dir().absolute())
    return 0
