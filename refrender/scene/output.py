"""Writing outputs: atomic PNG/GIF/APNG/WebP files through pillow, folders written as a
whole, and cube-cross layouts.

- A file is written to a temporary name in its folder and renamed into place.
- A folder (``OutputFolder``) is written as a temporary sibling and renamed into
  place when complete; an existing folder is replaced as a whole, and only when it
  holds nothing but what the same writer writes (a previous output): never a
  mixture of old and new files, never someone else's files deleted.
- Files and folders get the modes the umask gives (0666 / 0777 minus the umask),
  as every other tool's, not mkstemp's private 0600.
- Where an output goes is checked before any rendering (``check_image_path``,
  ``animation_target``, ``OutputFolder``); an OSError while writing is a
  UserError naming the path; a failure or an interrupt (KeyboardInterrupt,
  refrender.errors.Terminated) at any step leaves nothing behind.
- What a kill (SIGKILL, a lost machine) leaves, the next write of the same output
  removes: every temporary is named ``.<output name>.<pid>-<host>.<random>.tmp``
  (``.old`` for a replaced folder on its way out, ``temporary_prefix``), and
  ``remove_stale`` removes the temporaries of an output whose process is gone on this
  host (the pid is no live process; another host's are left alone). Nothing else
  is ever removed: only those names, only of that output.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import shutil
import socket
import tempfile
from pathlib import Path

import numpy as np
from PIL import Image

from refrender.atomicfile import umask
from refrender.pngfile import png_bytes as encode_png
from refrender.errors import UserError, shown_path
from refrender.signals import deferred_signals

ANIMATION_FORMATS = {".gif": "GIF", ".png": "PNG", ".apng": "PNG", ".webp": "WEBP"}
FRAME_NAME = re.compile(r"frame_[0-9]{5,}\.png")

# A temporary of refrender's own (module doc): output name, pid, host, mkstemp's random part.
OWN_TEMPORARY = re.compile(r"\.(?P<name>.+)\.(?P<pid>[0-9]{1,10})-(?P<host>[0-9a-f]{8})\.[a-z0-9_]{8}\.(?:tmp|old)")

# Unfolded cube: (row, column) of each face (GL order) in a 3 x 4 grid of face-sized cells.
# Each face is shown in texture layout (s to the right, t downward); neighbours share edges.
CROSS_CELLS = {0: (1, 2), 1: (1, 0), 2: (0, 1), 3: (2, 1), 4: (1, 1), 5: (1, 3)}




def _cannot(path, exc: OSError, doing: str = "write") -> UserError:
    return UserError(f"{shown_path(path)}: cannot {doing} ({exc.strerror or exc})")


def _folder_of(path: Path) -> Path:
    return path.parent if str(path.parent) else Path(".")


def _host() -> str:
    return hashlib.sha256(socket.gethostname().encode("utf-8", "replace")).hexdigest()[:8]


def temporary_prefix(name: str) -> str:
    """The start of the name of a temporary of output ``name`` made by this process (module doc)."""
    return f".{name}.{os.getpid()}-{_host()}."


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's live process
        return True
    except OverflowError:  # no pid is that large
        return False
    return True


def stale_temporaries(folder: Path, name: str | None = None) -> list[Path]:
    """refrender's own temporaries in folder (of output ``name``, or of any) whose process is
    gone: made on this host by a pid that is no live process."""
    host, found = _host(), []
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return []
    for entry in entries:
        m = OWN_TEMPORARY.fullmatch(entry.name)
        if m and (name is None or m["name"] == name) and m["host"] == host and not _alive(int(m["pid"])):
            found.append(Path(folder) / entry.name)
    return found


def remove_stale(folder: Path, name: str | None = None) -> list[Path]:
    """Remove stale_temporaries(folder, name); the paths removed."""
    removed = stale_temporaries(folder, name)
    for path in removed:
        if path.is_dir() and not path.is_symlink():
            shutil.rmtree(path, ignore_errors=True)
        else:
            path.unlink(missing_ok=True)
    return removed


PROBE = "refrender-probe"   # check_writable's file


def check_writable(folder: Path, path) -> None:
    """UserError unless a file can be created in folder (an existing folder): found before rendering."""
    if not folder.is_dir():
        state = "is not a folder" if folder.exists() else "does not exist"
        raise UserError(f"{shown_path(path)}: {shown_path(folder)} {state}")
    # named as refrender's own temporaries are (OWN_TEMPORARY), so that a probe a SIGKILL
    # left between these lines is removed by the next check and is no foreign file to a
    # sweep's resume (distributed/sweep.check_sweep_folder)
    remove_stale(folder, PROBE)
    try:
        fd, probe = tempfile.mkstemp(prefix=temporary_prefix(PROBE), suffix=".tmp", dir=folder)
    except OSError as exc:
        raise _cannot(path, exc, f"write in {shown_path(folder)}") from None
    os.close(fd)
    os.unlink(probe)


def _atomic_write(path: Path, write) -> Path:
    path = Path(path)
    folder = _folder_of(path)
    if not folder.is_dir():
        raise UserError(f"{shown_path(path)}: folder {shown_path(folder)} does not exist")
    if not OWN_TEMPORARY.fullmatch(Path(os.path.abspath(folder)).name):  # a fresh temporary folder has none
        remove_stale(folder, path.name)
    tmp = None
    try:
        fd, tmp = tempfile.mkstemp(prefix=temporary_prefix(path.name), suffix=".tmp", dir=folder)
        os.close(fd)
        write(tmp)
        os.chmod(tmp, 0o666 & ~umask())
        os.replace(tmp, path)
    except BaseException as exc:
        if tmp is not None and os.path.exists(tmp):
            os.unlink(tmp)
        if isinstance(exc, OSError):
            raise _cannot(path, exc) from None
        raise
    return path


def window_image(image: np.ndarray) -> np.ndarray:
    """What a window shows of an (h, w, 4) RGBA8 frame: its RGB, (h, w, 3). The framebuffer's
    alpha is no opacity (the blending leaves it below 255 where seaweed is), so the images made
    for people (`refrender render`, `animate`, the gallery) drop it; the exchange layout, the
    goldens and Scene.render keep the RGBA."""
    return np.ascontiguousarray(image[..., :3])


def png_bytes(image: np.ndarray, info: dict | None = None, compress_level: int = 6) -> bytes:
    """An (h, w, 3|4) uint8 image (row 0 = top) as PNG, with no time chunk. With ``info``
    (refrender.provenance.provenance(...)), one tEXt chunk, keyword "refrender", holds it as
    JSON with sorted keys: how to reproduce the image. The bytes depend only on the inputs
    (and the zlib level: every file refrender writes uses 6)."""
    text = None if info is None else {"refrender": json.dumps(info, sort_keys=True, separators=(",", ":"))}
    return encode_png(image, compress_level, text)


def save_png(path, image: np.ndarray, info: dict | None = None) -> Path:
    """An image as a PNG file (png_bytes)."""
    return save_bytes(path, png_bytes(image, info))


def save_bytes(path, data: bytes) -> Path:
    """A file's bytes (an encoded image, e.g. from another process), written atomically."""
    return _atomic_write(Path(path), lambda tmp: Path(tmp).write_bytes(data))


