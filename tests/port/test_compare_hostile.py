"""Hostile input for `refrender compare` and the other files refrender reads from outside
(tests/port/hostile_runs.py builds each case from the reference run): exit status 2, one
line on stderr naming the file and the reason, no traceback, nothing on stdout; the cases
that would hang or take gigabytes run in a child under an address-space limit and a timeout."""

import json
import os
import shutil
import tempfile
import zlib

import numpy as np
import pytest

from refrender.errors import UserError
from refrender.inputfiles import CAPS, TERMINAL_MAX, for_terminal, parse_json, parse_toml
from refrender.port import layout
from tests.port.conftest import cli, edit_run_json
from tests.port.hostile_runs import BOMB, CASES, build, chunk, run_limited, with_chunk_after_ihdr


def check_refused(case, rc, out, err):
    lines = err.strip().splitlines()
    assert rc == 2 and out == "" and "Traceback" not in err, (case.name, rc, out[-300:], err[-1500:])
    assert len(lines) == 1 and lines[0].startswith("refrender: error: "), (case.name, err[-1500:])
    assert case.file in lines[0] and case.reason in lines[0], (case.name, lines[0])
    assert len(lines[0]) < 600 and "\x1b" not in lines[0]


@pytest.mark.parametrize("case", [c for c in CASES if not c.limited], ids=lambda c: c.name)
def test_a_hostile_input_is_one_line_and_exit_2(capsys, reference_run, tmp_path, case):
    argv = build(case, reference_run, tmp_path)
    check_refused(case, *cli(capsys, *argv))


def test_the_cases_that_would_hang_or_fill_memory(reference_run, tmp_path):
    """FIFOs, /dev/zero, 2 GiB sparse files, headers declaring 10^12 elements or 10^10 pixels,
    a text-chunk bomb: in one child process, 1 GiB of address space and a timeout for all."""
    cases = [c for c in CASES if c.limited]
    results = run_limited([build(c, reference_run, tmp_path) for c in cases])
    for case, got in zip(cases, results):
        check_refused(case, got["rc"], got["out"], got["err"])


def test_every_rule_has_its_case():
    names = {c.name for c in CASES}
    assert len(names) == len(CASES)
    for word in ("link", "fifo", "folder", "dev-zero", "sparse", "nested", "digits", "infinity", "nan", "1e308",
                 "pitch-500", "version-true", "stage-name-a-dict", "npy-10-to-the-12", "pickle", "png-100000",
                 "png-16-bit", "ztxt", "profile", "config", "sweep"):
        assert any(word in n for n in names), word


# ----------------------------------------------------------------------------- what is still accepted

def test_links_inside_the_run_folder_are_followed(reference_run, tmp_path):
    folder = tmp_path / "run"
    shutil.copytree(reference_run, folder)
    (folder / "frame.png").unlink()
    os.symlink("final/all.png", folder / "frame.png")
    run = layout.read_run(folder, [layout.STAGES["frame"], layout.STAGES["final/all"]])
    assert np.array_equal(run.arrays["frame"], run.arrays["final/all"])
    linked = tmp_path / "linked"   # the folder itself may be a link: the rule is about what is inside it
    os.symlink(folder, linked)
    assert layout.read_run(linked, [layout.STAGES["frame"]]).size == 48


@pytest.mark.parametrize("kind", [b"zTXt", b"iCCP", b"iTXt"])
def test_a_small_bomb_in_an_ancillary_chunk_is_never_decompressed(reference_run, tmp_path, kind):
    """64 MiB of zeros in 64 KB (a zTXt, iCCP or compressed iTXt): within the ancillary cap,
    skipped unread, so the image reads as it is (Pillow alone refuses it: over its MAX_TEXT_CHUNK)."""
    folder = tmp_path / "run"
    shutil.copytree(reference_run, folder)
    body = b"k\0\0" + BOMB if kind != b"iTXt" else b"k\0\1\0\0\0" + BOMB
    (folder / "frame.png").write_bytes(with_chunk_after_ihdr(kind, body)(reference_run))
    got = layout.read_run(folder, [layout.STAGES["frame"]]).arrays["frame"]
    assert np.array_equal(got, layout.read_run(reference_run, [layout.STAGES["frame"]]).arrays["frame"])


def test_an_interlaced_png_and_several_idats_read_the_same(reference_run, tmp_path):
    """PNG allows both (PNG spec sections 8 and 10); the layout asks only RGBA 8-bit."""
    from PIL import Image

    want = layout.read_run(reference_run, [layout.STAGES["frame"]]).arrays["frame"]
    folder = tmp_path / "run"
    shutil.copytree(reference_run, folder)
    Image.fromarray(want, "RGBA").save(folder / "frame.png", interlace=1)
    assert np.array_equal(layout.read_run(folder, [layout.STAGES["frame"]]).arrays["frame"], want)
    png = (reference_run / "frame.png").read_bytes()
    rows = b"".join(b"\0" + row.tobytes() for row in want)
    data = zlib.compress(rows)
    split = png[:33] + chunk(b"IDAT", data[:100]) + chunk(b"IDAT", data[100:]) + chunk(b"IEND", b"")
    (folder / "frame.png").write_bytes(split)
    assert np.array_equal(layout.read_run(folder, [layout.STAGES["frame"]]).arrays["frame"], want)


# ----------------------------------------------------------------------------- the terminal and --report

