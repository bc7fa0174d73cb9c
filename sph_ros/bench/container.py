"""sph_bench container: a liquid in a moving container against analytic answers.

Each case returns what it measured as a ratio to the analytic answer (1 = exact) with its run
cost; test/test_container_physics.py asserts the quick plan's cases within their tolerances.

- rest: tank at rest, mean wall force over 1 s against the weight M g;
- tilt: tank tilted by 0.1 rad, its liquid level in the world: the surface slope in the world
  (as a fraction of tan theta, 0 = level) and the torque about the pivot against
  M (r_bar - c) x b, averaged over two first-mode periods;
- acceleration: 1 m/s^2 raised smoothly over 1.5 s: surface slope against a/g and horizontal
  wall force against M a, averaged over two periods. The slope is read from the liquid's
  volume moment (volume_slope); the line fitted to the top particles (surface_slope) is
  reported as surface_fit_ratio: the surface rises by 2 particle rows across the tank, and the
  top row of a liquid at rest is a staircase of whole rows, so that fit reads 0.93-1.09 a/g at
  dx 0.025-0.05 m where the volume moment reads 0.992-1.002;
- sloshing: a 0.1 m/s push in 0.05 s; the period of the damped sinusoid fitted to the wall
  force over three periods against omega^2 = g k tanh(k h), k = pi / L;
- spin: gravity off, a ring of liquid outside r0 = 0.3 m in a 1 m box turning at 3 rad/s about
  its centre: the slope of p against r^2 (off the free surface) against rho0 omega^2 / 2, and
  the largest speed in the container frame against omega r_max.
"""
from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from sph_ros.core import SimConfig, Simulation
from sph_ros.core.scenes import liquid_block

from . import machine, report
from .progress import Progress


def surface_slope(xy, dx, x0, x1):
    """Slope of the line fitted to the highest particle of each dx-wide column in [x0, x1]
    (two columns at each end left out: the wall's meniscus)."""
    cols = np.floor((xy[:, 0] - x0) / dx).astype(int)
    xs, ys = [], []
    for c in range(2, int(round((x1 - x0) / dx)) - 2):
        m = cols == c
        if m.any():
            k = np.argmax(xy[m, 1])
            xs.append(xy[m][k, 0])
            ys.append(xy[m][k, 1])
    return float(np.polyfit(xs, ys, 1)[0])


def volume_slope(xy, volume, x0, x1):
    """Slope s of a plane surface over [x0, x1] from the liquid's volume moment: a depth
    D + s (x - xm) holds the moment s L^3 / 12 about the middle xm, summed over the particles'
    volumes. Unlike a fit to the top particles it is not quantised by the rows."""
    L = x1 - x0
    return float(12.0 * np.sum(volume * (xy[:, 0] - 0.5 * (x0 + x1))) / L ** 3)


def first_mode_period(L, h, g):
    k = math.pi / L
    return 2.0 * math.pi / math.sqrt(g * k * math.tanh(k * h))


def fit_period(t, f, T0):
    """Period of the damped sinusoid (A + B t) cos(w t) + (C + D t) sin(w t) + E that fits f(t)
    best, searched over 0.7-1.3 T0 (least squares in A..E for each w)."""
    best = None
    for w in np.linspace(0.7, 1.3, 1201) * 2.0 * math.pi / T0:
        A = np.column_stack([np.cos(w * t), np.sin(w * t), t * np.cos(w * t), t * np.sin(w * t),
                             np.ones_like(t)])
        c, *_ = np.linalg.lstsq(A, f, rcond=None)
        r = float(np.sum((A @ c - f) ** 2))
        if best is None or r < best[0]:
            best = (r, w)
    return 2.0 * math.pi / best[1]


class _Cost:
    """Wall time and sub-steps of one case's simulation."""

    def __init__(self, sim):
        self.sim, self.t0, self.s0 = sim, time.perf_counter(), sim.steps

    def result(self, **measured) -> dict:
        wall = time.perf_counter() - self.t0
        steps = self.sim.steps - self.s0
        return {"n": self.sim.n, "solver": self.sim.config.solver, "dx": self.sim.dx,
                "steps": steps, "wall_s": wall, "ms_per_step": 1e3 * wall / max(steps, 1),
                **measured}


