"""A sweep file: TOML naming configs, sizes, frames, cameras and stages; every combination is
one item (docs/distributed.md, "Sweep files").

    stages = ["frame", "final/*"]          # stage-name patterns (refrender compare --stages)
    sizes = [32, 64]
    frames = [0, 24, 48]                   # or { start = 0, count = 48, step = 12 }
    cameras = [{ yaw = 0, pitch = 0 }, { yaw = 90, pitch = 10 }]

    [configs.default]                      # the shipped default
    [configs.busy]
    file = "busy.cfg"                      # relative to the sweep file
    set = { bubblesPerGen = 400 }          # keywords changed from the file's values

Everything is checked before any rendering: each config as `refrender config check`
checks it, each frame against the config's simulation limit, the item count and the
pixels of all items together. A message names the file, the line and the key.
"""

from __future__ import annotations

import fnmatch
import math
import re
from dataclasses import dataclass
from pathlib import Path

from refrender.errors import UserError, shown, shown_path
from refrender.inputfiles import CAPS, InputError, parse_toml, read_text

MAX_SPEC_BYTES = CAPS["sweep file"]
MAX_CONFIGS = 64
MAX_ITEMS = 10_000
MAX_VALUES = 10_000  # entries of sizes, frames or cameras
MAX_PIXELS = 2 ** 36  # of every stage of every item: 4,096 frames of 4096 px, about 26 hours on one core
NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]{0,63}")
TOP_KEYS = ("stages", "sizes", "frames", "cameras", "configs")
CONFIG_KEYS = ("file", "set")


@dataclass(frozen=True)
class Item:
    """One render of a sweep: a config at one size, frame and camera, some stages."""

    config_name: str
    cfg: object  # its Config, winSize = size
    size: int
    frame: int
    yaw: float
    pitch: float
    stages: tuple  # stage names (refrender.port.layout)

    @property
    def id(self) -> str:
        return f"{self.config_name}-s{self.size}-f{self.frame:05d}-y{self.yaw:g}-p{self.pitch:g}"


class Spec:
    """A parsed sweep file; ``where(key)`` is "FILE line N" for messages."""

    def __init__(self, path: Path, text: str):
        self.path, self.text = path, text

    def where(self, key: str | None = None, table: str | None = None) -> str:
        """FILE line N of ``key = ...`` (in [configs.TABLE] when table is given), else of the
        table's header, else FILE."""
        start = 0
        if table is not None:
            header = re.search(rf"^[ \t]*\[[ \t]*configs\.{re.escape(table)}[ \t]*\]", self.text, re.M)
            if header is None:
                return str(self.path)
            start = header.start()
        found = re.compile(rf"^[ \t]*{re.escape(key)}[ \t]*=", re.M).search(self.text, start) if key else None
        at = found.start() if found else start if table is not None else None
        return str(self.path) if at is None else f"{self.path} line {self.text.count(chr(10), 0, at) + 1}"

    def fail(self, key: str, what: str, table: str | None = None):
        raise UserError(f"{self.where(key, table)}: {f'[configs.{table}] ' if table else ''}{key}: {what}")


def load_spec(path) -> list[Item]:
    """The items of a sweep file, every one checked; UserError at the first problem."""
    path = Path(path)
    try:
        text = read_text(path, "a sweep file (docs/distributed.md, 'Sweep files')", MAX_SPEC_BYTES)
    except InputError as exc:
        raise UserError(f"{shown_path(path)}: no such sweep file" if exc.code == "missing" else str(exc)) from None
    spec = Spec(path, text)
    data = parse_toml(text, path, "a sweep file")
    for key in data:
        if key not in TOP_KEYS:
            spec.fail(key, f"unknown key; expected {', '.join(TOP_KEYS)}")
    configs = _configs(spec, data)
    stages = _stages(spec, data.get("stages", ["frame"]))
    sizes = _sizes(spec, _required(spec, data, "sizes"))
    frames = _frames(spec, _required(spec, data, "frames"))
    cameras = _cameras(spec, data.get("cameras", [{"yaw": 0, "pitch": 0}]))
    count = len(configs) * len(sizes) * len(frames) * len(cameras)
    if count > MAX_ITEMS:
        spec.fail("frames", f"{len(configs)} configs x {len(sizes)} sizes x {len(frames)} frames x "
                  f"{len(cameras)} cameras = {count:,} items, expected at most {MAX_ITEMS:,}")
    _check_pixels(spec, len(configs) * len(frames) * len(cameras), sizes, stages)
    for cfg in configs.values():
        _check_frames(spec, cfg, frames)
    items = [Item(name, cfg, size, frame, yaw, pitch, stages)
             for name, base in configs.items() for size, cfg in _sized(base, sizes)
             for frame in frames for yaw, pitch in cameras]
    if len({item.id for item in items}) < len(items):
        spec.fail("cameras", "two cameras give the same folder name (angles are named with 6 significant "
                  "digits); make them differ more")
    return items


def _required(spec, data, key):
    if key not in data:
        spec.fail(key, "missing (docs/distributed.md, 'Sweep files')")
    return data[key]


def _list(spec, key, value, kind) -> list:
    if not isinstance(value, list) or not value:
        spec.fail(key, f"expected a non-empty list of {kind}, got {shown(value)}")
    if len(value) > MAX_VALUES:
        spec.fail(key, f"{len(value):,} entries, expected at most {MAX_VALUES:,}")
    return value


