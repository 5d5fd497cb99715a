"""The exchange layout of a port's output (docs/porting.md, "The exchange layout").

One folder per run: run.json (what was rendered, by which GL) and one file per stage:

    gbuffer/<face>/color.png  normal.png  position.npy  depth.npy     faces posx negx posy negy posz negz
    final/albedo.png  lit.png  caustics.png  surface.png  fog.png  all.png
    animated/seaweed.png  bubbles.png  rays.png
    frame.png

8-bit stages are RGBA PNGs, position float32 (N, N, 4) .npy, depth the DEPTH24 integers
(N, N) uint32 .npy. Cube faces are stored as read back (row 0 = t = 0, the first row
glReadPixels returns); window images upright (row 0 = the top row, GL window y = N - 1).

    write_run(folder, meta, arrays)   every stage, atomically (a temporary sibling, renamed)
    read_run(folder, select=None)     -> Run; bad input raises UserError naming what is wrong
"""

from __future__ import annotations

import fnmatch
import io
import json
import math
import os
import shutil
import tempfile
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from refrender.errors import UserError, shown, shown_path
from refrender.inputfiles import InputError, load_json, npy_cap, png_cap, read_npy, read_png_rgba8
from refrender.scene.config import BY_NAME
from refrender.atomicfile import umask
from refrender.pngfile import png_bytes
from refrender.scene.frame import passes
from refrender.scene import stages as catalogue

FORMAT, VERSION = "refrender-port-run", 1
FACES = catalogue.FACE_FOLDERS              # posx negx posy negy posz negz: gbuffer/<face>/...
ATTACHMENTS = passes.GBUFFER_ATTACHMENTS
# the layout's own part: each stage format's file suffix and stored dtype
SUFFIX = {"unorm8": ".png", "float32": ".npy", "depth24": ".npy"}
DTYPE = {"unorm8": np.dtype("|u1"), "float32": np.dtype("<f4"), "depth24": np.dtype("<u4")}
MAX_SIZE = BY_NAME["winSize"].hi  # a run's size is its config's winSize
# the most bytes of a stage file at MAX_SIZE, refused before anything is read (refrender.inputfiles)
NPY_CAP = {fmt: npy_cap(DTYPE[fmt], (MAX_SIZE, MAX_SIZE, 4) if fmt == "float32" else (MAX_SIZE, MAX_SIZE))
           for fmt in ("float32", "depth24")}
PNG_CAP = png_cap(MAX_SIZE)
Stage = catalogue.Stage   # the scene's stages (refrender/scene/stages.py), G-buffer ones per face


def stage_file(stage: Stage) -> str:
    """The stage's file in a run folder: its name and its format's suffix (final/lit.png)."""
    return stage.name + SUFFIX[stage.fmt]


def stages() -> list[Stage]:
    """Every stage of a run, in the layout's order: the catalogue's, each G-buffer stage once
    per face (faces outer, attachments inner)."""
    gbuffer = catalogue.of_kind("gbuffer")
    return ([s.on_face(face) for face in range(len(FACES)) for s in gbuffer]
            + [s for s in catalogue.STAGES if s.kind != "gbuffer"])


STAGES = {s.name: s for s in stages()}


def select_stages(patterns=None) -> list[Stage]:
    """The stages whose names match one of the fnmatch patterns (all for None)."""
    if not patterns:
        return stages()
    chosen = [s for s in stages() if any(fnmatch.fnmatchcase(s.name, p) for p in patterns)]
    if not chosen:
        raise UserError(f"--stages {','.join(patterns)}: matches no stage; stages are named like "
                        "gbuffer/posx/color, final/lit, animated/bubbles, frame (docs/porting.md)")
    return chosen


# ----------------------------------------------------------------------------- writing


def stage_file_bytes(stage: Stage, array: np.ndarray) -> bytes:
    """The bytes of one stage's file (the layout's orientation and dtype are checked): an RGBA8
    PNG (zlib level 6) or an .npy. write_run writes them; a sweep's workers send them."""
    array = np.ascontiguousarray(array)
    if array.dtype != DTYPE[stage.fmt] or array.shape != stage.shape(array.shape[0]):
        raise ValueError(f"{stage.name}: expected {DTYPE[stage.fmt]} {stage.shape(array.shape[0])}, "
                         f"got {array.dtype} {array.shape}")
    if stage.fmt == "unorm8":
        return png_bytes(array)
    buffer = io.BytesIO()
    np.save(buffer, array, allow_pickle=False)
    return buffer.getvalue()


def write_run(folder, meta: dict, arrays: dict) -> Path:
    """Write run.json (meta) and every stage in `arrays` (name -> array in the layout's
    orientation) atomically (atomic_folder)."""
    with atomic_folder(folder, "run.json") as tmp:
        for name, array in arrays.items():
            stage = STAGES[name]
            path = tmp / stage_file(stage)
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_bytes(stage_file_bytes(stage, array))
        (tmp / "run.json").write_text(json.dumps(meta, indent=1, sort_keys=True) + "\n", encoding="utf-8")
    return Path(folder)


