"""Simulated time against wall time.

Every frame advances the simulation by the same simulated interval (frame period x real-time
factor), however late it runs: time stays honest and nothing piles up. When a frame's work
overruns the period the timer simply skips the ticks it missed (rcl timers do not queue them);
this class counts those dropped frames and the lag, and measures the real-time factor achieved.
"""
from __future__ import annotations

import time


class FramePacer:
    def __init__(self, frame_rate: float, real_time_factor: float, clock=time.monotonic):
        self.clock = clock
        self.configure(frame_rate, real_time_factor)
        self.frames = 0          # frames run
        self.late_frames = 0     # frames whose work took longer than the period
        self.dropped_frames = 0  # timer ticks skipped because a frame ran late
        self.lag = 0.0           # wall seconds behind the ideal schedule, summed over frames
        self.last_work = 0.0     # wall seconds of the last frame's work
        self._last_start = None
        self._started = clock()
        self._window = (clock(), 0.0)   # (wall start, simulated seconds since)

    def configure(self, frame_rate: float, real_time_factor: float) -> None:
        self.period = 1.0 / float(frame_rate)
        self.real_time_factor = float(real_time_factor)

    @property
    def sim_step(self) -> float:
        """Simulated seconds per frame."""
        return self.period * self.real_time_factor

    def frame_started(self) -> None:
        now = self.clock()
        if self._last_start is not None:
            gap = now - self._last_start
            if gap > 1.5 * self.period:
                self.dropped_frames += int(gap / self.period + 0.5) - 1
                self.lag += gap - self.period
        self._last_start = now
        self._started = now

    def frame_done(self, simulated: float) -> None:
        self.last_work = self.clock() - self._started
        self.frames += 1
        if self.last_work > self.period:
            self.late_frames += 1
        start, sim = self._window
        self._window = (start, sim + simulated)

    def achieved_factor(self) -> float:
        """Simulated / wall seconds since the last call (or since construction); restarts the
        measuring window."""
        now = self.clock()
        start, sim = self._window
        self._window = (now, 0.0)
        wall = now - start
        return sim / wall if wall > 0 else 0.0

    def stats(self) -> dict:
        return {"frames": self.frames, "late_frames": self.late_frames,
                "dropped_frames": self.dropped_frames, "lag_s": self.lag,
                "frame_work_ms": 1e3 * self.last_work}