def rest(solver="wcsph", dx=0.04) -> dict:
    sim = Simulation.from_scene("tank", dx=dx, depth=0.5, width=1.0, height=0.8, solver=solver)
    cost = _Cost(sim)
    sim.advance(0.3)
    sim.advance(1.0)           # the wrench is the mean over this call
    d = sim.diagnostics()
    mg = sim.n * sim.config.mass * sim.config.gravity
    return cost.result(force_ratio=-d["wall_force_y"] / mg, side_force=d["wall_force_x"] / mg,
                       torque=d["wall_torque"] / mg)


def tilted_tank(theta, dx=0.025, L=1.0, h=0.4, solver="wcsph"):
    """A tank tilted by theta (counter-clockwise), its liquid level in the world: in the
    container frame the surface is y = h - tan(theta) (x - L/2), each column hydrostatic under
    the normal component g cos(theta) of gravity."""
    cfg = SimConfig(dx=dx, solver=solver, reference_height=h)
    lay = cfg.replace(gravity=cfg.gravity * math.cos(theta))
    cols = [liquid_block(lay, c * dx, 0.0, dx, h - math.tan(theta) * ((c + 0.5) * dx - 0.5 * L))
            for c in range(int(round(L / dx)))]
    sim = Simulation(cfg, np.vstack(cols), (L, 1.0))
    sim.set_container_state(angle=theta)
    return sim


def tilt(dx=0.025, theta=0.1, solver="wcsph") -> dict:
    sim = tilted_tank(theta, dx=dx, solver=solver)
    cost = _Cost(sim)
    cfg, g = sim.config, sim.config.gravity
    M = sim.n * cfg.mass
    sim.advance(1.5)
    T = 2.0 * first_mode_period(1.0, 0.4, g)
    slopes, centre, torque = [], [], []
    for _ in range(20):
        sim.advance(T / 20)
        world = sim.to_world(sim.positions)
        slopes.append(surface_slope(world, dx, world[:, 0].min(), world[:, 0].max()))
        centre.append(sim.positions.mean(axis=0))
        torque.append(sim.diagnostics()["wall_torque"])
    r = np.mean(centre, axis=0) - np.array(sim.frame.pivot)
    bx, by = -g * math.sin(theta), -g * math.cos(theta)
    return cost.result(world_slope=float(np.mean(slopes)) / math.tan(theta),
                       torque_ratio=float(np.mean(torque)) / (M * (r[0] * by - r[1] * bx)),
                       centre_offset=float(r[0]))


def acceleration(solver="wcsph", dx=0.04, a=1.0, L=1.0, h=0.4) -> dict:
    sim = Simulation.from_scene("tank", dx=dx, depth=h, width=L, height=0.8, solver=solver)
    cost = _Cost(sim)
    cfg = sim.config
    M = sim.n * cfg.mass
    # raise the acceleration smoothly over 1.5 s (the first mode's period is 1.23 s), so that
    # the liquid is left with little sloshing
    steps = 30
    for k in range(1, steps + 1):
        sim.set_container_motion(velocity=(cfg.max_container_speed, 0.0),
                                 acceleration=a * math.sin(0.5 * math.pi * k / steps) ** 2)
        sim.advance(1.5 / steps)
    # then let the residual sloshing decay: a window's mean slope depends on its phase
    sim.advance(2.0)
    T = 2.0 * first_mode_period(L, h, cfg.gravity)
    slopes, fits, force = [], [], []
    for _ in range(20):
        sim.advance(T / 20)
        # a particle's volume is m / rho_i, but not above m / rho0: near the surface the
        # density sum reads low because the surface cuts the kernel, not because the liquid
        # expands (DFSPH's surface row reads 850-870 kg/m^3; with it the slope reads 6 % high)
        volume = cfg.mass / np.maximum(sim.densities, cfg.rest_density)
        slopes.append(volume_slope(sim.positions, volume, 0.0, L))
        fits.append(surface_slope(sim.positions, dx, 0.0, L))
        force.append(sim.diagnostics()["wall_force_x"])
    # the liquid pushes the container backwards (-x) with M a
    return cost.result(slope_ratio=-float(np.mean(slopes)) / (a / cfg.gravity),
                       surface_fit_ratio=-float(np.mean(fits)) / (a / cfg.gravity),
                       force_ratio=-float(np.mean(force)) / (M * a),
                       container_acceleration=sim.container_state.acceleration[0])