def _integer(spec, key, value, lo, hi) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
        spec.fail(key, f"expected an integer {lo:,} to {hi:,}, got {shown(value)}")
    return value


def _configs(spec, data) -> dict:
    from refrender.scene.config import load_config, replace_from
    from refrender.scene.config.limits import check_scene

    tables = _required(spec, data, "configs")
    if not isinstance(tables, dict) or not tables:
        spec.fail("configs", "expected one or more tables [configs.NAME]")
    if len(tables) > MAX_CONFIGS:
        spec.fail("configs", f"{len(tables)} configs, expected at most {MAX_CONFIGS}")
    out = {}
    for name, table in tables.items():
        if not NAME.fullmatch(name):
            spec.fail("name", "expected letters, digits, '_', '.' and '-' (at most 64: it names folders)", name)
        if not isinstance(table, dict):
            spec.fail("configs", f"{shown(name)}: expected a table [configs.NAME] with file and set (both "
                      "optional)")
        for k in table:
            if k not in CONFIG_KEYS:
                spec.fail(k, "unknown key; expected file, set", name)
        file = table.get("file")
        if file is not None and not isinstance(file, str):
            spec.fail("file", f"expected a config file name (a string), got {shown(file)}", name)
        cfg = load_config(spec.path.parent / file if file else None)
        changes = table.get("set", {})
        if not isinstance(changes, dict):
            spec.fail("set", f"expected a table of keywords and values, got {shown(changes)}", name)
        if changes:
            cfg = replace_from(cfg, f"{spec.where('set', name)}: [configs.{name}] set", **changes)
        check_scene(cfg)
        out[name] = cfg
    return out


def _stages(spec, patterns) -> tuple:
    from refrender.port.layout import stages

    names = [s.name for s in stages()]
    chosen = set()
    for pattern in _list(spec, "stages", patterns, "stage names or patterns"):
        if not isinstance(pattern, str):
            spec.fail("stages", f"expected stage names (strings), got {shown(pattern)}")
        matched = [n for n in names if fnmatch.fnmatchcase(n, pattern)]
        if not matched:
            spec.fail("stages", f"{shown(pattern)} matches no stage; stages are named like gbuffer/posx/color, "
                      "final/lit, animated/bubbles, frame (docs/porting.md)")
        chosen.update(matched)
    return tuple(n for n in names if n in chosen)


def _sizes(spec, value) -> list:
    from refrender.scene.config import BY_NAME

    sizes = [_integer(spec, "sizes", v, 1, BY_NAME["winSize"].hi) for v in _list(spec, "sizes", value, "sizes in pixels")]
    return list(dict.fromkeys(sizes))


def _frames(spec, value) -> list:
    from refrender.scene.config.limits import MAX_FRAME

    if isinstance(value, dict):
        unknown = [k for k in value if k not in ("start", "count", "step")]
        if unknown or "count" not in value:
            spec.fail("frames", "expected a list of frame numbers or { start = K, count = N, step = S } "
                      "(start and step optional)")
        start = _integer(spec, "frames", value.get("start", 0), 0, MAX_FRAME)
        count = _integer(spec, "frames", value["count"], 1, MAX_VALUES)
        step = _integer(spec, "frames", value.get("step", 1), 1, MAX_FRAME)
        value = [start + i * step for i in range(count)]
    frames = [_integer(spec, "frames", v, 0, MAX_FRAME) for v in _list(spec, "frames", value, "frame numbers")]
    return sorted(set(frames))


def _check_frames(spec, cfg, frames) -> None:
    from refrender.scene.config.limits import check_frame

    check_frame(cfg, frames[-1], f"{spec.where('frames')}: frames: frame {frames[-1]:,}")


def _cameras(spec, value) -> list:
    from refrender.scene.frame.camera import PITCH_MAX, YAW_MAX

    out = []
    for camera in _list(spec, "cameras", value, "{ yaw = DEG, pitch = DEG } tables"):
        if not isinstance(camera, dict) or set(camera) - {"yaw", "pitch"}:
            spec.fail("cameras", f"expected {{ yaw = DEG, pitch = DEG }} (both optional), got {shown(camera)}")
        angles = []
        for name, limit in (("yaw", YAW_MAX), ("pitch", PITCH_MAX)):
            v = camera.get(name, 0)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and abs(v) <= limit):
                spec.fail("cameras", f"{name}: expected degrees from -{limit:g} to {limit:g}, got {shown(v)}")
            angles.append(float(v))
        out.append(tuple(angles))
    return list(dict.fromkeys(out))


def _check_pixels(spec, per_size: int, sizes, stages) -> None:
    pixels = per_size * len(stages) * sum(s * s for s in sizes)
    if pixels > MAX_PIXELS:
        spec.fail("sizes", f"the items' {len(stages)} stage(s) are {pixels:,} pixels in all, expected at most "
                  f"{MAX_PIXELS:,} (4,096 frames of 4096 px: about 26 hours of one core); split the sweep")


def _sized(cfg, sizes):
    from refrender.scene.config import replace_from

    for size in sizes:
        yield size, replace_from(cfg, "sizes", winSize=size)
