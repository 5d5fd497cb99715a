"""One file written whole or not at all: the golden harness's files (goldens, the manifest,
the report and summary) and anything else that must never be read half-written.

The bytes go to a temporary file beside the target (``.NAME.XXXXXXXX.tmp``), which is
given the mode a plain ``open`` would give under the process's umask (mkstemp makes it
0600), then renamed over the target (``os.replace``: atomic on POSIX and Windows within one
file system). If anything fails, or the process is interrupted, before the rename, the
temporary file is removed and the target is as it was."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path


def umask() -> int:
    """The process's umask (read by setting and restoring it)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def write_atomic(path, data: bytes | str, make_parents: bool = True) -> Path:
    """Write ``data`` (str: UTF-8) to ``path`` atomically (module doc); its folder is made
    first when ``make_parents``. Raises OSError where it cannot be written."""
    path = Path(path)
    if make_parents:
        path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data.encode("utf-8") if isinstance(data, str) else data)
        os.chmod(tmp, 0o666 & ~umask())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    return path