def check_image_path(path) -> Path:
    """The PNG that `refrender render -o` writes, checked before rendering."""
    raw = str(path)
    path = Path(path)
    if path.suffix.lower() != ".png" or raw.endswith(("/", os.sep)):
        raise UserError(f"{shown_path(raw)}: the output must be a .png file")
    if path.is_dir():
        raise UserError(f"{shown_path(path)}: is a folder; give a file name ending in .png")
    check_writable(_folder_of(path), path)
    return path


def animation_target(raw) -> tuple[Path, str]:
    """(path, format) for `refrender animate -o`: a .gif/.png/.apng/.webp file, or a folder
    (no extension, or a name ending in '/'), checked before rendering."""
    raw = str(raw)
    path = Path(raw)
    suffix = path.suffix.lower()
    if raw.endswith(("/", os.sep)) or not suffix:
        return path, "FOLDER"
    if suffix not in ANIMATION_FORMATS:
        raise UserError(f"{shown_path(path)}: unknown animation format '{shown_path(suffix)}'; expected .gif, "
                        ".png (APNG), .apng, .webp, or a folder name (or a name ending in '/') for one PNG "
                        "per frame")
    if path.is_dir():
        raise UserError(f"{shown_path(path)}: is a folder; give a file name, or '{shown_path(raw)}/' "
                        "for one PNG per frame")
    check_writable(_folder_of(path), path)
    return path, ANIMATION_FORMATS[suffix]


