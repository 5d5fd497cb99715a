"""Where the time goes inside numba's compiled code: Linux perf samples on the JIT kernels.

perf cannot name numba's functions (they live in anonymous executable memory), so this
script does it in two steps, a script and not a test:

    perf record -F 4000 -o perf.data python tools/perf_jit.py run --size 800 --objects seaweed
    python tools/perf_jit.py report perf.data

``run`` renders one pass (static, final, or the animated pass with --objects) --repeat
times on one thread after a warm-up, then copies every anonymous executable mapping of
the process into --code (default results/perf-jit/) as code_<address>.bin. ``report``
counts perf's samples per mapping and, for the busiest mapping (the tile kernel, in
practice), prints the hottest windows of its disassembly (objdump) with the samples of
each instruction, so that a loop can be recognised by its instructions (double-precision
conversions, gathers, scalar blend arithmetic, ...). Needs perf (package linux-perf) and
objdump (binutils).
"""

from __future__ import annotations

import argparse
import ctypes
import json
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

DEFAULT_CODE = Path("results/perf-jit")


def run(args) -> None:
    import numba

    from refrender.scene.config import load_config
    from refrender.scene.frame import passes
    from refrender.scene.render import Scene

    scene = Scene(load_config().replace(winSize=args.size))
    g = scene.gbuffer()
    scene.render(frame=args.frame)
    numba.set_num_threads(args.threads)
    fb, _ = passes.final_pass(scene, g, args.frame, args.yaw, args.pitch, args.size)
    objects = tuple(args.objects.split(",")) if args.objects else ()

    def once():
        if args.pass_ == "static":
            passes.gbuffer_pass(scene, args.size)
        elif args.pass_ == "final":
            passes.final_pass(scene, g, args.frame, args.yaw, args.pitch, args.size)
        else:
            passes.animated_pass(scene, fb, g, args.frame, args.yaw, args.pitch, objects or passes.ANIMATED_OBJECTS)
    once()
    start = time.perf_counter()
    for _ in range(args.repeat):
        once()
    seconds = (time.perf_counter() - start) / args.repeat
    args.code.mkdir(parents=True, exist_ok=True)
    for old in args.code.glob("code_*.bin"):
        old.unlink()
    dumped = 0
    with open("/proc/self/maps", encoding="ascii") as maps:
        for line in maps:
            parts = line.split()
            if "x" not in parts[1] or len(parts) >= 6:  # executable, anonymous (no file name)
                continue
            lo, hi = (int(v, 16) for v in parts[0].split("-"))
            if hi - lo <= 64 << 20:
                (args.code / f"code_{lo:x}.bin").write_bytes(ctypes.string_at(lo, hi - lo))
                dumped += 1
    print(json.dumps({"pass": args.pass_, "objects": list(objects), "size": args.size, "threads": args.threads,
                      "seconds_per_pass": round(seconds, 4), "mappings_dumped": dumped, "code": str(args.code)}))


def report(args) -> None:
    script = subprocess.run(["perf", "script", "-i", str(args.data), "-F", "ip,dso"], capture_output=True,
                            text=True, check=True).stdout
    samples = Counter()
    for line in script.splitlines():
        parts = line.split()
        if parts and ".so" not in line and "kernel" not in line:
            samples[int(parts[0], 16)] += 1
    total = sum(samples.values()) or 1
    regions = []
    for path in sorted(args.code.glob("code_*.bin")):
        lo = int(path.stem.split("_")[1], 16)
        hi = lo + path.stat().st_size
        regions.append((sum(c for a, c in samples.items() if lo <= a < hi), lo, path))
    regions.sort(reverse=True)
    print(f"{total} samples in JIT code")
    for count, lo, path in regions[:5]:
        print(f"  {count / total:6.1%}  {lo:#x}  {path.name}")
    count, lo, path = regions[0]
    asm = subprocess.run(["objdump", "-D", "-b", "binary", "-m", "i386:x86-64", f"--adjust-vma={lo:#x}",
                          str(path)], capture_output=True, text=True, check=True).stdout.splitlines()
    rows = []
    for line in asm:
        try:
            address = int(line.split(":")[0].strip(), 16)
        except ValueError:
            continue
        rows.append((samples.get(address, 0), line.strip()))
    window = args.window
    starts = sorted(range(0, max(1, len(rows) - window), window), key=lambda i: -sum(c for c, _ in rows[i:i + window]))
    for start in sorted(starts[:args.windows]):
        share = sum(c for c, _ in rows[start:start + window]) / max(count, 1)
        print(f"\n--- instructions {start}-{start + window}: {share:.1%} of the mapping's samples")
        for c, line in rows[start:start + window]:
            if c >= args.min_samples:
                print(f"{c:6d}  {line[:110]}")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="render a pass repeatedly, then dump the JIT code (run under perf record)")
    r.add_argument("--pass", dest="pass_", choices=("static", "final", "animated"), default="animated")
    r.add_argument("--objects", default="", help="animated objects, comma-separated (default: all)")
    r.add_argument("--size", type=int, default=800)
    r.add_argument("--frame", type=int, default=10)
    r.add_argument("--yaw", type=float, default=0.0)
    r.add_argument("--pitch", type=float, default=-10.0)
    r.add_argument("--repeat", type=int, default=40)
    r.add_argument("--threads", type=int, default=1)
    r.add_argument("--code", type=Path, default=DEFAULT_CODE)
    p = sub.add_parser("report", help="samples per JIT mapping and the hottest instructions")
    p.add_argument("data", type=Path, help="perf.data of a `run`")
    p.add_argument("--code", type=Path, default=DEFAULT_CODE)
    p.add_argument("--window", type=int, default=100, help="instructions per window")
    p.add_argument("--windows", type=int, default=4, help="windows shown")
    p.add_argument("--min-samples", type=int, default=20, help="instructions with fewer samples are not shown")
    args = parser.parse_args(argv)
    run(args) if args.command == "run" else report(args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
