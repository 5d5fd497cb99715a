"""The G-buffer as files: cube-cross previews for people, one npz of exact arrays for ports,
and gbuffer.json saying how to reproduce them (docs/assets.md, "The G-buffer export")."""

from __future__ import annotations

import io
import json
from pathlib import Path

import numpy as np

from refrender.scene.output import save_bytes, save_png
from refrender.scene.stage_images import ATTACHMENTS, depth_range, gbuffer_view, position_scale


def previews(arrays: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """RGB cube crosses of each attachment, one pixel a texel (4N x 3N), faces labelled +X .. -Z
    where they have 48 px or more (stage_images.gbuffer_view):
    position xyz / max |xyz| * 0.5 + 0.5 (the scale is gbuffer.json's "position_preview_scale"),
    depth as grey over the object texels' range (gbuffer.json's "depth_preview_range")."""
    return {name: gbuffer_view(arrays, name, cell_min=1)[0] for name in ATTACHMENTS}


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
    written.append(save_bytes(outdir / "gbuffer.npz", buf.getvalue()))
    meta = dict(info or {})
    meta["arrays"] = {name: {"dtype": a.dtype.str, "shape": list(a.shape)} for name, a in arrays.items()}
    meta["layout"] = ("(face, row, column, ...): faces +X, -X, +Y, -Y, +Z, -Z (GL order); row 0 is t = 0; "
                      "depth is the DEPTH24 integer k of k / (2^24 - 1)")
    meta["position_preview_scale"] = position_scale(arrays["position"])
    lo, hi = depth_range(arrays["depth"], arrays["position"])
    meta["depth_preview_range"] = {"lo": lo, "hi": hi, "shown_as": "grey (k - lo) / (hi - lo), clamped: black = the "
                                   "nearest object, white = the farthest object and beyond"}
    text = json.dumps(meta, indent=1, sort_keys=True) + "\n"
    written.append(save_bytes(outdir / "gbuffer.json", text.encode("utf-8")))
    return written
