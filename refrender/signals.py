"""SIGINT and SIGTERM for the command line: clean exits, whatever they interrupt.

``handled()`` (refrender.cli) makes SIGINT raise KeyboardInterrupt and SIGTERM
raise refrender.errors.Terminated, so that the writers' clean-up runs (no partial
output) and the CLI exits with "interrupted" (130) or "terminated" (143). It also
records that a signal came: numba's dispatcher can turn a KeyboardInterrupt raised
inside its call machinery into a SystemError, which the CLI then reports as the
interrupt it is. A second signal while the first one is being handled is ignored,
so that the clean-up finishes.

``deferred_signals()`` holds both signals for a short critical section (an output
folder's rename pair) and delivers them after it.
"""

from __future__ import annotations

import signal
import threading
from contextlib import contextmanager

from refrender.errors import Terminated

SIGNALS = (signal.SIGINT, signal.SIGTERM)


class Arrived:
    """Which signal came first (None: none)."""

    def __init__(self):
        self.signum = None


def _in_main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


@contextmanager
def handled():
    arrived = Arrived()
    if not _in_main_thread():  # signal handlers can only be set from the main thread
        yield arrived
        return

    def on_signal(signum, frame):
        if arrived.signum is not None:
            return  # the first one is being handled: let its clean-up finish
        arrived.signum = signum
        raise KeyboardInterrupt if signum == signal.SIGINT else Terminated

    old = {s: signal.signal(s, on_signal) for s in SIGNALS}
    try:
        yield arrived
    finally:
        for s, handler in old.items():
            signal.signal(s, handler if handler is not None else signal.SIG_DFL)


@contextmanager
def deferred_signals():
    """SIGINT and SIGTERM held while the block runs, then delivered to the handlers they had."""
    if not _in_main_thread():
        yield
        return
    pending = []
    old = {s: signal.getsignal(s) for s in SIGNALS}
    if any(h is None for h in old.values()):  # a handler not set from Python: cannot restore it
        yield
        return
    for s in SIGNALS:
        signal.signal(s, lambda signum, frame: pending.append(signum))
    try:
        yield
    finally:
        for s, handler in old.items():
            signal.signal(s, handler)
        for signum in pending[:1]:
            signal.raise_signal(signum)
