"""Canonical encoding of golden images and arrays.

Goldens are compared as *decoded pixels*, never as file bytes, and identified by
the sha256 of a canonical buffer:

    sha256( "<dtype.str>:<shape joined by 'x'>;"  (ASCII)
            + the array's bytes in C order, little-endian )

e.g. a 64x64 RGBA8 image hashes ``b"|u1:64x64x4;" + pixels.tobytes()`` and a
float32 depth buffer ``b"<f4:64x64;" + depth.tobytes()``. Anyone (a GPU port's
harness in another language) can recompute it from the formula.

Files are written canonically so that rewriting an unchanged golden changes no
byte: PNGs through Pillow with a fixed zlib level and no metadata chunks (no tIME,
tEXt, pHYs ...), arrays as .npz zip archives with fixed member order, timestamps
and compression level.

Reading never trusts a file: a PNG or .npz that does not decode (truncated, another
format, a member that is not a plain numeric .npy: pickled objects are never loaded)
raises ``CorruptFile``, a UserError naming the file, whatever the decoder raised.
"""

from __future__ import annotations

import hashlib
import io
import struct
import zipfile
import zlib
from pathlib import Path

import numpy as np
from PIL import Image

from refrender.atomicfile import write_atomic
from refrender.errors import UserError
from refrender.pngfile import png_bytes as encode_png

PNG_ZLIB_LEVEL = 9  # fixed: the same pixels always give the same PNG bytes
NPZ_ZLIB_LEVEL = 6
ZIP_EPOCH = (1980, 1, 1, 0, 0, 0)  # the earliest time a zip entry can hold
IMAGE_MODES = {3: "RGB", 4: "RGBA"}
ZIP_MAGIC = b"PK\x03\x04"
# What the decoders raise for a damaged file (pillow: OSError "image file is truncated",
# SyntaxError "broken PNG file", struct.error; zipfile and numpy: BadZipFile, EOFError,
# zlib.error, ValueError for a pickled member under allow_pickle=False).
DECODE_ERRORS = (OSError, ValueError, SyntaxError, EOFError, struct.error, zlib.error, zipfile.BadZipFile,
                 KeyError, IndexError, TypeError, Image.DecompressionBombError)


class CorruptFile(UserError):
    """A golden (or artifact) file that cannot be decoded as what it should be."""


def _name(source) -> str:
    return str(getattr(source, "name", None) or source) if not isinstance(source, io.BytesIO) else "<bytes>"


def canonical_array(array: np.ndarray) -> np.ndarray:
    """The array as a C-contiguous, little-endian copy (bytes are then well defined)."""
    array = np.asarray(array)
    if array.dtype.hasobject or array.dtype.fields is not None:
        raise UserError(f"golden arrays must be plain numeric arrays, got dtype {array.dtype}")
    if array.dtype.byteorder == ">":
        array = array.astype(array.dtype.newbyteorder("<"))
    return np.ascontiguousarray(array)


def canonical_image(image, what: str = "image") -> np.ndarray:
    """Check that ``image`` is uint8 (h, w, 3|4), row 0 = top, and return it canonical."""
    image = np.asarray(image)
    if image.dtype != np.uint8:
        raise UserError(
            f"golden {what}: expected dtype uint8 (convert float colours once, e.g. "
            f"np.clip(np.rint(x * 255), 0, 255).astype(np.uint8)), got {image.dtype}"
        )
    if image.ndim != 3 or image.shape[2] not in IMAGE_MODES or 0 in image.shape:
        raise UserError(f"golden {what}: expected shape (height, width, 3 or 4), got {image.shape}")
    return canonical_array(image)


def array_sha256(array: np.ndarray) -> str:
    """sha256 of the canonical buffer: dtype and shape header, then the bytes."""
    array = canonical_array(array)
    header = f"{array.dtype.str}:{'x'.join(str(n) for n in array.shape)};".encode("ascii")
    digest = hashlib.sha256(header)
    digest.update(memoryview(array).cast("B"))
    return digest.hexdigest()


