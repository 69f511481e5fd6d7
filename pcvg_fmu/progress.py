"""A small text progress bar for long runs (stderr; quiet when not a terminal unless forced)."""
from __future__ import annotations

import sys
import time

__all__ = ["ProgressBar", "null_progress"]


class ProgressBar:
    """``with ProgressBar(total, "label") as bar: bar.update(k)``.

    On a terminal it shows the share done, the time spent and the estimated time left (ETA, from the rate
    so far).
    Redraws at most every ``interval`` seconds.  On a non-terminal stream it
    prints one line at start and one at the end, so logs stay readable.
    """

    def __init__(self, total: float, label: str = "", stream=None, interval: float = 0.1, width: int = 30):
        self.total = float(total) if total else 1.0
        self.label = label
        self.stream = stream or sys.stderr
        self.interval = interval
        self.width = width
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self._last = 0.0
        self._start = time.perf_counter()

    def __enter__(self):
        self._start = time.perf_counter()
        if not self.tty:
            self.stream.write(f"{self.label} ...\n")
            self.stream.flush()
        return self

    def update(self, done: float) -> None:
        now = time.perf_counter()
        if not self.tty or now - self._last < self.interval:
            return
        self._last = now
        self._draw(done, now)

    def _draw(self, done, now):
        frac = min(max(done / self.total, 0.0), 1.0)
        filled = int(round(frac * self.width))
        bar = "#" * filled + "-" * (self.width - filled)
        elapsed = now - self._start
        eta = f" ETA {_clock(elapsed * (1.0 - frac) / frac)}" if 0.0 < frac < 1.0 else " " * 12
        self.stream.write(f"\r{self.label} [{bar}] {100 * frac:5.1f}% {elapsed:6.1f}s{eta}")
        self.stream.flush()

    def __exit__(self, exc_type, exc, tb):
        now = time.perf_counter()
        if self.tty:
            self._draw(self.total if exc_type is None else self._last, now)
            self.stream.write("\n")
        status = "done" if exc_type is None else "failed"
        if not self.tty:
            self.stream.write(f"{self.label} {status} in {now - self._start:.1f}s\n")
        self.stream.flush()
        return False


def _clock(seconds: float) -> str:
    """``m:ss`` (or ``h:mm:ss``) of a remaining time."""
    s = int(round(seconds))
    h, rest = divmod(s, 3600)
    m, s = divmod(rest, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


class _NullProgress:
    def __enter__(self):
        return self

    def update(self, done):
        pass

    def __exit__(self, *exc):
        return False


def null_progress(*args, **kwargs):
    return _NullProgress()
