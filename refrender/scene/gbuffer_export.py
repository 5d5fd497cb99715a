"""The G-buffer as files: cube-cross previews for people, one npz of exact arrays for ports,
and gbuffer.json saying how to reproduce them (docs/assets.md, "The G-buffer export")."""

from __future__ import annotations

import io
import json
from pathlib import Path

import numpy as np

from refrender.scene.output import _atomic_write, cube_cross, save_png


def previews(arrays: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """uint8 cube crosses of each attachment. Position: xyz / max |xyz| * 0.5 + 0.5 (the scale is
    gbuffer.json's "position_preview_scale"); depth: k / (2^24 - 1) as grey."""
    out = {"color": cube_cross(arrays["color"]), "normal": cube_cross(arrays["normal"])}
    pos = arrays["position"]
    scale = float(np.abs(pos[..., :3]).max()) or 1.0
    p = np.clip(pos[..., :3] / np.float32(scale) * np.float32(0.5) + np.float32(0.5), 0, 1)
    p8 = np.concatenate([np.rint(p * 255).astype(np.uint8),
                         np.where(pos[..., 3:4] > 0, 255, 0).astype(np.uint8)], axis=-1)
    out["position"] = cube_cross(p8)
    d = (arrays["depth"].astype(np.uint64) * 255 + (2 ** 24 - 1) // 2) // (2 ** 24 - 1)
    out["depth"] = cube_cross(d.astype(np.uint8)[..., None])[..., 0]
    return out


def export_gbuffer(gbuffer, outdir: Path, info: dict | None = None) -> list[Path]:
    """Write the previews, gbuffer.npz (exactly the four attachments: color, normal, position,
    depth) and gbuffer.json (``info``, normally refrender.provenance.provenance(cfg, size=...),
    plus the layout and the preview scale)."""
    arrays = gbuffer.arrays()
    written = []
    for name, img in previews(arrays).items():
        written.append(save_png(outdir / f"{name}.png", img))
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    data = buf.getvalue()
    written.append(_atomic_write(outdir / "gbuffer.npz", lambda tmp: Path(tmp).write_bytes(data)))
    meta = dict(info or {})
    meta["arrays"] = {name: {"dtype": a.dtype.str, "shape": list(a.shape)} for name, a in arrays.items()}
    meta["layout"] = ("(face, row, column, ...): faces +X, -X, +Y, -Y, +Z, -Z (GL order); row 0 is t = 0; "
                      "depth is the DEPTH24 integer k of k / (2^24 - 1)")
    meta["position_preview_scale"] = float(np.abs(arrays["position"][..., :3]).max())
    text = json.dumps(meta, indent=1, sort_keys=True) + "\n"
    written.append(_atomic_write(outdir / "gbuffer.json", lambda tmp: Path(tmp).write_text(text, encoding="utf-8")))
    return written
