"""The compile pool (refrender/precompile.py): when it starts, how it shares the programs,
what a helper draws and reports, and that a render with it gives the bytes a render
without it gives."""

import pickle
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from refrender import compile_notice, precompile
from refrender.cli import main
from refrender.scene.config import load_config


# --- the shares: no process, no timing -----------------------------------------------------------

SCENE_PROGRAMS = 9


def test_the_programs_are_the_scenes():
    """precompile.PROGRAMS and COMPILE_S are the program table's (each program's compile_s),
    in order, each with a measured cost."""
    from refrender.scene.shaders.programs import SCENE_PROGRAMS as programs

    assert precompile.PROGRAMS == tuple(programs) and len(precompile.PROGRAMS) == SCENE_PROGRAMS
    assert precompile.COMPILE_S == {n: p.compile_s for n, p in programs.items()}
    assert all(s > 0 for s in precompile.COMPILE_S.values())
    with pytest.raises(AttributeError):
        precompile.NOT_A_NAME


def test_the_partition_is_longest_first_balanced_and_deterministic():
    costs = {"a": 9.0, "b": 7.0, "c": 6.0, "d": 5.0, "e": 4.0, "f": 2.0}
    assert precompile.partition(costs, 1) == [("a", "b", "c", "d", "e", "f")]
    assert precompile.partition(costs, 2) == [("a", "d", "f"), ("b", "c", "e")]             # 16 against 17
    assert precompile.partition(costs, 2, pinned=10.0) == [("c", "d"), ("a", "b", "e", "f")]  # 21 against 22
    assert precompile.partition(costs, 8) == [("a",), ("b",), ("c",), ("d",), ("e",), ("f",), (), ()]
    assert precompile.partition({"x": 1.0, "w": 1.0}, 2) == [("w",), ("x",)]                  # ties: by name
    for processes in range(1, 10):
        for pinned in (0.0, 3.0, 10.0):
            shares = precompile.partition(costs, processes, pinned)
            assert shares == precompile.partition(dict(reversed(costs.items())), processes, pinned)
            assert sorted(n for s in shares for n in s) == sorted(costs) and len(shares) == processes
            loads = [sum(costs[n] for n in s) + (pinned if k == 0 else 0.0) for k, s in enumerate(shares)]
            # longest-first greedy: the busiest process exceeds the idlest by at most one job
            # (or by the command's own work where that alone is more)
            assert max(loads) - min(loads) <= max(max(costs.values()), pinned)
    with pytest.raises(ValueError):
        precompile.partition(costs, 0)


def test_the_pools_shares_by_core_count():
    """One process: everything in the command. Two: the command's generators and programs
    against the helper's, no worse balanced than the single helper's fixed split (final,
    bubble, ray). Ten or more: every program a process of its own, the command the
    generators (the pool never grows past programs + 1)."""
    cost = precompile.COMPILE_S
    assert precompile.shares(1) == [tuple(sorted(cost, key=lambda n: (-cost[n], n)))]
    own, helper = precompile.shares(2)

    def spread(own, helper):
        a = precompile.GENERATORS_S + sum(cost[n] for n in own)
        return max(a, sum(cost[n] for n in helper))

    # the fixed split with the programs added since (snow, fish) on the command's side, the lighter one
    assert spread(own, helper) <= spread(("sea", "sand", "rock", "seaweed", "snow", "fish"), ("final", "bubble", "ray"))
    assert precompile.shares(10) == precompile.shares(16) == [()] + [(n,) for n in sorted(
        cost, key=lambda n: (-cost[n], n))]


slow = pytest.mark.slow  # the compile pool in subprocesses


def test_the_helper_starts_only_on_a_cold_cache_with_two_cores(tile_kernels, monkeypatch):
    monkeypatch.setenv("REFRENDER_COMPILE_HELPER", "1")
    monkeypatch.setattr(precompile, "_cores", lambda: 2)
    assert precompile.wanted()                                   # no cache folder yet
    for k in range(SCENE_PROGRAMS - 1):
        tile_kernels.add(f"shade_tiles_{k:024x}")
    tile_kernels.add("shade_vertex_rows_0")                      # not a tile kernel
    tile_kernels.add("shade_tiles_old", current=False)           # an older version's
    assert precompile.cached_tile_kernels() == SCENE_PROGRAMS - 1 and precompile.wanted()
    tile_kernels.add("shade_tiles_last")
    assert not precompile.wanted()                               # every program cached
    tile_kernels.remove("shade_tiles_last")
    monkeypatch.setattr(precompile, "_cores", lambda: 1)
    assert not precompile.wanted()                               # nothing to share the work with
    monkeypatch.setattr(precompile, "_cores", lambda: 2)
    monkeypatch.setenv("REFRENDER_COMPILE_HELPER", "0")
    assert not precompile.wanted()


@slow
def test_the_helper_process_draws_and_reports_only_what_it_compiled():
    """With the suite's cache its programs may be compiled already; either way it exits 0
    and its stdout holds one line per function compiled, one per program (at most its three)."""
    cfg = load_config(None)
    r = subprocess.run([sys.executable, "-m", "refrender.precompile"], capture_output=True, text=True,
                       input=pickle.dumps((cfg, 10.0, -5.0, ("final", "bubble", "ray"))).hex(), timeout=600)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert set(lines) <= {precompile.DONE, precompile.FUNCTION} and lines.count(precompile.DONE) <= 3


