"""`refrender config check|show|keywords` (issue 3 deliverable 1): exit codes, messages, round trip."""

import subprocess
import sys

import pytest

from refrender.cli import main
from refrender.scene.config import DEFAULT_PATH, load_config

BAD = "# a scene\nwinSize=800\ntextureWHD=80x\n"


def write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return str(path)


def test_check_ok(tmp_path, capsys):
    path = write(tmp_path, "scene.cfg", "winSize=64\nsHeigh=10\n")
    assert main(["config", "check", path]) == 0
    assert capsys.readouterr().out == f"{path}: ok\n"


def test_check_bad_exits_2_with_the_message(tmp_path, capsys):
    path = write(tmp_path, "scene.cfg", BAD)
    assert main(["config", "check", path]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err == (f"refrender: error: {path}:3: textureWHD: expected an unsigned integer "
                            "(decimal digits only), got '80x'\n")


def test_check_several_files_reports_each(tmp_path, capsys):
    good = write(tmp_path, "good.cfg", "winSize=64\n")
    bad = write(tmp_path, "bad.cfg", BAD)
    assert main(["config", "check", good, bad, str(tmp_path / "missing.cfg")]) == 2
    captured = capsys.readouterr()
    assert captured.out == f"{good}: ok\n"
    assert f"{bad}:3: textureWHD:" in captured.err
    assert "missing.cfg: no such config file" in captured.err


def test_show_default_prints_the_shipped_file(capsys):
    assert main(["config", "show"]) == 0
    assert capsys.readouterr().out == DEFAULT_PATH.read_text(encoding="utf-8")


def test_show_round_trip(tmp_path, capsys):
    path = write(tmp_path, "scene.cfg", "winSize=96  # small\nsHeigh=33.25\nlightDir=0,1,1e-3\nstretch=0.3\n")
    assert main(["config", "show", path]) == 0
    shown = capsys.readouterr().out
    again = write(tmp_path, "shown.cfg", shown)
    assert load_config(again) == load_config(path)
    assert "winSize=96\n" in shown and "sHeight=33.25\n" in shown and "lightDir=0.0,1.0,0.001\n" in shown
    assert main(["config", "show", again]) == 0
    assert capsys.readouterr().out == shown  # the canonical form is a fixed point


def test_show_no_comments_and_digest(tmp_path, capsys):
    path = write(tmp_path, "scene.cfg", "winSize=96\n")
    assert main(["config", "show", "--no-comments", path]) == 0
    bare = capsys.readouterr().out
    assert not any(line.startswith("#") or not line for line in bare.splitlines())
    assert bare.startswith("winSize=96\ntextureWHD=32\n")
    assert main(["config", "show", "--digest", path]) == 0
    assert capsys.readouterr().out == load_config(path).digest() + "\n"


def test_show_bad_file_exits_2(tmp_path, capsys):
    assert main(["config", "show", str(tmp_path)]) == 2
    assert "is a directory, expected a config file" in capsys.readouterr().err


def test_keywords_prints_the_tables(capsys):
    assert main(["config", "keywords"]) == 0
    out = capsys.readouterr().out
    assert "| `winSize` | uint | `800` | 1 to 4096 |" in out
    assert "| `sHeight` (alias `sHeigh`) |" in out


@pytest.mark.parametrize("argv", [["config", "--help"], ["config", "check", "--help"],
                                  ["config", "show", "--help"], ["config", "keywords", "--help"]])
def test_help(argv, capsys):
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 0
    assert "usage: refrender config" in capsys.readouterr().out


def test_config_without_action_prints_help(capsys):
    assert main(["config"]) == 0
    out = capsys.readouterr().out
    assert "check" in out and "show" in out


def test_subprocess_bad_file_exit_2_without_traceback(tmp_path):
    path = write(tmp_path, "scene.cfg", "winSize = 800\n")
    result = subprocess.run([sys.executable, "-m", "refrender", "config", "check", path],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 2
    assert result.stdout == ""
    assert result.stderr == f"refrender: error: {path}:1: 'winSize = 800': no spaces around '=' (write winSize=800)\n"
    assert "Traceback" not in result.stderr
