"""Progress lines for long runs, on stderr so that stdout stays the report."""
from __future__ import annotations

import sys
import time


class Progress:
    """Prints `label: 42% (extra)` at most every `every` seconds, and a closing line."""

    def __init__(self, label: str, every: float = 5.0, stream=None, enabled: bool = True):
        self.label = label
        self.every = every
        self.stream = stream or sys.stderr
        self.enabled = enabled
        self._t0 = self._last = time.perf_counter()

    def update(self, fraction: float, extra: str = "") -> None:
        now = time.perf_counter()
        if self.enabled and now - self._last >= self.every:
            self._last = now
            self._print(f"{100.0 * min(max(fraction, 0.0), 1.0):3.0f}%"
                        f" after {now - self._t0:.0f} s{', ' + extra if extra else ''}")

    def done(self, text: str) -> None:
        if self.enabled:
            self._print(text)

    def _print(self, text: str) -> None:
        print(f"  {self.label}: {text}", file=self.stream, flush=True)
