"""A small progress indicator for the command line, on stderr and only on a terminal.

``Progress(label, enabled)`` is a context manager: it stays silent for the first ``delay``
seconds (short work shows nothing), then redraws one status line — a spinner with the elapsed
time, or ``label 45/200`` once :meth:`update` has been given a total — and clears the line at the
end. With ``enabled=False`` (``--quiet``, or stderr not a terminal) it does nothing at all.
With ``lines=True`` (for a stream that is not a terminal: a log, a CI job) it writes a plain
line instead — ``label 45/200 (22%) 3.1 s`` — first after :attr:`Progress.line_delay` seconds,
then every :attr:`Progress.line_every` seconds, and a last one when it ends.
"""

from __future__ import annotations

import contextlib
import sys
import threading
import time

_FRAMES = "|/-\\"


def wanted(quiet: bool = False, stream=None) -> bool:
    """Show progress? Not with ``quiet``, and only when the stream is a terminal."""
    if quiet:
        return False
    try:
        return bool((sys.stderr if stream is None else stream).isatty())
    except (AttributeError, ValueError):
        return False


class Progress:
    """Spinner / counter on one line of ``stream`` (stderr), drawn by a background thread."""

    line_delay = 2.0
    line_every = 5.0

    def __init__(self, label: str, enabled: bool = True, stream=None, delay: float = 0.8,
                 interval: float = 0.1, lines: bool = False):
        self.label = label
        self.lines = lines
        self.enabled = enabled
        self.stream = sys.stderr if stream is None else stream
        self.delay = delay
        self.interval = interval
        self.done = 0
        self.total: int | None = None
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._drawn = False
        self._t0 = 0.0

    def update(self, done: int, total: int | None = None) -> None:
        """Report ``done`` of ``total`` steps (callable as a matplotlib progress_callback)."""
        self.done = int(done)
        if total is not None:
            self.total = int(total)

    __call__ = update

    def _line(self) -> str:
        el = time.monotonic() - self._t0
        spin = _FRAMES[int(el / self.interval) % len(_FRAMES)]
        if self.total:
            pct = 100.0 * self.done / self.total
            return f"{spin} {self.label} {self.done}/{self.total} ({pct:.0f}%) {el:.1f} s"
        return f"{spin} {self.label}… {el:.1f} s"

    def _run(self) -> None:
        first, every = ((self.line_delay, self.line_every) if self.lines
                        else (self.delay, self.interval))
        if self._stop.wait(first):
            return
        while True:
            self._write(self._line()[2:] + "\n" if self.lines else "\r" + self._line() + "\x1b[K")
            self._drawn = True
            if self._stop.wait(every):
                return

    def _write(self, text: str) -> None:
        with contextlib.suppress(OSError, ValueError):   # (a closed or broken stream)
            self.stream.write(text)
            self.stream.flush()

    def __enter__(self) -> Progress:
        self._t0 = time.monotonic()
        if self.enabled:
            self._thread = threading.Thread(target=self._run, daemon=True)
            self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        if self._thread is not None:
            self._stop.set()
            self._thread.join()
            if self._drawn:
                self._write(self._line()[2:] + "\n" if self.lines else "\r\x1b[K")
