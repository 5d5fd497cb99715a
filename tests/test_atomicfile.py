"""refrender.atomicfile: a file written whole or not at all, with the umask's mode, and no
temporary file left behind when the write fails."""

import os
import stat

import pytest

from refrender.atomicfile import write_atomic


@pytest.mark.parametrize("mask", [0o022, 0o077, 0o002])
def test_the_file_follows_the_umask(tmp_path, mask):
    old = os.umask(mask)
    try:
        path = write_atomic(tmp_path / "sub" / "a.json", "{}\n")
    finally:
        os.umask(old)
    assert path.read_text() == "{}\n"
    assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~mask


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path, monkeypatch):
    path = write_atomic(tmp_path / "golden.png", b"old")

    def broken(src, dst):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "replace", broken)
    with pytest.raises(OSError):
        write_atomic(path, b"new")
    assert path.read_bytes() == b"old" and sorted(p.name for p in tmp_path.iterdir()) == ["golden.png"]


def test_the_golden_harness_writes_through_it(tmp_path, monkeypatch):
    """The goldens, the manifest and the report pages (golden/encoding, manifest, summary) use
    write_atomic: the same guarantees for the files other projects' CI keeps."""
    import refrender.golden.encoding as encoding
    import refrender.golden.manifest as manifest
    import refrender.golden.summary as summary

    for module in (encoding, manifest, summary):
        assert module.write_atomic is write_atomic
