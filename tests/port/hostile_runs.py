"""A corpus of malformed inputs for `refrender compare` (and the other files refrender reads
from outside: a profile, a config, a sweep file), each built from a valid run folder.

Every case breaks one rule of the input boundary (refrender/inputfiles.py; docs/porting.md,
"Security and limits") and says what refrender must answer: exit status 2, one line on
stderr naming the file (``file``) and the reason (``reason``). The expected words come
from the rules (the layout, the caps, the CLI's camera limits), not from a run of the code.
Cases marked ``limited`` would hang or take gigabytes if the rule were broken: they run in a
child process under an address-space limit and a timeout (``run_limited``).

    python tests/port/hostile_runs.py REFERENCE_RUN OUT    # write every case's folder under OUT
"""

from __future__ import annotations

import io
import json
import os
import resource
import shutil
import struct
import subprocess
import sys
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

LIMIT_AS = 1024 * 2 ** 20  # the child's address space: a 2 GiB read or a 10^12-element array cannot fit
LIMIT_S = 240  # the child's time for every limited case together


@dataclass(frozen=True)
class Case:
    name: str
    build: object  # (run folder copy, scratch folder outside it) -> the refrender argv (None: compare FOLDER)
    file: str  # what the message must name
    reason: str  # and the words of its reason
    limited: bool = False


# ----------------------------------------------------------------------------- building blocks

def edit_json(change):
    def build(folder, scratch):
        path = folder / "run.json"
        meta = json.loads(path.read_text())
        change(meta)
        path.write_text(json.dumps(meta))
    return build


def replace_json_text(old, new):
    def build(folder, scratch):
        path = folder / "run.json"
        text = path.read_text()
        assert old in text, old
        path.write_text(text.replace(old, new, 1))
    return build


def write_file(rel, data):
    def build(folder, scratch):
        path = folder / rel
        content = data if isinstance(data, bytes) else data(folder)
        path.unlink()
        path.write_bytes(content)
    return build


def append_bytes(rel, data):
    def build(folder, scratch):
        with open(folder / rel, "ab") as fh:
            fh.write(data)
    return build


def link_to(rel, target):
    """rel replaced by a symlink to target (a str: as given; a callable: made from the scratch folder)."""
    def build(folder, scratch):
        path = folder / rel
        if path.is_dir():
            shutil.copytree(path, scratch / "copy")
            shutil.rmtree(path)
        else:
            shutil.copy(path, scratch / "copy")
            path.unlink()
        os.symlink(target if isinstance(target, str) else scratch / "copy", path)
    return build


def fifo(rel):
    def build(folder, scratch):
        (folder / rel).unlink()
        os.mkfifo(folder / rel)
    return build


def folder_in_place(rel):
    def build(folder, scratch):
        (folder / rel).unlink()
        (folder / rel).mkdir()
    return build


def sparse(rel, size):
    """rel replaced by a sparse file of `size` bytes (no disk used, gigabytes if read)."""
    def build(folder, scratch):
        with open(folder / rel, "wb") as fh:
            fh.truncate(size)
    return build


def npy_bytes(shape, descr="<f4", fortran=False, data=b"", version=(1, 0)):
    from numpy.lib import format as npformat

    out = io.BytesIO()
    header = {"descr": descr, "fortran_order": fortran, "shape": shape}
    (npformat.write_array_header_1_0 if version == (1, 0) else npformat.write_array_header_2_0)(out, header)
    return out.getvalue() + data


def chunk(kind: bytes, data: bytes) -> bytes:
    """A PNG chunk (PNG spec section 5.3): length, type, data, CRC of type and data."""
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))


def ihdr(width, height, depth=8, colour=6) -> bytes:
    return chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, depth, colour, 0, 0, 0))


SIGNATURE = b"\x89PNG\r\n\x1a\n"


def png_rgba16(folder):
    """frame.png as a 16-bit RGBA PNG of the same size and values (v * 257), written by hand."""
    from PIL import Image

    rgba = np.asarray(Image.open(folder / "frame.png")).astype(">u2") * 257
    rows = b"".join(b"\0" + row.tobytes() for row in rgba)
    return SIGNATURE + ihdr(rgba.shape[1], rgba.shape[0], 16) + chunk(b"IDAT", zlib.compress(rows)) + chunk(b"IEND", b"")


def with_chunk_after_ihdr(kind, data):
    """frame.png with one more chunk right after its IHDR."""
    def make(folder):
        png = (folder / "frame.png").read_bytes()
        return png[:33] + chunk(kind, data) + png[33:]
    return make


