"""The one PNG encoder: every PNG refrender writes (user images, the exchange layout's
stages, goldens, asset pictures, report and serve images) is these bytes.

Pillow with no time chunk, no dpi and no pnginfo but the tEXt chunks asked for, so the
bytes depend only on the pixels, the zlib level and the text: IHDR, [tEXt], IDAT, IEND.
Colour type from the array: (h, w, 3) uint8 is RGB, (h, w, 4) RGBA, (h, w) grey."""

from __future__ import annotations

import io

import numpy as np


def png_bytes(image: np.ndarray, compress_level: int = 6, text: dict | None = None) -> bytes:
    """``image`` (uint8, row 0 = top) as PNG bytes at zlib ``compress_level``, with one tEXt
    chunk per ``text`` item (keyword: value), in the dict's order."""
    from PIL import Image
    from PIL.PngImagePlugin import PngInfo

    options = {}
    if text:
        info = PngInfo()
        for keyword, value in text.items():
            info.add_text(keyword, value)
        options["pnginfo"] = info
    buffer = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(image)).save(buffer, format="PNG", compress_level=compress_level,
                                                     optimize=False, **options)
    return buffer.getvalue()