def describe(array: np.ndarray) -> dict:
    """The manifest's record of one buffer: sha256, shape, dtype."""
    array = canonical_array(array)
    return {"sha256": array_sha256(array), "shape": list(array.shape), "dtype": array.dtype.name}


def _atomic_write(path: Path, data: bytes) -> None:
    """Write through a temporary file so a crash never leaves half a golden (refrender.atomicfile)."""
    write_atomic(path, data)


def png_bytes(image: np.ndarray) -> bytes:
    """The canonical PNG encoding of a uint8 (h, w, 3|4) image."""
    # refrender.pngfile: no pnginfo, no dpi, so only IHDR, IDAT and IEND.
    return encode_png(canonical_image(image), compress_level=PNG_ZLIB_LEVEL)


def write_png(path, image: np.ndarray) -> None:
    _atomic_write(Path(path), png_bytes(image))


def read_png(path) -> np.ndarray:
    """Decode a PNG to uint8 (h, w, 3|4), row 0 = top; CorruptFile if it does not decode."""
    try:
        with Image.open(path, formats=["PNG"]) as img:
            img.load()
            if img.mode not in ("RGB", "RGBA"):
                has_alpha = "A" in img.getbands() or "transparency" in img.info
                img = img.convert("RGBA" if has_alpha else "RGB")
            return np.array(img, dtype=np.uint8)
    except DECODE_ERRORS as exc:
        raise CorruptFile(f"{_name(path)}: not a whole PNG ({type(exc).__name__}: {exc})") from None


def png_chunk_types(data: bytes) -> list[str]:
    """The chunk types of a PNG file in order (for the canonical-encoding checks)."""
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError("not a PNG file")
    types, pos = [], 8
    while pos < len(data):
        (length,) = struct.unpack(">I", data[pos:pos + 4])
        types.append(data[pos + 4:pos + 8].decode("ascii"))
        pos += 12 + length
    return types


def npz_bytes(arrays: dict) -> bytes:
    """A canonical .npz: members sorted by name, fixed timestamps and zlib level."""
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED, compresslevel=NPZ_ZLIB_LEVEL) as zf:
        for name in sorted(arrays):
            member = io.BytesIO()
            np.lib.format.write_array(member, canonical_array(arrays[name]), allow_pickle=False)
            info = zipfile.ZipInfo(f"{name}.npy", date_time=ZIP_EPOCH)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            zf.writestr(info, member.getvalue())
    return buffer.getvalue()


def write_npz(path, arrays: dict) -> None:
    _atomic_write(Path(path), npz_bytes(arrays))


def read_npz(path) -> dict:
    """The arrays of an .npz by name (member "NAME.npy"); CorruptFile unless it is a whole zip
    archive of plain numeric .npy members (objects are never unpickled)."""
    try:
        data = path.getvalue() if isinstance(path, io.BytesIO) else Path(path).read_bytes()
        if data[:4] != ZIP_MAGIC:
            raise ValueError("not a zip archive")
        with np.load(io.BytesIO(data), allow_pickle=False) as archive:
            arrays = {}
            for member in archive.files:
                array = archive[member]
                if not isinstance(array, np.ndarray) or array.dtype.hasobject or array.dtype.fields:
                    raise ValueError(f"member {member!r} is not a plain numeric .npy array")
                arrays[member] = array
            return arrays
    except DECODE_ERRORS as exc:
        raise CorruptFile(f"{_name(path)}: not a whole .npz of arrays ({type(exc).__name__}: {exc})") from None


def write_npy(path, array: np.ndarray) -> None:
    buffer = io.BytesIO()
    np.lib.format.write_array(buffer, canonical_array(array), allow_pickle=False)
    _atomic_write(Path(path), buffer.getvalue())