def sloshing(h=0.5, dx=0.04, L=1.0, solver="wcsph") -> dict:
    sim = Simulation.from_scene("tank", dx=dx, depth=h, width=L, height=h + 0.4, solver=solver)
    cost = _Cost(sim)
    sim.advance(0.2)
    T0 = first_mode_period(L, h, sim.config.gravity)
    sim.set_container_motion(velocity=(0.1, 0.0), acceleration=2.0)
    sim.advance(0.05)
    t, f = [], []
    for _ in range(150):                  # three periods, 50 samples each
        sim.advance(T0 / 50)
        t.append(sim.time)
        f.append(sim.diagnostics()["wall_force_x"])
    return cost.result(period_ratio=fit_period(np.array(t), np.array(f), T0) / T0,
                       force_std=float(np.std(f)) / (sim.n * sim.config.mass * 2.0),
                       aspect=h / L)


def spin(dx=0.04, w=3.0, r0=0.3, solver="wcsph") -> dict:
    # DFSPH comes to rest with its default flow horizon (BK's per-step test keeps 2-6 % of
    # omega r_max)
    cfg = SimConfig(dx=dx, gravity=0.0, sound_speed=25.0, artificial_viscosity=0.5,
                    solver=solver)
    pos = liquid_block(cfg, 0.0, 0.0, 1.0, 1.0, precompress=False)
    pos = pos[np.hypot(pos[:, 0] - 0.5, pos[:, 1] - 0.5) > r0]
    sim = Simulation(cfg, pos, (1.0, 1.0))
    cost = _Cost(sim)
    sim.set_container_state(pivot=(0.5, 0.5), angular_velocity=w)
    sim.advance(1.5)
    p, r = [], []
    for _ in range(10):
        sim.advance(0.05)
        p.append(sim.pressures)
        r.append(np.hypot(*(sim.positions - 0.5).T))
    speed = sim.diagnostics()["max_speed"] / (w * math.sqrt(0.5))
    p, r = np.concatenate(p), np.concatenate(r)
    inside = r > r0 + 3.0 * cfg.h          # off the free surface's kernel deficiency
    slope = np.polyfit(r[inside] ** 2, p[inside], 1)[0]
    return cost.result(slope_ratio=float(slope) / (0.5 * cfg.rest_density * w * w),
                       speed_ratio=float(speed))


