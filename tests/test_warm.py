"""``refrender warm`` (refrender/commands/warm.py): it compiles on an empty cache what a
render then only loads, says so in one line on a warm cache, and refuses bad input in one
line with status 2. No timing: tools/bench_cold_start.py measures."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

from refrender import precompile
from refrender.cli import main
from refrender.compile_notice import MESSAGE, TILE_KERNEL

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("argv, words", [(["--jobs", "0"], "--jobs 0: expected 1 to"),
                                         (["--jobs", "65"], "--jobs 65: expected 1 to"),
                                         (["--config", "no/such.cfg"], "no/such.cfg")])
def test_bad_input_is_one_line_and_status_2(capsys, argv, words):
    assert main(["warm", "-q", *argv]) == 2
    out = capsys.readouterr()
    assert out.out == "" and len(out.err.splitlines()) == 1
    assert out.err.startswith("refrender: error: ") and words in out.err


def test_the_help_says_what_it_compiles_where_and_when(capsys):
    with pytest.raises(SystemExit):
        main(["warm", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    for words in ("nine programs", "asset generators", "refrender cache path", "CI job", "--jobs N",
                  "usable cores", "With a warm cache"):
        assert words in text, words


def _run(argv, cache, **env):
    run_env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "REFRENDER_PROGRESS")}
    run_env.update(REFRENDER_CACHE_DIR=str(cache), PYTHONPATH=str(ROOT), **env)
    r = subprocess.run([sys.executable, "-m", "refrender", *argv], cwd=cache.parent, env=run_env,
                       capture_output=True, text=True, timeout=1200)
    assert r.returncode == 0, r.stderr
    return r


def _entries(cache: Path) -> dict[str, int]:
    """Every numba cache file (index and data) under ``cache``, with its size."""
    return {p.relative_to(cache).as_posix(): p.stat().st_size for p in cache.rglob("*") if p.suffix in (".nbi", ".nbc")}


@pytest.mark.slow   # a cold compile of the whole pipeline (a minute or two on two cores)
def test_warm_on_an_empty_cache_leaves_nothing_for_a_render_to_compile(tmp_path):
    """--jobs 8: every program compiled by a helper over stand-in assets, the generators by
    the command. Each generated kernel then has exactly one compiled signature (a stand-in of
    another type would have left the command's fill-in pass a second one), a render and an
    animation after it compile nothing (no notice, no new cache file), and warm again says
    in one line that the cache is warm."""
    cache = tmp_path / "cache"
    r = _run(["warm", "--jobs", "8"], cache, REFRENDER_COMPILE_HELPER="1")
    assert MESSAGE in r.stderr and f"{len(precompile.PROGRAMS)}/{len(precompile.PROGRAMS)} programs" in r.stderr
    assert r.stdout.splitlines() == [f"{cache}: the pipeline is compiled (8 processes)"]
    entries = _entries(cache)
    tiles = [name for name in entries if Path(name).name.startswith(TILE_KERNEL)]
    assert len([n for n in tiles if n.endswith(".nbi")]) == len(precompile.PROGRAMS)
    assert len([n for n in tiles if n.endswith(".nbc")]) == len(precompile.PROGRAMS)
    for argv in (["render", "--size", "16", "-o", "x.png"], ["animate", "--frames", "3", "--size", "16", "-o", "x.gif"]):
        r = _run(argv, cache)
        assert MESSAGE not in r.stderr, r.stderr
    assert _entries(cache) == entries
    r = _run(["warm"], cache)
    assert r.stdout.splitlines() == [f"{cache}: the kernel cache is warm already, nothing to compile"]
    assert MESSAGE not in r.stderr


@pytest.mark.slow   # loads the whole pipeline (compiles it where the suite's cache is cold)
def test_compile_helper_0_warms_in_one_process(monkeypatch, capsys):
    """REFRENDER_COMPILE_HELPER=0: no helper, whatever --jobs says; it still compiles or
    loads everything and exits 0."""
    started = []
    monkeypatch.setattr(precompile, "Helper", lambda *args: started.append(args))
    monkeypatch.setenv("REFRENDER_COMPILE_HELPER", "0")
    assert main(["warm", "--jobs", "4", "-q"]) == 0
    assert started == []
    out = capsys.readouterr().out
    assert out.endswith(("nothing to compile\n", "(1 process)\n"))