@contextmanager
def atomic_folder(folder, marker: str):
    """Yield a temporary sibling of `folder` to fill; on success it replaces `folder`, on
    any error it is removed, so a failure leaves no partial output. An existing `folder`
    is replaced only when it is empty or holds `marker` (an earlier output of the same
    command). Folders and files follow the umask."""
    folder = check_output(folder, marker)
    parent = folder.parent
    try:
        tmp = Path(tempfile.mkdtemp(prefix=f".{folder.name}.", suffix=".tmp", dir=parent))
    except OSError as exc:
        raise UserError(f"{folder}: cannot create a folder in {parent} ({exc.strerror})") from None
    try:
        os.chmod(tmp, 0o777 & ~umask())
        yield tmp
        _replace_folder(tmp, folder)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def atomic_file_text(path, text: str) -> Path:
    """Write a text file under a temporary name in its folder, then rename it (the umask applies)."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise UserError(f"{path}: cannot write it ({exc.strerror})") from None
    return path


def check_output(folder, marker: str) -> Path:
    """UserError unless `folder` can be written by atomic_folder (checked before long work)."""
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise UserError(f"{folder}: exists and is not a folder")
    if folder.is_dir() and any(folder.iterdir()) and not (folder / marker).exists():
        raise UserError(f"{folder}: exists, is not empty and has no {marker}: not an earlier output of "
                        "this command; choose another -o")
    if not folder.parent.is_dir():
        raise UserError(f"{folder}: folder {folder.parent} does not exist")
    return folder


def _replace_folder(new: Path, folder: Path) -> None:
    if not folder.exists():
        os.rename(new, folder)
        return
    old = new.with_name(new.name[:-4] + ".old")
    os.rename(folder, old)
    os.rename(new, folder)
    shutil.rmtree(old, ignore_errors=True)


# ----------------------------------------------------------------------------- reading

@dataclass
class Run:
    folder: Path
    meta: dict
    cfg: object
    size: int
    frame: int
    yaw: float
    pitch: float
    arrays: dict          # stage name -> array


MAX_STRING = 4096  # characters of a run.json string (GL_RENDERER, port, command, ...)
TEXT_KEYS = {"port": "who wrote the run (free text)", "command": "the command that makes the run again"}
GL_TEXT_KEYS = ("GL_RENDERER", "GL_VERSION", "GL_VENDOR")


def _field(meta, path, key, kinds, what):
    value = meta.get(key)
    if value is None or isinstance(value, bool) or not isinstance(value, kinds):
        raise UserError(f"{path}: \"{key}\": expected {what}, got {_shown_json(value)}")
    return value


def _shown_json(value) -> str:
    """A run.json value for a message: JSON, escaped and cut."""
    from refrender.errors import cut, escaped

    return cut(escaped(json.dumps(value)), 60)


def _integer(meta, path, key, lo, hi, what) -> int:
    """An integer (not a bool) lo to hi; ``what`` says what it is ("the animation frame")."""
    value = _field(meta, path, key, int, f"{what}, an integer {'>= 0' if lo == 0 else f'{lo:,} to {hi:,}'}")
    if not lo <= value <= hi:
        shown = f"{value:,}" if abs(value) < 10 ** 30 else f"an integer of {len(str(abs(value))):,} digits"
        raise UserError(f"{path}: \"{key}\": expected {what}, an integer {lo:,} to {hi:,}, got {shown}")
    return value


def _text(table, path, key, what, required=True) -> str | None:
    value = table.get(key)
    if value is None and not required:
        return None
    _field(table, path, key, str, what)
    if len(value) > MAX_STRING:
        raise UserError(f"{path}: \"{key}\": {len(value):,} characters, expected {what} of at most {MAX_STRING:,}")
    return value


def _angle(camera, path, key, limit) -> float:
    value = _field(camera, path, key, (int, float), f"a number of degrees from -{limit:g} to {limit:g}")
    if not (math.isfinite(value) and -limit <= value <= limit):
        raise UserError(f"{path}: \"{key}\": expected a number of degrees from -{limit:g} to {limit:g}, "
                        f"got {_shown_json(value)}")
    return float(value)


def run_json_path(folder) -> Path:
    """folder/run.json, once folder is known to be a folder."""
    folder = Path(folder)
    if not folder.is_dir():
        raise UserError(f"{shown_path(folder)}: no such folder (expected a port run: docs/porting.md)")
    return folder / "run.json"


def read_meta(folder) -> tuple[dict, object]:
    """(run.json as a dict, its Config); UserError names the key and what was expected. run.json
    is read at the input boundary (refrender.inputfiles: a regular file inside the folder, at
    most CAPS["run.json"] bytes, JSON of bounded depth) and every value checked as the CLI
    checks its options."""
    from refrender.scene.frame.camera import PITCH_MAX, YAW_MAX  # the camera's limits
    from refrender.scene.config.limits import MAX_FRAME, check_frame

    path = run_json_path(folder)
    try:
        meta = load_json(path, "a port run's run.json (docs/porting.md)", "run.json", within=folder)
    except InputError as exc:
        if exc.code == "missing":
            raise UserError(f"{shown_path(path)}: missing; a port run folder starts with run.json "
                            "(docs/porting.md)") from None
        raise
    path = shown_path(path)
    if not isinstance(meta, dict):
        raise UserError(f"{path}: expected a JSON object")
    version = meta.get("version")
    if meta.get("format") != FORMAT or type(version) is not int or version != VERSION:
        raise UserError(f"{path}: expected \"format\": \"{FORMAT}\", \"version\": {VERSION}; got "
                        f"{_shown_json(meta.get('format'))}, {_shown_json(version)}")
    size = _integer(meta, path, "size", 1, MAX_SIZE, "the image and cube-face size in pixels")
    frame = _integer(meta, path, "frame", 0, MAX_FRAME, "the animation frame")
    camera = _field(meta, path, "camera", dict, "{\"yaw\": degrees, \"pitch\": degrees}")
    _angle(camera, f"{path}: \"camera\"", "yaw", YAW_MAX)
    _angle(camera, f"{path}: \"camera\"", "pitch", PITCH_MAX)
    gl = _field(meta, path, "gl", dict, "{\"GL_RENDERER\": ..., \"GL_VERSION\": ...}")
    for key in GL_TEXT_KEYS:
        _text(gl, f"{path}: \"gl\"", key, "the string glGetString returns", required=key != "GL_VENDOR")
    bits = gl.get("GL_SUBPIXEL_BITS")
    if bits is not None and (isinstance(bits, bool) or not isinstance(bits, int) or not 0 <= bits <= 16):
        raise UserError(f"{path}: \"gl\": \"GL_SUBPIXEL_BITS\": expected glGetIntegerv's integer 0 to 16, "
                        f"got {_shown_json(bits)}")
    for key, what in TEXT_KEYS.items():
        _text(meta, path, key, what, required=False)
    listed_stages(meta, path)
    cfg = config_from_json(_field(meta, path, "config", dict, "every config keyword with its value"), path)
    if cfg.winSize != size:
        raise UserError(f"{path}: \"size\" {size} differs from \"config\" winSize {cfg.winSize}")
    check_frame(cfg, frame, f"{path}: \"frame\": {frame:,}")
    return meta, cfg


def listed_stages(meta: dict, path) -> list | None:
    """run.json's "stages" as Stages in the layout's order (None when absent); UserError unless
    it is a non-empty list of distinct stage names."""
    listed = meta.get("stages")
    if listed is None:
        return None
    unknown = [n for n in listed if not isinstance(n, str) or n not in STAGES] if isinstance(listed, list) else None
    if not isinstance(listed, list) or not listed or unknown or len(set(listed)) < len(listed):
        bad = unknown or listed
        raise UserError(f"{path}: \"stages\": expected a non-empty list of stage names (docs/porting.md), "
                        f"each once, got {_shown_json(bad)}")
    return [s for s in stages() if s.name in listed]


def config_from_json(values: dict, path) -> object:
    """A Config from run.json's "config": every keyword, each checked as a config file's."""
    from refrender.scene.config import KEYWORDS, Config, check_value, lookup_keyword

    named = {}
    for name, value in values.items():
        kw = lookup_keyword(name, f"{path}: \"config\"")
        if kw.name in named:
            raise UserError(f"{path}: \"config\": {kw.name} given twice (as {shown(name)} and its other name)")
        named[kw.name] = check_value(kw, value, f"{path}: \"config\"")
    missing = [kw.name for kw in KEYWORDS if kw.name not in named]
    if missing:
        raise UserError(f"{path}: \"config\": missing keywords {', '.join(missing)} (the full effective "
                        "config is required: 'refrender config show' lists it)")
    return Config(**named)


def read_stage(folder: Path, stage: Stage, size: int):
    """The stage's array, or a string saying what is wrong with its file (read at the input
    boundary: a regular file inside the folder, within the stage's cap, its header checked
    against the layout before anything is allocated)."""
    path = Path(folder) / stage_file(stage)
    try:
        if stage.fmt == "unorm8":
            return read_png_rgba8(path, size, PNG_CAP, within=folder)
        return read_npy(path, DTYPE[stage.fmt], stage.shape(size), NPY_CAP[stage.fmt], within=folder)
    except InputError as exc:
        return exc.reason


def read_run(folder, select=None) -> Run:
    """Read a run folder: run.json and the selected stages (all by default). Every stage
    file that is missing or malformed is named in one UserError."""
    folder = Path(folder)
    meta, cfg = read_meta(folder)
    size = meta["size"]
    arrays, problems = {}, []
    for stage in select or stages():
        got = read_stage(folder, stage, size)
        if isinstance(got, str):
            problems.append(f"{stage_file(stage)} ({got})")
        else:
            arrays[stage.name] = got
    if problems:
        raise UserError(f"{shown_path(folder)}: {len(problems)} stage file(s) unusable: {'; '.join(problems)}")
    camera = meta["camera"]
    return Run(folder, meta, cfg, size, meta["frame"], float(camera["yaw"]), float(camera["pitch"]), arrays)
