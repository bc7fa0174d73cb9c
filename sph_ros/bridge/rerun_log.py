"""Logging the simulation to rerun; nothing here computes physics or touches ROS.

Entities (lowercase, hierarchical; styles and layout logged once as static):
    fluid/particles     Points2D, radius dx/2, coloured by speed
    fluid/container     LineStrips2D, the current walls
    plots/...           Scalars: energy, density error, step time, container size, real-time factor

Rerun's 2-D view has y pointing down, so everything under fluid/ is logged in screen
coordinates (x, -y): the liquid appears upright and the floor at the bottom. The plots carry the
true values. Times are on the `sim_time` timeline (simulated seconds, kept increasing across
resets) and never taken from the wall clock.
"""
from __future__ import annotations

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

# viridis at five stops: slow = dark blue, fast = yellow
_STOPS = np.array([[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]],
                  dtype=np.float64)

SERIES = {   # plot entity -> (diagnostics key, legend name)
    "plots/energy/kinetic": ("kinetic_energy", "kinetic energy [J/m]"),
    "plots/density_error/max": ("density_error_max", "max compression"),
    "plots/density_error/mean": ("density_error_mean", "mean compression"),
    "plots/step_ms": ("step_ms", "ms per sub-step"),
    "plots/container/width": ("container_width", "width [m]"),
    "plots/container/height": ("container_height", "height [m]"),
    "plots/real_time_factor": ("real_time_factor", "achieved real-time factor"),
}


def parse_sink(text: str) -> tuple[str, str | None]:
    """'off' | 'save:PATH' | 'spawn' | 'connect:URL' -> (kind, argument); ValueError otherwise."""
    kind, _, arg = text.strip().partition(":")
    if kind in ("off", "spawn") and not arg:
        return kind, None
    if kind == "save" and arg:
        return kind, arg
    if kind == "connect":
        return kind, arg or None   # None: rerun's default local viewer
    raise ValueError(f"rerun = {text!r}: expected off, save:PATH, spawn or connect:URL")


def speed_colors(speed: np.ndarray, scale: float) -> np.ndarray:
    """(N, 3) uint8 colours for speeds, 0 .. scale spread over the colour map (clipped)."""
    t = np.clip(speed / scale, 0.0, 1.0) * (len(_STOPS) - 1)
    knots = np.arange(len(_STOPS))
    return np.column_stack([np.interp(t, knots, _STOPS[:, c]) for c in range(3)]).astype(np.uint8)


def screen(xy: np.ndarray) -> np.ndarray:
    """Simulation (x, y up) -> rerun 2-D view (x, y down)."""
    return np.column_stack([xy[:, 0], -xy[:, 1]])


def _blueprint() -> rrb.Blueprint:
    plots = sorted({e.rsplit("/", 1)[0] if e.count("/") > 1 else e for e in SERIES})
    return rrb.Blueprint(rrb.Horizontal(
        rrb.Spatial2DView(origin="fluid", name="liquid"),
        rrb.Vertical(*(rrb.TimeSeriesView(origin=p, name=p.split("/", 1)[1]) for p in plots)),
        column_shares=[3, 2]))


class RerunLog:
    """One recording; `enabled` is False for the 'off' sink and every call is then a no-op."""

    def __init__(self, sink: str, rate: float, application_id: str = "sph_ros"):
        self.kind, arg = parse_sink(sink)
        self.target = arg
        self.rate = float(rate)
        self.rec = None
        self._offset = 0.0      # simulated time before the last reset
        self._next = 0.0        # next simulated time at which to log
        if self.kind == "off":
            return
        self.rec = rr.RecordingStream(application_id)
        bp = _blueprint()
        if self.kind == "save":
            self.rec.save(arg, default_blueprint=bp)
        elif self.kind == "spawn":
            self.rec.spawn(default_blueprint=bp)
        else:
            self.rec.connect_grpc(arg, default_blueprint=bp)
        for entity, (_, name) in SERIES.items():
            self.rec.log(entity, rr.SeriesLines(names=name), static=True)

    @property
    def enabled(self) -> bool:
        return self.rec is not None

    def restart(self, sim_time: float) -> None:
        """The simulation was rebuilt at simulated time `sim_time`: continue the timeline."""
        self._offset += sim_time
        self._next = self._offset

    def due(self, sim_time: float) -> bool:
        """Whether `rate` asks for a log at this simulated time."""
        return self.rec is not None and self._offset + sim_time + 1e-9 >= self._next

    def log(self, sim, values: dict, force: bool = False) -> bool:
        """Log the state when it is due (or `force`); returns whether it logged."""
        if self.rec is None or not (force or self.due(sim.time)):
            return False
        t = self._offset + sim.time
        self._next = t + 1.0 / self.rate
        rec = self.rec
        rec.set_time("sim_time", duration=t)
        vel = sim.velocities
        speed = np.hypot(vel[:, 0], vel[:, 1])
        cfg = sim.config
        # a fixed scale (the scene's free-fall speed) keeps a colour meaning one speed throughout
        scale = max(np.sqrt(2.0 * cfg.gravity * max(cfg.reference_height, cfg.dx)), 0.1)
        rec.log("fluid/particles", rr.Points2D(screen(sim.positions), radii=0.5 * cfg.dx,
                                               colors=speed_colors(speed, scale)))
        W, H = sim.container
        outline = np.array([[0.0, 0.0], [W, 0.0], [W, H], [0.0, H], [0.0, 0.0]])
        rec.log("fluid/container", rr.LineStrips2D([screen(outline)], colors=[200, 200, 200]))
        for entity, (key, _) in SERIES.items():
            if key in values and np.isfinite(values[key]):
                rec.log(entity, rr.Scalars(float(values[key])))
        return True

    def note(self, text: str, level: str = "INFO") -> None:
        """An event (reset, divergence) on the timeline."""
        if self.rec is not None:
            self.rec.log("events", rr.TextLog(text, level=level))

    def close(self) -> None:
        """Flush and finalise (an .rrd gets its footer, so `rerun rrd verify` passes)."""
        if self.rec is not None:
            rec, self.rec = self.rec, None
            rec.flush(timeout_sec=10.0)
            rec.disconnect()
