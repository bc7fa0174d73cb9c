"""The solver's notices (solvers/base.Notice) turned into Python warnings: throttled per
category to one per Notice.interval simulated seconds, each saying how many events it stands
for, and issued at the caller of the Simulation's method that ran the step.
"""
from __future__ import annotations

import math
import warnings


class Notices:
    def __init__(self):
        self.warned_at: dict[type, float] = {}    # per warning category, simulated time
        self.unreported: dict[type, int] = {}     # events since the category's last warning
        self.pending: list[tuple[str, type]] = []

    def collect(self, notes, time: float, step: int) -> None:
        """Take `notes` from the step `step` that ran at simulated `time` [s]; those due are
        kept for emit()."""
        for note in notes:
            cat = note.category
            self.unreported[cat] = self.unreported.get(cat, 0) + note.count
            if time - self.warned_at.get(cat, -math.inf) < note.interval:
                continue
            text = note.message
            if note.interval > 0.0:
                text += (f" (t = {time:.4g} s, step {step}; "
                         f"{self.unreported[cat]} {note.counted} since the last warning)")
            self.pending.append((text, cat))
            self.warned_at[cat] = time
            self.unreported[cat] = 0

    def emit(self, stacklevel: int) -> None:
        """Issue the collected warnings at the frame `stacklevel` above the caller."""
        pending, self.pending = self.pending, []
        for text, cat in pending:
            warnings.warn(text, cat, stacklevel=stacklevel + 1)
