"""A small progress bar on stderr for long work (shown only when stderr is a terminal)."""

from __future__ import annotations

import sys
import time


class Progress:
    """``with Progress(total, "rendering") as bar: ... bar.advance()``"""

    def __init__(self, total: int, label: str, enabled: bool | None = None, stream=None):
        self.total = max(int(total), 1)
        self.label = label
        self.done = 0
        self.stream = stream or sys.stderr
        self.enabled = self.stream.isatty() if enabled is None else enabled
        self._start = time.perf_counter()  # display only: never reaches an image

    def __enter__(self):
        self._draw()
        return self

    def __exit__(self, *exc):
        if self.enabled:
            self.stream.write("\n")
            self.stream.flush()

    def advance(self, n: int = 1, note: str = ""):
        self.done = min(self.done + n, self.total)
        self._draw(note)

    def _draw(self, note: str = ""):
        if not self.enabled:
            return
        width = 30
        filled = int(width * self.done / self.total)
        elapsed = time.perf_counter() - self._start
        bar = "#" * filled + "-" * (width - filled)
        self.stream.write(f"\r{self.label} [{bar}] {self.done}/{self.total} {elapsed:6.1f}s {note:<24}")
        self.stream.flush()