def save_animation(path: Path, fmt: str, frames, fps: float) -> Path:
    """Write RGB(A) frames (arrays or pillow images) as one animated file (GIF, APNG, WebP)."""
    images = [f if isinstance(f, Image.Image) else Image.fromarray(window_image(f)) for f in frames]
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


class OutputFolder:
    """A folder written as a whole (module doc)::

        out = OutputFolder("frames", owns=FRAME_NAME.fullmatch, what="frames")  # checks, before rendering
        with out as tmp:                      # a temporary sibling folder
            save_png(tmp / "frame_00000.png", image)
        # here "frames" holds exactly what was written into tmp

    ``owns(name)`` says whether a file of an existing folder is one this writer writes:
    the folder is replaced only if all of its entries are (and, with ``marker``, if the
    marker file is among them: a folder of someone's PNGs is not a previous bundle);
    with ``trees``, an owned entry may be a folder too. Entering removes what killed
    writers of the same folder left (``remove_stale``), unless ``tidy`` is False (a caller
    that tidies the parent once for many folders).
    """

    def __init__(self, path, owns, what: str, marker: str | None = None, trees: bool = False,
                 tidy: bool = True):
        self.final = Path(os.path.abspath(path))
        self.shown = shown_path(path)
        self.owns, self.what, self.marker, self.trees, self.tidy = owns, what, marker, trees, tidy
        self.tmp: Path | None = None
        self._check_target()
        self.base = self.final.parent
        while not self.base.exists():  # missing parents are made when the folder is committed
            self.base = self.base.parent
        check_writable(self.base, path)

    def _check_target(self) -> None:
        final = self.final
        if final.is_symlink():
            raise UserError(f"{self.shown}: is a symbolic link; give the folder itself")
        if final.exists() and not final.is_dir():
            raise UserError(f"{self.shown}: exists and is not a folder")
        if not final.exists():
            return
        if final == Path(final.anchor) or Path.cwd().is_relative_to(final):
            raise UserError(f"{self.shown}: is the current folder or holds it; give a new folder")
        names = [p.name for p in final.iterdir()]
        kept = (lambda p: p.is_file() or p.is_dir() and not p.is_symlink()) if self.trees else Path.is_file
        others = sorted(n for n in names if not (kept(final / n) and self.owns(n)))
        if names and self.marker and self.marker not in names:
            others = others or sorted(names)
        if others:
            listed = ", ".join(shown_path(n) for n in others[:3]) + (", ..." if len(others) > 3 else "")
            raise UserError(f"{self.shown}: holds files that are not {self.what} ({listed}); it would be "
                            "replaced as a whole: give a new or empty folder")

    def __enter__(self) -> Path:
        try:
            if self.tidy:
                remove_stale(self.base, self.final.name)
            self.tmp = Path(tempfile.mkdtemp(prefix=temporary_prefix(self.final.name), suffix=".tmp",
                                             dir=self.base))
            os.chmod(self.tmp, 0o777 & ~umask())
        except BaseException as exc:
            self._discard()
            if isinstance(exc, OSError):
                raise _cannot(self.shown, exc) from None
            raise
        return self.tmp

    def __exit__(self, kind, exc, tb) -> None:
        if kind is not None:
            self._discard()
            return
        with deferred_signals():  # an interrupt now would tear the rename pair
            try:
                self._commit()
            except BaseException as error:
                self._discard()
                if isinstance(error, OSError):
                    raise _cannot(self.shown, error) from None
                raise

    def _discard(self) -> None:
        if self.tmp is not None and self.tmp.exists():
            shutil.rmtree(self.tmp, ignore_errors=True)

    def _commit(self) -> None:
        self._check_target()  # the folder may have changed while rendering
        if not self.final.exists():
            made = []
            try:
                for parent in reversed(self.final.parents):
                    if not parent.exists():
                        os.mkdir(parent, 0o777)  # mkdir applies the umask itself
                        made.append(parent)
                os.rename(self.tmp, self.final)
            except BaseException:
                for parent in reversed(made):
                    os.rmdir(parent)
                raise
            return
        old = Path(tempfile.mkdtemp(prefix=temporary_prefix(self.final.name), suffix=".old", dir=self.base))
        try:
            os.rename(self.final, old / "folder")  # the old folder, whole, out of the way
        except BaseException:
            os.rmdir(old)
            raise
        try:
            os.rename(self.tmp, self.final)
        except BaseException:
            os.rename(old / "folder", self.final)
            os.rmdir(old)
            raise
        shutil.rmtree(old, ignore_errors=True)
