"""What one edit recompiles: a script, not a test.

    python tools/bench_edit_recompile.py [--size 64] [--edit refrender/scene/shaders/final.py ...]

numba's cache is kept per unit (refrender/jitcache.py): a module's entries are stamped
with a digest of its source and of every module it imports, and a generated kernel's
name hashes the units of its kernel and shader modules. This measures what that buys.
In a scratch copy of the package (the tracked files are never touched) with a new empty
REFRENDER_CACHE_DIR, one process each (REFRENDER_COMPILE_HELPER=0, so that every compile
is the command's own and counted):

- ``cold``: ``refrender render --size N`` on the empty cache (the whole pipeline);
- then, for each ``--edit`` file in turn (default: a scene shader module, another one and
  a raster module), a comment line appended to it (a harmless edit that changes its
  content, so its digest) and the same render again on the cache the runs before left.

Each run gives its wall seconds, the functions numba compiled (its "numba:compile" events,
counted in the process: a figure that does not move with the machine's load) and how
many of each module (``compiled``), ``uptime``'s
load averages before and after, and for an edit ``ratio_s`` and ``ratio_functions``, the
edit's over the cold run's; ``same_pixels``: every run drew the same pixels (a comment
changes no pixel; the PNG's metadata names the sources' digest). Prints one JSON object. The edits accumulate (the second
edit's run starts from the cache the first's left), as a developer's edits would.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from datetime import datetime, timezone
from pathlib import Path

TOOLS = Path(__file__).resolve().parent
ROOT = TOOLS.parent
sys.path.insert(0, str(TOOLS))
from user_figures import machine  # noqa: E402

EDITS = ("refrender/scene/shaders/final.py", "refrender/scene/shaders/static.py", "refrender/raster/fragment_ops.py")

# The render, with numba's compile events counted in the process and printed last.
COUNTED = """\
import json, sys
from numba.core import event
from refrender.cli import main
with event.install_recorder("numba:compile") as recorder:
    status = main(sys.argv[1:])
names = [f"{ev.data['dispatcher'].py_func.__module__}.{ev.data['dispatcher'].py_func.__qualname__}"
         for _, ev in recorder.buffer if ev.is_end]
print(json.dumps(names))
sys.exit(status)
"""


def load() -> list[float]:
    return [round(x, 2) for x in os.getloadavg()]


def render(tree: Path, cache: Path, size: int, out: Path) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "REFRENDER_SET_NUMBA_CACHE_DIR")}
    env.update(PYTHONPATH=str(tree), REFRENDER_CACHE_DIR=str(cache), REFRENDER_COMPILE_HELPER="0")
    before = load()
    start = time.perf_counter()
    r = subprocess.run([sys.executable, "-c", COUNTED, "render", "--size", str(size), "-q", "-o", str(out)],
                       cwd=tree, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - start
    if r.returncode != 0:
        raise SystemExit(f"render failed in {tree}:\n{r.stderr}")
    names = json.loads(r.stdout.splitlines()[-1])
    return {"wall_s": round(wall, 2), "functions": len(names), "load_before": before, "load_after": load(),
            "compiled": _modules(names)}


def _modules(names: list[str]) -> dict[str, int]:
    """How many functions of each module were compiled (generated kernel modules by their
    kernel's name: shade_tiles, run_geometry_points, ...)."""
    counts: dict[str, int] = {}
    for name in names:
        module = name.rsplit(".", 1)[0]
        if module.startswith("refrender_kernels."):
            module = "kernels." + module.split(".", 1)[1].rsplit("_", 1)[0]
        counts[module] = counts.get(module, 0) + 1
    return dict(sorted(counts.items()))


def _pixels(path: Path) -> bytes:
    """The image's pixels (the PNG's metadata names the sources' digest, which an edit changes)."""
    import numpy as np
    from PIL import Image

    return np.asarray(Image.open(path)).tobytes()


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, default=64)
    parser.add_argument("--edit", action="append", metavar="FILE",
                        help="a file (relative to the repository) to append a comment line to; "
                             "repeatable, in order (default: " + ", ".join(EDITS) + ")")
    args = parser.parse_args(argv)
    edits = args.edit or list(EDITS)
    with tempfile.TemporaryDirectory(prefix="refrender-edit-") as scratch:
        tree, cache = Path(scratch) / "tree", Path(scratch) / "cache"
        shutil.copytree(ROOT / "refrender", tree / "refrender", ignore=shutil.ignore_patterns("__pycache__"))
        result = {"date": datetime.now(timezone.utc).isoformat(timespec="seconds"), "machine": machine(),
                  "size": args.size, "command": f"refrender render --size {args.size} (REFRENDER_COMPILE_HELPER=0)"}
        cold = render(tree, cache, args.size, Path(scratch) / "cold.png")
        result["cold"] = cold
        images = [_pixels(Path(scratch) / "cold.png")]
        result["edits"] = []
        for k, rel in enumerate(edits):
            path = tree / rel
            with open(path, "a", encoding="utf-8") as f:
                f.write(f"# a harmless edit ({k}): the content hash changes\n")
            out = Path(scratch) / f"edit{k}.png"
            run = render(tree, cache, args.size, out)
            run.update(file=rel, ratio_s=round(run["wall_s"] / cold["wall_s"], 3),
                       ratio_functions=round(run["functions"] / cold["functions"], 3))
            images.append(_pixels(out))
            result["edits"].append(run)
        result["same_pixels"] = all(image == images[0] for image in images)
    print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