def test_what_the_helper_compiled_is_counted_while_a_notice_is_active(tile_kernels):
    import io

    compile_notice.program_compiled_elsewhere()                  # no notice: nothing happens
    out = io.StringIO()
    with compile_notice.compile_notice(programs=7, stream=out, clock=lambda: 0.0):
        compile_notice.function_compiled_elsewhere()
        compile_notice.program_compiled_elsewhere()
        compile_notice.program_compiled_elsewhere()
    assert out.getvalue().splitlines() == [f"{compile_notice.MESSAGE}: {k}/7 programs, {n} functions, 0 s"
                                           for k, n in ((0, 0), (1, 2), (2, 3))]


@pytest.fixture
def started(monkeypatch):
    """The helpers the test's commands start, in order (precompile.Helper, watched)."""
    helpers = []

    class Watched(precompile.Helper):
        def __init__(self, *args):
            super().__init__(*args)
            helpers.append(self)

    monkeypatch.setattr(precompile, "Helper", Watched)
    return helpers


@slow
@pytest.mark.parametrize("command, cores", [("render", 2), ("animate", 2), ("render", 16)])
def test_a_render_with_the_pool_gives_the_same_bytes(tmp_path, monkeypatch, started, command, cores):
    """The pool is forced on (the suite's cache is warm, so it compiles little or nothing):
    the command starts its helpers (one on two cores, one per program on sixteen), does its
    own share, waits, and writes what it writes without them."""
    monkeypatch.setattr(precompile, "_cores", lambda: cores)
    outputs = []
    for helper in (True, False):
        monkeypatch.setattr(precompile, "wanted", lambda: helper)
        out = tmp_path / f"{helper}.{'png' if command == 'render' else 'gif'}"
        extra = ["--frames", "2"] if command == "animate" else ["--frame", "2"]
        assert main([command, "--size", "24", "--yaw", "30", "-q", "-o", str(out), *extra]) == 0
        outputs.append(out.read_bytes() if command == "animate" else np.asarray(Image.open(out)).tobytes())
    assert [h.programs for h in started] == precompile.shares(cores)[1:]
    assert all(h.proc.returncode == 0 for h in started)
    assert outputs[0] == outputs[1]


@slow
def test_a_helper_that_fails_is_ignored(tmp_path, monkeypatch):
    real_popen = subprocess.Popen

    def failing(cmd, **kwargs):
        return real_popen([sys.executable, "-c", "import sys; sys.stdin.read(); sys.exit(3)"], **kwargs)

    monkeypatch.setattr(precompile.subprocess, "Popen", failing)
    monkeypatch.setattr(precompile, "wanted", lambda: True)
    out = tmp_path / "u.png"
    assert main(["render", "--size", "24", "-q", "-o", str(out)]) == 0
    assert np.asarray(Image.open(out)).shape == (24, 24, 3)


def test_no_interpreter_to_start_means_no_helper(monkeypatch):
    def missing(cmd, **kwargs):
        raise FileNotFoundError(cmd[0])

    monkeypatch.setattr(precompile.subprocess, "Popen", missing)
    monkeypatch.setattr(precompile, "wanted", lambda: True)
    monkeypatch.setattr(precompile, "_cores", lambda: 4)
    with precompile.compile_pool(load_config(None)) as pool:
        assert pool.helpers == []           # the command compiles the rest when it needs it


def test_compile_helper_0_turns_the_pool_off(monkeypatch):
    """Even where a size is asked for (refrender warm --jobs 4): one process."""
    monkeypatch.setenv("REFRENDER_COMPILE_HELPER", "0")
    monkeypatch.setattr(precompile, "_cores", lambda: 4)
    with precompile.compile_pool(load_config(None), processes=4) as pool:
        assert pool.helpers == [] and pool.own == ()


@slow
@pytest.mark.parametrize("command", ["render", "animate"])
def test_a_config_the_scene_refuses_stops_the_helper_started_before_the_check(tmp_path, monkeypatch, capsys,
                                                                               started, command):
    """The helper starts before check_scene (its generators compile meanwhile): a config that
    check_scene refuses still ends in one line and exit 2, writes nothing, and stops it."""
    monkeypatch.setattr(precompile, "wanted", lambda: True)
    monkeypatch.setattr(precompile, "_cores", lambda: 2)
    cfg = tmp_path / "crowded.cfg"
    cfg.write_text("rocksNum=1000\nrockSize=40.0\n")
    out = tmp_path / ("u.png" if command == "render" else "u.gif")
    assert main([command, "--config", str(cfg), "--size", "24", "-q", "-o", str(out)]) == 2
    err = [line for line in capsys.readouterr().err.splitlines() if not line.startswith(compile_notice.MESSAGE)]
    assert len(err) == 1 and "rockSize" in err[0] and "fit" in err[0]
    assert not out.exists()
    assert len(started) == 1 and started[0].proc.poll() is not None
