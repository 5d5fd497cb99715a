"""The progress bar (refrender/progress.py): its count is the command's steps, and for
`refrender animate` those are the frames, nothing else (issue 27: 24 frames showed 0/25);
for `refrender sweep`, the items."""

import io
import re

from refrender.cli import main
from refrender.progress import Progress


def test_a_note_shows_without_counting_a_step():
    out = io.StringIO()
    with Progress(2, "work", enabled=False, stream=out) as bar:
        bar.lines = True                      # as REFRENDER_PROGRESS=lines
        bar.note("setting up")
        bar.advance(note="one")
        bar.advance(note="two")
    counts = [line.split()[1] for line in out.getvalue().splitlines()]
    assert counts == ["0/2", "1/2", "2/2"] and "setting up" in out.getvalue()


def test_animate_counts_its_frames(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("REFRENDER_PROGRESS", "lines")
    assert main(["animate", "--frames", "3", "--start", "5", "--size", "16", "-o", str(tmp_path / "a.gif")]) == 0
    lines = [line for line in capsys.readouterr().err.splitlines() if line.startswith("animate: ")]
    counts = [re.match(r"animate: (\d+)/(\d+) ", line).groups() for line in lines]
    assert {total for _, total in counts} == {"3"}
    assert [done for done, _ in counts] == ["0", "0", "1", "2", "3"]      # start, G-buffer, three frames
    assert lines[1].endswith("G-buffer") and lines[-1].endswith("frame 7")


def test_sweep_counts_its_items(tmp_path, monkeypatch, capsys):
    """The same for `refrender sweep`: its executor's start is a note, not an item."""
    monkeypatch.setenv("REFRENDER_PROGRESS", "lines")
    spec = tmp_path / "s.toml"
    spec.write_text('sizes = [8]\nframes = [0, 1]\n[configs.default]\n')
    assert main(["sweep", str(spec), "-o", str(tmp_path / "out")]) == 0
    lines = [line for line in capsys.readouterr().err.splitlines() if line.startswith("sweep: ")]
    counts = [re.match(r"sweep: (\d+)/(\d+) ", line).groups() for line in lines]
    assert {total for _, total in counts} == {"2"} and counts[-1] == ("2", "2")
    assert [done for done, _ in counts[:2]] == ["0", "0"] and lines[1].endswith("ready")