def truncated_png(folder):
    png = (folder / "frame.png").read_bytes()
    return png[:len(png) // 2]


def corrupt_idat(folder):
    """frame.png whose image data is not zlib: IHDR, one IDAT of junk, IEND."""
    return SIGNATURE + ihdr(48, 48) + chunk(b"IDAT", b"\x00junk" * 100) + chunk(b"IEND", b"")


def config_argv(make):
    """A `refrender config check` of a file the builder makes in the scratch folder."""
    def build(folder, scratch):
        return ["config", "check", str(make(scratch / "scene.cfg"))]
    return build


def spec_argv(make):
    def build(folder, scratch):
        return ["sweep", str(make(scratch / "sweep.toml")), "-o", str(scratch / "out")]
    return build


def profile_argv(make):
    def build(folder, scratch):
        return ["compare", str(folder), "--profile", str(make(scratch / "p.toml"))]
    return build


def text_file(text):
    def make(path):
        path.write_text(text)
        return path
    return make


def fifo_file(path):
    os.mkfifo(path)
    return path


def dev_zero(path):
    return "/dev/zero"


BOMB = zlib.compress(b"\0" * (64 * 2 ** 20), 9)  # 64 MiB of zeros in about 64 KB
DEEP = 100_000
POSITION, DEPTH = "gbuffer/posx/position.npy", "gbuffer/posx/depth.npy"
PNG = "frame.png"
WANT_PNG = "expected a 48x48 RGBA 8-bit PNG"

CASES = [
    # links out of the folder
    Case("stage-link-outside", link_to(PNG, None), PNG, "outside the folder"),
    Case("run-json-link-passwd", link_to("run.json", "/etc/passwd"), "run.json", "a link to /etc/passwd, outside"),
    Case("folder-link-outside", link_to("gbuffer/posz", None), "gbuffer/posz/color.png", "outside the folder"),
    Case("stage-link-loop", link_to(PNG, PNG), PNG, "Too many levels of symbolic links"),
    Case("stage-dangling-link", link_to(PNG, "nothere.png"), PNG, "frame.png (missing)"),
    # not regular files
    Case("run-json-fifo", fifo("run.json"), "run.json", "a FIFO", limited=True),
    Case("stage-fifo", fifo(DEPTH), DEPTH, "a FIFO", limited=True),
    Case("run-json-folder", folder_in_place("run.json"), "run.json", "a folder"),
    Case("stage-folder", folder_in_place(PNG), PNG, "a folder"),
    Case("run-json-dev-zero", link_to("run.json", "/dev/zero"), "run.json", "a link to /dev/zero", limited=True),
    # size caps from fstat, nothing read
    Case("run-json-2gib-sparse", sparse("run.json", 2 ** 31), "run.json", "2,147,483,648 bytes", limited=True),
    Case("npy-2gib-sparse", sparse(DEPTH, 2 ** 31), DEPTH, "2,147,483,648 bytes", limited=True),
    Case("png-2gib-sparse", sparse(PNG, 2 ** 31), PNG, "2,147,483,648 bytes", limited=True),
    # run.json's JSON
    Case("run-json-nested-100k", replace_json_text('"provenance": ', '"provenance": ' + "[" * DEEP + "]" * DEEP + ', "x": '),
         "run.json", "nested 100,001 deep"),
    Case("run-json-1mib-of-escaped-quotes", write_file("run.json", b'"' + b'\\"' * (2 ** 19 - 1)), "run.json",
         "not valid UTF-8 JSON (Unterminated string", limited=True),  # one pass, not one scan a quote
    Case("run-json-not-utf8", append_bytes("run.json", b"\n\xff"), "run.json", "byte 0xff at offset"),
    Case("run-json-5000-digits", replace_json_text('"size": 48', '"size": ' + "9" * 5000), "run.json",
         "a number of 5,000 characters"),
    Case("run-json-duplicate-key", replace_json_text('"size": 48', '"size": 48, "size": 48'), "run.json",
         'key "size" given twice'),
    Case("yaw-infinity", replace_json_text('"yaw": 0.0', '"yaw": Infinity'), "run.json", "Infinity is not JSON"),
    Case("yaw-nan", replace_json_text('"yaw": 0.0', '"yaw": NaN'), "run.json", "NaN is not JSON"),
    Case("yaw-1e400", replace_json_text('"yaw": 0.0', '"yaw": 1e400'), "run.json", "beyond the range of a double"),
    # run.json's values, checked as the CLI checks its options
    Case("yaw-1e308", edit_json(lambda m: m["camera"].update(yaw=1e308)), "run.json",
         '"yaw": expected a number of degrees from -360 to 360'),
    Case("pitch-500", edit_json(lambda m: m["camera"].update(pitch=500)), "run.json",
         '"pitch": expected a number of degrees from -90 to 90'),
    Case("version-true", edit_json(lambda m: m.update(version=True)), "run.json", '"version": 1; got'),
    Case("size-true", edit_json(lambda m: m.update(size=True)), "run.json", '"size": expected'),
    Case("size-too-large", edit_json(lambda m: m.update(size=5000)), "run.json", '"size": expected'),
    # the shipped config simulates up to the cap of 1,000,000 frames; this one up to 147,058
    Case("frame-beyond-the-simulation-limit",
         edit_json(lambda m: (m["config"].update(bubblesPerGen=10000, raysNum=100000), m.update(frame=200_000))),
         "run.json", '"frame": 200,000: expected a frame number at most 147,058'),
    Case("stage-name-a-dict", edit_json(lambda m: m.update(stages=[{"name": "frame"}])), "run.json",
         '"stages": expected a non-empty list of stage names'),
    Case("stages-empty", edit_json(lambda m: m.update(stages=[])), "run.json",
         '"stages": expected a non-empty list of stage names (docs/porting.md), each once, got []'),
    Case("stages-false", edit_json(lambda m: m.update(stages=False)), "run.json", 'each once, got false'),
    Case("stages-twice", edit_json(lambda m: m.update(stages=["frame", "frame"])), "run.json",
         'each once, got ["frame", "frame"]'),
    Case("renderer-5000-characters", edit_json(lambda m: m["gl"].update(GL_RENDERER="x" * 5000)), "run.json",
         '"GL_RENDERER": 5,000 characters, expected the string glGetString returns of at most 4,096'),
    Case("config-not-a-table", edit_json(lambda m: m.update(config=[1, 2])), "run.json", '"config": expected'),
    # .npy stages: the header against the layout before any allocation
    Case("npy-10-to-the-12-elements", write_file(POSITION, npy_bytes((10 ** 6, 10 ** 6, 4))), POSITION,
         "expected <f4 (48, 48, 4), got <f4 (1000000, 1000000, 4)", limited=True),
    Case("npy-pickle", write_file(POSITION, npy_bytes((48, 48, 4), "|O", data=b"\x80\x04N.")), POSITION,
         "got |O (48, 48, 4)"),
    Case("npy-fortran-order", write_file(POSITION, npy_bytes((48, 48, 4), fortran=True, data=bytes(36864))),
         POSITION, "in C order, got Fortran order"),
    Case("npy-big-endian", write_file(POSITION, npy_bytes((48, 48, 4), ">f4", data=bytes(36864))), POSITION,
         "got >f4"),
    Case("npy-trailing-bytes", append_bytes(POSITION, b"xx"), POSITION, "expected exactly 36,864"),
    Case("npy-truncated", write_file(POSITION, npy_bytes((48, 48, 4), data=bytes(100))), POSITION,
         "expected exactly 36,864"),
    Case("npy-not-npy", write_file(POSITION, b"not an npy file at all"), POSITION, "not a readable .npy file"),
    Case("npy-format-3", write_file(DEPTH, b"\x93NUMPY\x03\x00" + bytes(100)), DEPTH, "not a readable .npy file"),
    # PNG stages: IHDR by hand before decoding; ancillary chunks never decompressed
    Case("png-100000-square", write_file(PNG, SIGNATURE + ihdr(100000, 100000) + chunk(b"IEND", b"")), PNG,
         f"{WANT_PNG}, got PNG RGBA 100000x100000", limited=True),
    Case("png-16-bit", write_file(PNG, png_rgba16), PNG, f"{WANT_PNG}, got PNG RGBA 16-bit 48x48"),
    Case("png-rgb", write_file(PNG, SIGNATURE + ihdr(48, 48, 8, 2) + chunk(b"IEND", b"")), PNG,
         f"{WANT_PNG}, got PNG RGB 48x48"),
    Case("png-ztxt-bombs-over-the-file-cap", write_file(PNG, with_chunk_after_ihdr(b"zTXt", b"k\0\0" + BOMB * 17)),
         PNG, "expected a 48x48 RGBA 8-bit PNG of at most", limited=True),
    # a 48 px PNG may hold a little more than PNG_ANCILLARY_MAX (1 MiB) within its file cap: counted, refused
    Case("png-text-over-the-ancillary-cap", write_file(PNG, with_chunk_after_ihdr(b"tEXt", b"k\0" + bytes(2 ** 20))),
         PNG, "more than 1,048,576 bytes of ancillary chunks"),
    Case("png-not-png", write_file(PNG, b"GIF89a" + bytes(100)), PNG, "got no PNG signature"),
    Case("png-first-chunk-not-ihdr", write_file(PNG, SIGNATURE + chunk(b"tEXt", b"a\0b") + ihdr(48, 48)), PNG,
         "not IHDR"),
    Case("png-unknown-critical-chunk", write_file(PNG, with_chunk_after_ihdr(b"ABCD", b"")), PNG,
         "unknown critical chunk"),
    Case("png-bytes-after-iend", append_bytes(PNG, b"trailing"), PNG, "8 bytes after the IEND chunk"),
    Case("png-truncated", write_file(PNG, truncated_png), PNG, "a truncated PNG"),
    Case("png-corrupt-image-data", write_file(PNG, corrupt_idat), PNG, "not a readable PNG"),
    # a profile, a config, a sweep file
    Case("profile-nested-30k", profile_argv(text_file("name = 'x'\na = " + "[" * 30_000 + "]" * 30_000 + "\n")),
         "p.toml", "nested 30,000 deep"),  # 100k deep is over the profile cap, 64 KiB
    Case("profile-fifo", profile_argv(fifo_file), "p.toml", "a FIFO", limited=True),
    Case("profile-too-large", profile_argv(text_file("# x\n" * 20000)), "p.toml", "80,000 bytes"),
    Case("config-fifo", config_argv(fifo_file), "scene.cfg", "a FIFO", limited=True),
    Case("config-dev-zero", config_argv(dev_zero), "/dev/zero", "a character device", limited=True),
    Case("sweep-nested-200k", spec_argv(text_file("sizes = " + "[" * 200_000 + "]" * 200_000 + "\n")),
         "sweep.toml", "nested 200,000 deep"),
    Case("sweep-dotted-keys-20k", spec_argv(text_file("sizes." + "a." * 20_000 + "b = 1\n[configs.default]\n")),
         "sweep.toml", "nested 20,002 deep"),  # the file, sizes, 20,000 tables: no bracket at all
    Case("sweep-1mib-of-escaped-quotes", spec_argv(text_file('a = "' + '\\"' * (2 ** 19 - 3))), "sweep.toml",
         "not valid TOML", limited=True),
    Case("sweep-dev-zero", spec_argv(dev_zero), "/dev/zero", "a character device", limited=True),
    Case("sweep-fifo", spec_argv(fifo_file), "sweep.toml", "a FIFO", limited=True),
]


def build(case: Case, reference: Path, root: Path) -> list[str]:
    """Make the case under root (root/NAME/run, root/NAME/scratch); the refrender argv to run."""
    folder, scratch = root / case.name / "run", root / case.name / "scratch"
    scratch.mkdir(parents=True)
    shutil.copytree(reference, folder)
    argv = case.build(folder, scratch)
    return argv or ["compare", str(folder)]


# ----------------------------------------------------------------------------- the limited child

def _limit():
    resource.setrlimit(resource.RLIMIT_AS, (LIMIT_AS, LIMIT_AS))


def run_limited(argvs: list[list[str]]) -> list[dict]:
    """Run each argv through refrender.cli.main in one child process under LIMIT_AS and
    LIMIT_S: [{"rc", "out", "err"}] in order (fewer when the child was stopped)."""
    child = subprocess.run([sys.executable, __file__, "--child"], input=json.dumps(argvs), text=True,
                           capture_output=True, timeout=LIMIT_S, preexec_fn=_limit)
    results = [json.loads(line) for line in child.stdout.splitlines() if line.startswith("{")]
    assert len(results) == len(argvs), child.stdout[-2000:] + child.stderr[-2000:]
    return results


def _child() -> None:
    import contextlib

    from refrender.cli import main

    for argv in json.loads(sys.stdin.read()):
        out, err = io.StringIO(), io.StringIO()
        try:
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
                rc = main(argv)
        except BaseException as exc:  # a traceback is a failure of the case, reported as such
            import traceback

            rc, err = 1, io.StringIO("Traceback (most recent call last):\n" + "".join(
                traceback.format_exception(exc))[-1500:])
        print(json.dumps({"rc": rc, "out": out.getvalue(), "err": err.getvalue()}), flush=True)


if __name__ == "__main__":
    if sys.argv[1:] == ["--child"]:
        _child()
    else:
        reference, out = Path(sys.argv[1]), Path(sys.argv[2])
        for case in CASES:
            print(case.name, " ".join(build(case, reference, out)))
