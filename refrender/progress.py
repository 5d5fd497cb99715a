"""A small progress bar on stderr for long work.

Shown when stderr is a terminal; with REFRENDER_PROGRESS=lines it is one plain line
per step instead, for logs and for tools (and tests) that watch a run from outside.
"""

from __future__ import annotations

import os
import sys
import time


class Progress:
    """``with Progress(total, "rendering") as bar: ... bar.advance()``; ``bar.note("...")``
    shows what is under way without counting a step (the work before the first one)."""

    def __init__(self, total: int, label: str, enabled: bool | None = None, stream=None):
        self.total = max(int(total), 1)
        self.label = label
        self.done = 0
        self.stream = stream or sys.stderr
        self.lines = os.environ.get("REFRENDER_PROGRESS") == "lines" and enabled is not False
        self.enabled = self.stream.isatty() if enabled is None else enabled
        self.enabled = self.enabled and not self.lines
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

    def note(self, note: str):
        self._draw(note)

    def _draw(self, note: str = ""):
        elapsed = time.perf_counter() - self._start
        if self.lines:
            self.stream.write(f"{self.label}: {self.done}/{self.total} {elapsed:.1f}s {note}\n")
            self.stream.flush()
        if not self.enabled:
            return
        width = 30
        filled = int(width * self.done / self.total)
        bar = "#" * filled + "-" * (width - filled)
        self.stream.write(f"\r{self.label} [{bar}] {self.done}/{self.total} {elapsed:6.1f}s {note:<24}")
        self.stream.flush()