def test_run_json_text_is_escaped_and_cut_on_the_terminal(capsys, run_copy):
    evil = "llvmpipe\x1b[2J\r\nFAKE: PASS\x9b\u2028" + "y" * 900
    edit_run_json(run_copy, lambda m: m["gl"].update(GL_RENDERER=evil))
    rc, out, err = cli(capsys, "compare", run_copy, "--stages", "gbuffer/posx/depth", "-q")
    assert rc == 0, err
    assert out.count("\n") == 1 and out.startswith("PASS: 1 of 1 stages")
    assert "\x1b" not in out and "\r" not in out and "\x9b" not in out and "\u2028" not in out
    assert "llvmpipe\\x1b[2J\\r\\nFAKE: PASS\\x9b\\u2028yyy" in out and len(out) < 80 + TERMINAL_MAX


def test_for_terminal_escapes_every_control_character():
    assert for_terminal("a\x00b\x07c\x7fd\x85e\x1bf\u202eg") == "a\\x00b\\x07c\\x7fd\\x85e\\x1bf\\u202eg"
    assert for_terminal("café ünï") == "café ünï"
    long = for_terminal("z" * 10 ** 6)
    assert len(long) <= TERMINAL_MAX and long.endswith("(1000000 characters)")


def test_report_onto_an_unwritable_place_is_one_line(capsys, reference_run, tmp_path):
    """/sys refuses new files even to root (a read-only file system answers the same way:
    'cannot write in DIR (Read-only file system)')."""
    try:
        fd, probe = tempfile.mkstemp(dir="/sys")
    except OSError:
        if not os.path.isdir("/sys"):
            pytest.skip("no /sys here")
    else:
        os.close(fd)
        os.unlink(probe)
        pytest.skip("/sys takes new files here")
    rc, out, err = cli(capsys, "compare", reference_run, "--report", "/sys/report.html", "-q")
    lines = err.strip().splitlines()
    assert rc == 2 and out == "" and len(lines) == 1 and "Traceback" not in err
    assert "--report /sys/report.html: cannot write in /sys" in lines[0]
    rc, _, err = cli(capsys, "compare", reference_run, "--report", tmp_path, "-q")
    assert rc == 2 and "expected a file name ending in .html" in err
    (tmp_path / "r.json").mkdir()
    rc, _, err = cli(capsys, "compare", reference_run, "--report", tmp_path / "r.html", "-q")
    assert rc == 2 and "r.json is a folder" in err and not (tmp_path / "r.html").exists()


# ----------------------------------------------------------------------------- the parsers' limits

@pytest.mark.parametrize("text, reason", [
    ("[" * 33 + "]" * 33, "nested 33 deep"),
    ('{"a": 1, "a": 2}', 'key "a" given twice'),
    ('{"a": -Infinity}', "-Infinity is not JSON"),
    ('{"a": 1' + "0" * 200 + "}", "a number of 201 characters"),
    ('{"a": 1e999}', "beyond the range of a double"),
])
def test_json_limits(text, reason):
    with pytest.raises(UserError, match=reason):
        parse_json(text, "x.json")


def test_json_within_the_limits_and_brackets_in_strings():
    assert parse_json("[" * 32 + "]" * 32, "x.json") is not None
    assert parse_json(json.dumps({"s": "[" * 1000 + '\\"{'}), "x.json") == {"s": "[" * 1000 + '\\"{'}


def test_toml_brackets_in_strings_and_comments_do_not_count():
    deep = "[" * 40
    text = (f's = "{deep}"\nt = \'{"{" * 40}\'\nu = """\n{deep}\\"""\n"""\n# {deep}\nw = \'\'\'{deep}\'\'\'\n'
            "v = [[1], [2]]\n")
    assert parse_toml(text, "x.toml")["v"] == [[1], [2]]
    with pytest.raises(UserError, match="nested 40 deep"):
        parse_toml("a = " + "[" * 40 + "]" * 40, "x.toml")


def test_the_caps_are_stated():
    assert CAPS == {"run.json": 2 ** 20, "config": 2 ** 20, "sweep file": 2 ** 20, "profile": 64 * 2 ** 10}
    # the stage caps follow from the layout's largest size, 4096 (the config's winSize limit)
    assert layout.MAX_SIZE == 4096
    assert layout.NPY_CAP["float32"] == 4096 * 4096 * 16 + 10_012
    assert layout.NPY_CAP["depth24"] == 4096 * 4096 * 4 + 10_012


@pytest.mark.parametrize("text, parts", [
    ("sizes." + "a." * 40 + "b = 1\n", 42),                  # a dotted key
    ("[" + "t." * 40 + "u]\nx = 1\n", 41),                  # a table header
    ("[[" + "t." * 40 + "u]]\nx = 1\n", 41),                # an array-of-tables header
    ("x = {" + "k." * 40 + "v = 1}\n", 41),                  # a key of an inline table
])
def test_toml_dotted_keys_are_counted_before_tomllib_runs(monkeypatch, text, parts):
    """tomllib's time is quadratic in a key's parts (20,000 parts: 16 s): the pre-scan refuses
    more than MAX_DEPTH of them without calling it."""
    import tomllib

    def never(*args, **kwargs):
        raise AssertionError("tomllib ran")

    monkeypatch.setattr(tomllib, "loads", never)
    with pytest.raises(UserError, match=f"nested {parts} deep"):
        parse_toml(text, "spec.toml", "a sweep file")


def test_toml_values_with_dots_are_not_keys():
    """Floats, dates and strings hold dots that nest nothing."""
    text = 'yaws = [0.5, 1.5,\n 2.5]\nwhen = 1979-05-27T07:32:00.5\nname = "a.b.c.d.e"\n"q.u.o.t.e.d" = 1\n'
    data = parse_toml(text, "spec.toml", "a sweep file")
    assert data["yaws"] == [0.5, 1.5, 2.5] and data["name"] == "a.b.c.d.e" and data["q.u.o.t.e.d"] == 1
