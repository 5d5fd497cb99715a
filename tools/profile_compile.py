"""Where a cold start's compile time goes: a script, not a test.

    python tools/profile_compile.py [--size 64] [--top 15] [-- render options...]

Runs `refrender render` in this process with an empty cache (REFRENDER_CACHE_DIR and
numba's cache in a new temporary folder) and listens to numba's events: each
"numba:compile" (a function compiled for one signature: typing, lowering and, nested
in it, "numba:llvm_lock", LLVM's optimisation and machine code) is timed exclusive of
the compilations it triggers. Prints one JSON object:
- wall_s, compile_s (the sum of the exclusive times), numba_frontend_s and llvm_s;
- compile_events and functions (distinct Python functions compiled);
- literal_respecialisations: compile events of a function whose argument types, with
  literals made plain (numba compiles a separate copy for each literal argument value,
  such as a module constant passed to a function), equal those of another event of it,
  with their seconds: what one compilation per plain signature would save;
- top_functions: the --top functions by seconds (frontend + LLVM), with their events.
The render's own output goes to a temporary file. numba's compiler holds a global lock,
so these compilations run one after another whatever the thread count. The compile
helper process (refrender/precompile.py) is turned off, so that every compilation of
the render happens, and is counted, here.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path


def _recorder():
    from numba.core import event

    class Recorder(event.Listener):
        """Exclusive frontend and LLVM seconds per compile event."""

        def __init__(self):
            self.stack = []      # [event, start, seconds of nested events, llvm seconds inside]
            self.events = []     # (function, plain argument types, frontend s, llvm s)

        def on_start(self, ev):
            self.stack.append([ev, time.perf_counter(), 0.0, 0.0])

        def on_end(self, ev):
            from numba.core import types

            _, start, nested, llvm = self.stack.pop()
            seconds = time.perf_counter() - start
            if ev.kind == "numba:llvm_lock":
                compiling = [frame for frame in self.stack if frame[0].kind == "numba:compile"]
                if compiling:
                    compiling[-1][3] += seconds - nested
            else:
                py = getattr(ev.data["dispatcher"], "py_func", None)
                name = f"{py.__module__}.{py.__qualname__}" if py else str(ev.data["dispatcher"])
                args = tuple(ev.data.get("args") or ())
                plain = tuple(str(types.unliteral(a)) for a in args)
                # nested holds the LLVM time inside this compilation as well as nested compilations
                self.events.append((name, plain, seconds - nested, llvm))
            if self.stack:
                self.stack[-1][2] += seconds

    return Recorder()


def profile(size: int, top: int, extra: list[str]) -> dict:
    folder = tempfile.mkdtemp(prefix="refrender-compile-")
    os.environ["REFRENDER_CACHE_DIR"] = folder
    os.environ["REFRENDER_COMPILE_HELPER"] = "0"
    os.environ.pop("NUMBA_CACHE_DIR", None)
    from numba.core import event

    from refrender import cli

    recorder = _recorder()
    with contextlib.ExitStack() as stack:
        for kind in ("numba:compile", "numba:llvm_lock"):
            stack.enter_context(event.install_listener(kind, recorder))
        start = time.perf_counter()
        with contextlib.redirect_stdout(sys.stderr):
            cli.main(["render", "--size", str(size), "--quiet", "-o", str(Path(folder) / "out.png"), *extra])
        wall = time.perf_counter() - start
    per_function = defaultdict(lambda: [0, 0.0, 0.0])
    by_signature = defaultdict(list)
    for name, plain, frontend, llvm in recorder.events:
        entry = per_function[name]
        entry[0] += 1
        entry[1] += frontend
        entry[2] += llvm
        by_signature[(name, plain)].append(frontend + llvm)
    again = [sorted(times)[:-1] for times in by_signature.values() if len(times) > 1]
    frontend = sum(e[2] for e in recorder.events)
    llvm = sum(e[3] for e in recorder.events)
    ranked = sorted(per_function.items(), key=lambda kv: -(kv[1][1] + kv[1][2]))[:top]
    return {"size": size, "wall_s": round(wall, 2), "compile_s": round(frontend + llvm, 2),
            "numba_frontend_s": round(frontend, 2), "llvm_s": round(llvm, 2),
            "compile_events": len(recorder.events), "functions": len(per_function),
            "literal_respecialisations": {"events": sum(len(t) for t in again),
                                          "seconds": round(sum(sum(t) for t in again), 2)},
            "top_functions": [{"function": name, "events": n, "frontend_s": round(f, 2), "llvm_s": round(ll, 2)}
                              for name, (n, f, ll) in ranked],
            "load_average_end": round(os.getloadavg()[0], 2)}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--size", type=int, default=64, help="window size of the render (compile time hardly depends on it)")
    p.add_argument("--top", type=int, default=15, help="functions listed in top_functions")
    p.add_argument("render_options", nargs="*", help="further `refrender render` options, after --")
    args = p.parse_args(argv)
    print(json.dumps(profile(args.size, args.top, args.render_options), indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
