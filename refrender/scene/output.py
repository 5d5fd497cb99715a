"""Writing images: atomic PNG/GIF/APNG/WebP files through pillow, and cube-cross layouts.

Every file is written to a temporary name in its folder and renamed into place,
so a failure never leaves a partial output file behind.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np
from PIL import Image

from refrender.errors import UserError

ANIMATION_FORMATS = {".gif": "GIF", ".png": "PNG", ".apng": "PNG", ".webp": "WEBP"}

# Unfolded cube: (row, column) of each face (GL order) in a 3 x 4 grid of face-sized cells.
# Each face is shown in texture layout (s to the right, t downward); neighbours share edges.
CROSS_CELLS = {0: (1, 2), 1: (1, 0), 2: (0, 1), 3: (2, 1), 4: (1, 1), 5: (1, 3)}


def _atomic_write(path: Path, write) -> Path:
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise UserError(f"{path}: folder {folder} does not exist")
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=folder)
    os.close(fd)
    try:
        write(tmp)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def save_png(path, image: np.ndarray) -> Path:
    """An (h, w, 3|4) uint8 image (row 0 = top) as PNG, with no time or text chunks."""
    img = Image.fromarray(np.ascontiguousarray(image))
    return _atomic_write(Path(path), lambda tmp: img.save(tmp, format="PNG", compress_level=6))


def check_image_path(path) -> Path:
    path = Path(path)
    if path.suffix.lower() != ".png":
        raise UserError(f"{path}: the output must be a .png file")
    if path.is_dir():
        raise UserError(f"{path}: is a folder; give a file name ending in .png")
    if not (path.parent if str(path.parent) else Path(".")).is_dir():
        raise UserError(f"{path}: folder {path.parent} does not exist")
    return path


def animation_target(path) -> tuple[Path, str]:
    """(path, format) for `refrender animate -o`: a .gif/.png/.apng/.webp file, or a folder."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix in ANIMATION_FORMATS:
        if not (path.parent if str(path.parent) else Path(".")).is_dir():
            raise UserError(f"{path}: folder {path.parent} does not exist")
        return path, ANIMATION_FORMATS[suffix]
    if suffix:
        raise UserError(f"{path}: unknown animation format '{suffix}'; expected .gif, .png (APNG), "
                        ".apng, .webp, or a folder name for one PNG per frame")
    return path, "FOLDER"


def save_animation(path: Path, fmt: str, frames: list[np.ndarray], fps: float) -> Path:
    """Write the frames as one animated file (GIF, APNG, WebP) or a folder of PNGs."""
    if fmt == "FOLDER":
        path.mkdir(parents=True, exist_ok=True)
        for i, f in enumerate(frames):
            save_png(path / f"frame_{i:05d}.png", f)
        return path
    images = [Image.fromarray(np.ascontiguousarray(f[..., :3])) for f in frames]
    duration = int(round(1000.0 / fps))
    kwargs = dict(format=fmt, save_all=True, append_images=images[1:], duration=duration, loop=0)
    if fmt == "WEBP":
        kwargs["lossless"] = True
    return _atomic_write(path, lambda tmp: images[0].save(tmp, **kwargs))


def cube_cross(faces: np.ndarray) -> np.ndarray:
    """Six faces (6, n, n, C) in GL order and texture layout (row 0 = t 0) as one unfolded cross
    image (3n, 4n, C); cells outside the cross are zero."""
    n = faces.shape[1]
    out = np.zeros((3 * n, 4 * n) + faces.shape[3:], faces.dtype)
    for face, (r, c) in CROSS_CELLS.items():
        out[r * n:(r + 1) * n, c * n:(c + 1) * n] = faces[face]
    return out