# (case, label, measured key, tolerance on |measured - 1| (or |measured| for *_slope: level), kwargs)
QUICK = (
    (rest, "rest: wall force / M g", "force_ratio", 0.005, {"solver": "wcsph"}),
    (rest, "rest: wall force / M g", "force_ratio", 0.005, {"solver": "dfsph"}),
    (tilt, "tilt 0.1 rad: world slope / tan", "world_slope", 0.02, {}),
    (tilt, "tilt 0.1 rad: torque / M (r - c) x b", "torque_ratio", 0.005, {}),
    (acceleration, "1 m/s^2: slope / (a/g)", "slope_ratio", 0.02, {"solver": "wcsph"}),
    (acceleration, "1 m/s^2: force / (M a)", "force_ratio", 0.01, {"solver": "wcsph"}),
    (acceleration, "1 m/s^2: slope / (a/g)", "slope_ratio", 0.02, {"solver": "dfsph"}),
    (acceleration, "1 m/s^2: force / (M a)", "force_ratio", 0.01, {"solver": "dfsph"}),
    (sloshing, "sloshing h/L 0.5: period / linear", "period_ratio", 0.03, {"h": 0.5}),
    (sloshing, "sloshing h/L 0.25: period / linear", "period_ratio", 0.03,
     {"h": 0.25, "dx": 0.025}),
    (spin, "spin: dp/d(r^2) / (rho w^2 / 2)", "slope_ratio", 0.03, {}),
)
FINER = (
    (sloshing, "sloshing h/L 0.5: period / linear", "period_ratio", 0.03,
     {"h": 0.5, "dx": 0.02}),
    (sloshing, "sloshing h/L 0.25: period / linear", "period_ratio", 0.03,
     {"h": 0.25, "dx": 0.0125}),
    (sloshing, "sloshing h/L 1 (L 0.5 m): period / linear", "period_ratio", 0.03,
     {"h": 0.5, "L": 0.5, "dx": 0.025}),
    (acceleration, "1 m/s^2: slope / (a/g)", "slope_ratio", 0.02, {"dx": 0.02}),
    (spin, "spin: dp/d(r^2) / (rho w^2 / 2)", "slope_ratio", 0.03, {"dx": 0.025}),
    (tilt, "tilt 0.1 rad: world slope / tan", "world_slope", 0.02, {"solver": "dfsph"}),
    (tilt, "tilt 0.1 rad: torque / M (r - c) x b", "torque_ratio", 0.005, {"solver": "dfsph"}),
    (sloshing, "sloshing h/L 0.5: period / linear", "period_ratio", 0.03,
     {"h": 0.5, "solver": "dfsph"}),
    (spin, "spin: dp/d(r^2) / (rho w^2 / 2)", "slope_ratio", 0.03, {"solver": "dfsph"}),
    (spin, "spin: speed in the frame / (omega r)", "speed_ratio", 0.01, {"solver": "dfsph"}),
    (spin, "spin: dp/d(r^2) / (rho w^2 / 2)", "slope_ratio", 0.03,
     {"solver": "dfsph", "dx": 0.025}),
    (spin, "spin: speed in the frame / (omega r)", "speed_ratio", 0.01,
     {"solver": "dfsph", "dx": 0.025}),
)


def error_of(key: str, value: float) -> float:
    """|value| for what should vanish (the world slope, the speed in the frame), else
    |value - 1|."""
    return abs(value) if key in ("world_slope", "speed_ratio") else abs(value - 1.0)


def main(quick: bool, out: Path) -> int:
    plan = QUICK if quick else QUICK + FINER
    info = machine.describe()
    progress = Progress("container")
    rows, cache = [], {}
    for k, (case, label, key, tol, kwargs) in enumerate(plan):
        ident = (case.__name__, tuple(sorted(kwargs.items())))
        if ident not in cache:            # one run serves every quantity it measured
            cache[ident] = case(**kwargs)
        res = cache[ident]
        err = error_of(key, res[key])
        rows.append({"case": label, **{c: res[c] for c in ("solver", "dx", "n", "ms_per_step",
                                                           "wall_s")},
                     "measured": res[key], "error_pct": 100.0 * err,
                     "tolerance_pct": 100.0 * tol, "within": "yes" if err <= tol else "NO"})
        progress.update((k + 1) / len(plan), label)
    info["load_average_end"] = machine.load_average()
    columns = [("case", "case", ""), ("solver", "solver", ""), ("dx [m]", "dx", "g"),
               ("N", "n", "d"), ("ms/step", "ms_per_step", ".3f"), ("run [s]", "wall_s", ".1f"),
               ("measured", "measured", ".4f"), ("error %", "error_pct", ".2f"),
               ("tolerance %", "tolerance_pct", ".1f"), ("within", "within", "")]
    text = "\n".join([f"## A liquid in a moving container ({'quick' if quick else 'full'})", "",
                      f"Machine: {machine.summary(info)}", "",
                      report.table(rows, columns)])
    report.write(out, "container", text, {"machine": info, "rows": rows})
    print(text)
    return 0 if all(r["within"] == "yes" for r in rows) else 1
