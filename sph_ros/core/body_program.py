"""A driven body's twist program: piecewise-constant twist commands at given times, optionally
repeated with a period (a paddle sweeping back and forth). The Simulation issues each command
as the clock reaches it, exactly as if a caller had sent it (set_body_motion, bounded
accelerations included); a command from a caller ends the body's program.

    TwistProgram(((0.0, (0.5, 0.0), 0.0), (2.0, (-0.5, 0.0), 0.0)), period=4.0)
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from .validation import is_finite_number


@dataclass(frozen=True)
class TwistProgram:
    steps: tuple            # ((t [s], (v_x, v_y) [m/s], omega [rad/s]), ...), t ascending from 0
    period: float = 0.0     # s; 0 = not repeated (the last command holds)

    def __post_init__(self):
        steps = tuple((float(t), (float(v[0]), float(v[1])), float(w)) for t, v, w in self.steps)
        times = [s[0] for s in steps]
        values = [x for t, v, w in steps for x in (t, *v, w)]
        if not steps or times[0] != 0.0 or times != sorted(times) \
                or not all(is_finite_number(x) for x in values):
            raise ValueError("a twist program needs finite steps (t, (v_x, v_y), omega) with "
                             "ascending times from t = 0")
        if not (is_finite_number(self.period) and (self.period == 0.0
                                                   or self.period > times[-1])):
            raise ValueError(f"twist program period = {self.period!r} s must be 0 (once) or "
                             f"longer than its last step's time {times[-1]:g} s")
        object.__setattr__(self, "steps", steps)

    def index_at(self, t: float) -> tuple:
        """(repetition, step) in force at program time t >= 0."""
        rep = 0
        if self.period > 0.0:
            rep = int(math.floor(t / self.period))
            t -= rep * self.period
        k = max(i for i, s in enumerate(self.steps) if s[0] <= t + 1e-12)
        return rep, k
