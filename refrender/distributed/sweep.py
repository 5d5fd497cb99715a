"""Running a sweep: every item rendered into its own folder, one index.json for the sweep.

Each item's folder is a run folder of the exchange layout (docs/porting.md: run.json and
one file per stage, written atomically), so `refrender compare` reads it and a GPU port
can be checked against it. run.json also records, under "sweep", the sha256 of every
stage's array. A rerun reuses an item whose run.json says the same (refrender version,
source digest, library versions, config, size, frame, camera, stages) and whose files
still hash to what it records; everything else is rendered again. A failed item is
recorded in the index with its error, and the others go on.

Resuming does not need the index: an interrupted first run has none, so a folder is
taken as a sweep's when it has index.json or when everything in it is an item folder
(its run.json names the folder as a sweep item) or refrender's own temporary
(refrender.scene.output.OWN_TEMPORARY). Each run starts by removing the temporaries
that killed runs left in the folder (``remove_stale``: only refrender's names, only
those whose process is gone).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace

from refrender.errors import one_line

INDEX, INDEX_FORMAT, INDEX_VERSION = "index.json", "refrender-sweep", 1
RENDERER = SimpleNamespace(renderer="refrender (CPU reference)", version="4.3 (emulated)")


@dataclass(frozen=True)
class ItemJob:
    """What a worker needs to render one item."""

    id: str
    config_text: str
    config_digest: str
    size: int
    frame: int
    yaw: float
    pitch: float
    stages: tuple
    state: bytes  # SimState.to_bytes() at the item's frame
    client: dict  # the client's refrender identity


def render_item(job: ItemJob) -> dict:
    """The task: {"files": {file name: bytes}, "sha256": {stage name: array sha256}} of the item.
    The stages are rendered as refrender.port.run.reference_stages renders them and encoded as
    refrender.port.layout.write_run encodes them, here on the worker: encoding PNGs on the
    client would bound a sweep's rate at large sizes."""
    from refrender.distributed.worker import cached_scene, check_identity
    from refrender.golden.encoding import array_sha256
    from refrender.port.layout import STAGES, stage_file, stage_file_bytes
    from refrender.port.run import reference_stages
    from refrender.scene.frame.driver import Shot
    from refrender.scene.frame.animation import SimState

    check_identity(job.client)
    scene = cached_scene(job.config_text, job.config_digest)
    scene.animation.restore(SimState.from_bytes(job.state))
    shot = Shot(job.frame, job.yaw, job.pitch, job.size)
    arrays = reference_stages(scene, shot, [STAGES[n] for n in job.stages])
    files, hashes = {}, {}
    for name, array in arrays.items():
        files[stage_file(STAGES[name])], hashes[name] = stage_file_bytes(STAGES[name], array), array_sha256(array)
    return {"files": files, "sha256": hashes}


def write_item(folder: Path, meta: dict, files: dict) -> None:
    """The item's run folder, written whole (refrender.scene.output.OutputFolder: a temporary
    named after this process, renamed into place; an earlier output of the item, with its
    run.json, replaced whole). The sweep's folder is tidied once, at the start."""
    from refrender.scene.output import OutputFolder

    item = OutputFolder(folder, owns=lambda name: True, what="a sweep item's files", marker="run.json",
                        trees=True, tidy=False)
    with item as tmp:
        for name, data in files.items():
            (tmp / name).parent.mkdir(parents=True, exist_ok=True)
            (tmp / name).write_bytes(data)
        (tmp / "run.json").write_text(json.dumps(meta, indent=1, sort_keys=True) + "\n", encoding="utf-8")


def item_meta(item) -> dict:
    """run.json of an item without its hashes: what a rerun compares."""
    from refrender.port.run import run_meta

    meta = run_meta(item.cfg, item.size, item.frame, item.yaw, item.pitch, RENDERER, port="refrender",
                    stage_names=item.stages)
    return json.loads(json.dumps(meta))  # as it reads back


