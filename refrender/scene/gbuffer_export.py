"""The G-buffer as files: cube-cross previews for people, one npz of exact arrays for ports."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from refrender.scene.output import _atomic_write, cube_cross, save_png


def previews(arrays: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """uint8 cube crosses of each attachment. Position: xyz / max |xyz| * 0.5 + 0.5 (the scale is
    in gbuffer.npz's 'position_scale'); depth: k / (2^24 - 1) as grey."""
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


def export_gbuffer(gbuffer, outdir: Path) -> list[Path]:
    arrays = gbuffer.arrays()
    written = []
    for name, img in previews(arrays).items():
        written.append(save_png(outdir / f"{name}.png", img))
    scale = np.float32(np.abs(arrays["position"][..., :3]).max())
    buf = io.BytesIO()
    np.savez(buf, **arrays, position_scale=scale)
    data = buf.getvalue()
    written.append(_atomic_write(outdir / "gbuffer.npz", lambda tmp: Path(tmp).write_bytes(data)))
    return written
