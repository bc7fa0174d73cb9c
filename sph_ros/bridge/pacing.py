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
        self._simulated = 0.0        # simulated seconds of all frames so far
        # _mark: (start time, simulated before it) of the latest frame; _window: the same at
        # the start of the measuring window (both set by configure)

    def configure(self, frame_rate: float, real_time_factor: float) -> None:
        """A new rate or factor; the measuring window restarts with it."""
        self.period = 1.0 / float(frame_rate)
        self.real_time_factor = float(real_time_factor)
        self.restart_window()

    def restart_window(self) -> None:
        """Measure from the next frame's start on: after a pause (whose frames simulate
        nothing), a resume or a new factor, what came before says nothing of what follows."""
        self._mark = None
        self._window = None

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
        self._mark = (now, self._simulated)
        if self._window is None:
            self._window = self._mark

    def frame_done(self, simulated: float) -> None:
        self.last_work = self.clock() - self._started
        self.frames += 1
        if self.last_work > self.period:
            self.late_frames += 1
        self._simulated += simulated

    def achieved_factor(self) -> float | None:
        """Simulated / wall seconds from the frame that began the window (the first frame
        since it restarted, or the latest one at the previous call) to the latest frame's
        start; restarts the window. Measured between frame starts, which keep the timer's
        schedule, so a window that holds whole on-time frames gives exactly the requested
        factor wherever the call falls between frames. None when the window holds no whole
        frame yet (no frame started since, as at frame rates below the calls' rate): nothing
        was measured, and the window stays open."""
        if self._mark is None or self._window is None or self._mark[0] <= self._window[0]:
            return None
        (t0, s0), (t1, s1) = self._window, self._mark
        self._window = self._mark
        return (s1 - s0) / (t1 - t0)

    def stats(self) -> dict:
        return {"frames": self.frames, "late_frames": self.late_frames,
                "dropped_frames": self.dropped_frames, "lag_s": self.lag,
                "frame_work_ms": 1e3 * self.last_work}


class RealTimeWatch:
    """Whether the node keeps up, from the achieved factor of each diagnostics window.

    It falls behind when a window achieves less than BEHIND x the requested factor and has
    caught up again once CAUGHT_UP_WINDOWS windows in a row reach CAUGHT_UP x; the gap between
    the thresholds and the run of good windows keep a factor that hovers near the limit (a
    machine shared with other work) from being reported again on every window. `update`
    returns "behind" or "recovered" on a change, else None, so each is said once.
    """
    BEHIND = 0.9
    CAUGHT_UP = 0.97
    CAUGHT_UP_WINDOWS = 3

    def __init__(self, clock=time.monotonic):
        self.clock = clock
        self.behind = False
        self.behind_s = 0.0        # wall seconds spent behind, all spells together
        self.last_spell = 0.0      # length of the latest spell behind [s]
        self._since = None         # when the current spell began
        self._last = None          # when update last ran
        self._good = 0             # windows in a row at CAUGHT_UP while behind

    def update(self, achieved: float, requested: float, running: bool = True) -> str | None:
        now = self.clock()
        if self.behind and self._last is not None:
            self.behind_s += now - self._last
        self._last = now
        if not running:            # paused or not started: neither behind nor caught up
            return None
        if not self.behind:
            if achieved < self.BEHIND * requested:
                self.behind, self._since, self._good = True, now, 0
                return "behind"
            return None
        self._good = self._good + 1 if achieved >= self.CAUGHT_UP * requested else 0
        if self._good >= self.CAUGHT_UP_WINDOWS:
            self.behind = False
            self.last_spell = now - self._since
            return "recovered"
        return None