def reusable(folder: Path, meta: dict) -> dict | None:
    """The stage hashes of an earlier output of the same item that is whole, else None."""
    from refrender.golden.encoding import array_sha256
    from refrender.port.layout import STAGES, read_stage

    try:
        stored = json.loads((folder / "run.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(stored, dict) or not isinstance(stored.get("sweep"), dict):
        return None
    hashes = stored.pop("sweep").get("sha256")
    if stored != meta or not isinstance(hashes, dict) or sorted(hashes) != sorted(meta["stages"]):
        return None
    for name, digest in hashes.items():
        array = read_stage(folder, STAGES[name], meta["size"])
        if isinstance(array, str) or array_sha256(array) != digest:
            return None
    return hashes


def is_item_folder(path: Path) -> bool:
    """Whether path is a sweep item's folder: its run.json says it is that item."""
    try:
        meta = json.loads((path / "run.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    return isinstance(meta, dict) and isinstance(meta.get("sweep"), dict) and meta["sweep"].get("item") == path.name


def check_sweep_folder(out: Path) -> None:
    """UserError unless out can hold this sweep: new, empty, an earlier sweep's (index.json), or an
    interrupted sweep's (nothing but item folders and refrender's own temporaries)."""
    from refrender.errors import UserError, shown_path
    from refrender.scene.output import OWN_TEMPORARY

    if out.exists() and not out.is_dir():
        raise UserError(f"{shown_path(out)}: exists and is not a folder")
    if not out.exists():
        if not _folder_of(out).is_dir():
            raise UserError(f"{shown_path(out)}: folder {shown_path(_folder_of(out))} does not exist")
        return
    if (out / INDEX).is_file():
        return
    others = sorted(p.name for p in out.iterdir() if not (OWN_TEMPORARY.fullmatch(p.name) or is_item_folder(p)))
    if others:
        listed = ", ".join(shown_path(n) for n in others[:3]) + (", ..." if len(others) > 3 else "")
        raise UserError(f"{shown_path(out)}: exists, is not empty and has no {INDEX}: not an earlier output of "
                        f"this command (it holds {listed}; an interrupted sweep's folder holds only item "
                        "folders); choose another -o")


def _folder_of(path: Path) -> Path:
    return path.parent if str(path.parent) else Path(".")


def item_jobs(items, skip):
    """ItemJobs of the items that skip(item) does not take, each with the simulation state at its
    frame (the items come config by config, size by size, frames ascending; an Animation of the
    next size resumes from the checkpoints of the same config's last one)."""
    from refrender.distributed.worker import identity
    from refrender.scene.config import format_config
    from refrender.scene.frame.animation import Animation
    from refrender.scene.generate.assets import Assets, particle_starts

    me, animation = identity(), None
    for item in items:
        if skip(item):
            continue
        if animation is None or animation.cfg.digest() != item.cfg.digest():  # the next size or config
            animation = Animation(item.cfg, Assets(item.cfg, buffers=particle_starts(item.cfg)))
        state = animation.state_at(item.frame).to_bytes()
        yield ItemJob(item.id, format_config(item.cfg, comments=False), item.cfg.digest(), item.size, item.frame,
                      item.yaw, item.pitch, item.stages, state, me)


def run_sweep(items, out: Path, executor, advance=lambda note="": None) -> list[dict]:
    """Render (or reuse) every item into out/<item id>/; the index entries, in the items' order."""
    from refrender.scene.output import remove_stale

    out.mkdir(exist_ok=True)
    remove_stale(out)  # what killed runs left: their process is gone
    by_id = {item.id: item for item in items}
    entries, metas = {}, {}

    def skip(item) -> bool:
        metas[item.id] = item_meta(item)
        hashes = reusable(out / item.id, metas[item.id])
        if hashes is not None:
            entries[item.id] = _entry(item, "reused", sha256=hashes)
            advance(f"{item.id} reused")
        return hashes is not None

    for done in executor.map_ordered(render_item, item_jobs(items, skip)):
        item = by_id[done.job.id]
        if done.error is not None:
            error = one_line(f"{type(done.error).__name__}: {done.error}")
            entries[item.id] = _entry(item, "failed", error=error)
            advance(f"{item.id} FAILED")
            continue
        hashes = done.value["sha256"]
        write_item(out / item.id, {**metas.pop(item.id), "sweep": {"item": item.id, "sha256": hashes}},
                   done.value["files"])
        entries[item.id] = _entry(item, "rendered", sha256=hashes)
        advance(item.id)
    return [entries[item.id] for item in items]


def _entry(item, status: str, **more) -> dict:
    return {"id": item.id, "folder": item.id, "config": item.config_name, "config_digest": item.cfg.digest(),
            "size": item.size, "frame": item.frame, "yaw": item.yaw, "pitch": item.pitch,
            "stages": list(item.stages), "status": status, **more}


def write_index(out: Path, spec_path: Path, entries: list[dict]) -> Path:
    """out/index.json: the sweep's items with their status, atomically."""
    from refrender.provenance import provenance
    from refrender.scene.output import save_bytes

    counts = {s: sum(e["status"] == s for e in entries) for s in ("rendered", "reused", "failed")}
    index = {"format": INDEX_FORMAT, "version": INDEX_VERSION, "spec": str(spec_path), "provenance": provenance(),
             "counts": counts, "items": entries}
    return save_bytes(out / INDEX, (json.dumps(index, indent=1) + "\n").encode("utf-8"))
