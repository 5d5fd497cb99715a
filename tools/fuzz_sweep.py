"""A fuzz sweep of the config loader and the commands: a script, not a test.

    python tools/fuzz_sweep.py [--seed 13] [--loader 12000] [--check 300] [--render 300]
                               [--boundary] [--timeout 600]

1. --loader mutated configs through refrender.scene.config.parse_config (in-process):
   each is accepted, refused with a UserError naming a line, or "crashed" (any other
   exception: a bug).
2. --check of the accepted ones through `refrender config check` and --render through
   `refrender render --size 32` (one subprocess each, so that each peak RSS is its own),
   the configs with the largest cost estimate (refrender.scene.config.limits.estimate) first,
   then random ones; --boundary adds configs at every combined limit and keyword maximum.
Prints one JSON object: counts, exit statuses, tracebacks seen, and the worst wall time
and peak RSS of an accepted config's render, with the config that gave them.

tests/scene/test_fuzz_config.py runs ``mutated_configs`` (the same mutations) as a test.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

NAMES = None  # keyword names, filled on first use


def _keywords():
    global NAMES
    from refrender.scene.config.keywords import KEYWORDS

    if NAMES is None:
        NAMES = [kw.name for kw in KEYWORDS] + ["sHeigh"]
    return KEYWORDS


def _value(rng, kw) -> str:
    """A value for kw: mostly plausible, often at an edge, sometimes garbage."""
    pick = rng.integers(0, 12)
    lo, hi = kw.lo, kw.hi
    if pick == 0 and hi is not None:
        return repr(hi) if kw.type != "uint" else str(int(hi))
    if pick == 1 and hi is not None:
        return str(int(hi) + 1) if kw.type == "uint" else repr(float(hi) * 1.0001 + 1e-9)
    if pick == 2 and lo is not None:
        return str(int(lo)) if kw.type == "uint" else repr(float(lo))
    if pick == 3:
        return "1" + "0" * int(rng.choice([3, 5, 19, 40, 400, 5000]))
    if pick == 4:
        return str(rng.choice(["1e30", "3.5e38", "-3.4e38", "1e-37", "1e-45", "-0", "nan", "-inf", "1e999",
                               "0.0", "007", "+5", "1_0", "0x10", ".5", "5."]))
    if pick == 5:
        return str(int(rng.integers(0, 20000)))
    if pick == 6:
        junk = rng.integers(32, 127, size=int(rng.integers(1, 12))).astype(np.uint8).tobytes().decode()
        return junk
    if pick == 7:
        return "9" * int(rng.choice([50, 1000, 100000]))
    if kw.type == "vec3":
        return ",".join(repr(float(v)) for v in rng.uniform(-2, 2, size=3))
    if kw.type == "uint":
        top = 100 if hi is None else min(int(hi), 100000)
        return str(int(rng.integers(int(lo or 0), top + 1)))
    return repr(float(rng.uniform(-10, 300)))


def _mutate_lines(rng, lines: list[str]) -> list[str]:
    kws = _keywords()
    choice = rng.integers(0, 14)
    i = int(rng.integers(0, len(lines))) if lines else 0
    if choice <= 5 or not lines:  # set a keyword (most mutations)
        kw = kws[int(rng.integers(0, len(kws)))]
        name = kw.name if rng.uniform() < 0.95 else NAMES[int(rng.integers(0, len(NAMES)))]
        lines.insert(i, f"{name}={_value(rng, kw)}")
    elif choice == 6:
        del lines[i]
    elif choice == 7:
        lines.insert(i, lines[i])  # a duplicate
    elif choice == 8:
        lines[i] = lines[i].replace("=", " = ", 1)
    elif choice == 9:
        lines[i] = lines[i] + rng.choice(["  # note", "#glued", "\t#tab", " # \x1b[31m"])
    elif choice == 10:
        lines[i] = lines[i].lower() if rng.uniform() < 0.5 else "  " + lines[i] + "  "
    elif choice == 11:
        ch = str(rng.choice(["\x00", "\x0b", "\x0c", "\x1b", "\x85", "\u2028", "\x7f", "\t", "é"]))
        k = int(rng.integers(0, len(lines[i]) + 1))
        lines[i] = lines[i][:k] + ch + lines[i][k:]
    elif choice == 12:
        lines.insert(i, "#" + lines[i])
    else:
        lines[i] = lines[i][: int(rng.integers(0, len(lines[i]) + 1))]
    return lines


def _encode(rng, lines: list[str]) -> bytes:
    ending = str(rng.choice(["\n", "\r\n", "\r", "mixed"]))
    if ending == "mixed":
        text = "".join(line + str(rng.choice(["\n", "\r\n", "\r"])) for line in lines)
    else:
        text = ending.join(lines) + (ending if rng.uniform() < 0.8 else "")
    data = text.encode("utf-8")
    if rng.uniform() < 0.03:
        data = b"\xef\xbb\xbf" + data
    if rng.uniform() < 0.03 and data:
        k = int(rng.integers(0, len(data)))
        data = data[:k] + bytes([int(rng.integers(128, 256))]) + data[k:]
    return data


def mutated_configs(seed: int, count: int):
    """``count`` config files as bytes, each a few mutations of a small or a full config."""
    from refrender.scene.config import DEFAULT_PATH

    full = DEFAULT_PATH.read_text(encoding="utf-8").splitlines()
    rng = np.random.default_rng(seed)
    for _ in range(count):
        lines = list(full) if rng.uniform() < 0.3 else []
        for _ in range(int(rng.integers(1, 5))):
            lines = _mutate_lines(rng, lines)
        yield _encode(rng, lines)


def classify(data: bytes):
    """("accepted", cfg) | ("refused", message) | ("crashed", repr)."""
    from refrender.errors import UserError
    from refrender.scene.config import parse_config

    try:
        return "accepted", parse_config(data, "fuzz.cfg")
    except UserError as exc:
        return "refused", str(exc)
    except Exception as exc:  # what the sweep is looking for
        return "crashed", f"{type(exc).__name__}: {str(exc)[:200]}"


def boundary_configs() -> list[dict]:
    """Configs at the edges: every combined limit at its maximum, every count keyword at its own."""
    return [
        dict(bGenNum=100, bubblesPerGen=10000), dict(bGenNum=10000, bubblesPerGen=100),
        dict(sClustersNum=2, swNum=10000), dict(sClustersNum=10000, swNum=2),
        dict(sandGrid=2048), dict(rocksNum=19, rockGrid=512, sandGrid=1, srFog=1000.0),
        dict(swObj=10000, sWidth=47.0, swTexSize=4096, sHeight=4096.0),
        dict(texSize=4096), dict(textureWHD=256, pointsNum=100000), dict(textureWHD=256, pointsNum=1),
        dict(bubbleTexSize=1024, rayTexSize=1024), dict(raysNum=100000, rayLifeMin=1, rayLifeMax=1),
        dict(rocksNum=1000, srFog=400.0), dict(rocksNum=1000, srFog=320.0), dict(rocksNum=80),
        dict(swQuadWidth=1e30, rocksNum=30, sClustersNum=50, swNum=100),
        dict(spPersist=1e-30, spOctaves=16), dict(rpPersist=1e30, rpOctaves=16), dict(srFog=3.4e38),
        dict(swClusterRadius=3.4e38), dict(bDepth=-3.4e38), dict(wLvlHeight=3.4e38), dict(timeStep=10.0),
        dict(bubbleRise=1e-38), dict(stretch=3.4e38), dict(sandExtent=3.4e38), dict(rockSize=1e-38),
    ]


def _run(cmd: list[str], timeout: float) -> dict:
    """Run cmd; its exit status, wall time, stderr and its own peak RSS (os.wait4)."""
    with tempfile.TemporaryFile() as err:
        start = time.perf_counter()
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=err)
        while True:
            pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
            if pid:
                break
            if time.perf_counter() - start > timeout:
                proc.kill()
                pid, status, usage = os.wait4(proc.pid, 0)
                break
            time.sleep(0.05)
        proc.returncode = os.waitstatus_to_exitcode(status)
        err.seek(0)
        return {"rc": proc.returncode, "seconds": time.perf_counter() - start, "rss_mib": usage.ru_maxrss / 1024.0,
                "err": err.read().decode(errors="replace")}


def _cli(folder: Path, index: int, text: bytes, render: bool, timeout: float) -> dict:
    cfg = folder / f"c{index}.cfg"
    cfg.write_bytes(text)
    cmd = [sys.executable, "-m", "refrender"] + (
        ["render", "--size", "32", "-q", "--config", str(cfg), "-o", str(folder / f"c{index}.png")]
        if render else ["config", "check", str(cfg)])
    out = _run(cmd, timeout)
    out["traceback"] = "Traceback" in out["err"]
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--seed", type=int, default=13)
    p.add_argument("--loader", type=int, default=12000)
    p.add_argument("--check", type=int, default=300)
    p.add_argument("--render", type=int, default=300)
    p.add_argument("--boundary", action="store_true")
    p.add_argument("--timeout", type=float, default=600.0)
    args = p.parse_args(argv)
    from refrender.scene.config import format_config
    from refrender.scene.config.limits import estimate

    counts = {"accepted": 0, "refused": 0, "crashed": 0}
    crashes, accepted = [], []
    start = time.perf_counter()
    for data in mutated_configs(args.seed, args.loader):
        kind, what = classify(data)
        counts[kind] += 1
        if kind == "crashed":
            crashes.append(what)
        elif kind == "accepted":
            accepted.append((estimate(what, 32)["seconds"], format_config(what, comments=False).encode()))
    result = {"loader": counts, "loader_seconds": round(time.perf_counter() - start, 1), "crashes": crashes[:20]}
    rng = np.random.default_rng(args.seed)
    accepted.sort(key=lambda item: -item[0])
    heavy = accepted[: args.render // 3]
    rest = [accepted[i] for i in rng.permutation(len(accepted))[: args.render - len(heavy)]]
    texts = [t for _, t in heavy + rest]
    extra = []
    if args.boundary:
        from refrender.scene.config import Config

        extra = [format_config(Config(**b), comments=False).encode() for b in boundary_configs()]
    jobs = [(t, False) for t in texts[: args.check] + extra] + [(t, True) for t in texts + extra]
    result["cli"] = _sweep_cli(jobs, args.timeout)
    result["cli"]["configs"] = {"checked": len(texts[: args.check] + extra), "rendered": len(texts + extra),
                                "boundary": len(extra)}
    print(json.dumps(result, indent=1))
    return 0


def _sweep_cli(jobs: list, timeout: float) -> dict:
    out = {"check": {}, "render": {}, "tracebacks": [], "check_ok_render_refused": [],
           "worst_seconds": None, "worst_rss_mib": None}
    checked = {}
    with tempfile.TemporaryDirectory() as tmp:
        for i, (text, render) in enumerate(jobs):
            r = _cli(Path(tmp), i, text, render, timeout)
            table = out["render" if render else "check"]
            table[str(r["rc"])] = table.get(str(r["rc"]), 0) + 1
            if not render:
                checked[text] = r["rc"]
            elif r["rc"] == 2 and checked.get(text) == 0:  # a check that config check missed
                out["check_ok_render_refused"].append({"config": _changed(text), "err": r["err"][-500:]})
            if r["traceback"] or r["rc"] not in (0, 2):
                out["tracebacks"].append({"config": _changed(text), "err": r["err"][-1500:], "rc": r["rc"]})
            if render and r["rc"] == 0:
                for key, value in (("worst_seconds", r["seconds"]), ("worst_rss_mib", r["rss_mib"])):
                    if out[key] is None or value > out[key]["value"]:
                        out[key] = {"value": round(value, 1), "config": _changed(text)}
            print(i, "render" if render else "check", r["rc"], round(r["seconds"], 1), round(r["rss_mib"]),
                  file=sys.stderr, flush=True)
    return out


def _changed(text: bytes) -> dict:
    """The settings of a canonical config text that differ from the defaults."""
    from refrender.scene.config import Config, parse_config

    cfg, default = parse_config(text), Config()
    return {k: v for k, v in cfg.items() if v != getattr(default, k)}


if __name__ == "__main__":
    sys.exit(main())
