"""sph_bench stress: stability cases. A case passes only when nothing was lost.

"Lost" (measure.RunRecord.lost): a divergence, a NaN, a particle outside the container at any
check, a change in particle count, or a crash. On top of that each case may bound the largest
density error and the energy gain (max over the run of kinetic + potential energy, relative to
the start); cases whose walls do work (resizes) have no energy bound. The density bound is 10 %,
or twice the water-hammer compression v / c0 where liquid is stopped at speed v (impacts, moving
walls, the dam-break front at the far wall; against a moving wall v is the wall's speed plus
the liquid's own fastest speed toward it, Ritter's front speed 2 sqrt(g h)). At the TEST and
QUICK scales each bound is tightened to a regression limit of REGRESSION_FACTOR x the value
measured there (stress_baseline.py, floors DENSITY_FLOOR and ENERGY_FLOOR), so that a defect
that moves a result by 2x fails even where physics allows much more. A run compressed by more
than 100 % has blown up and is stopped there. Groups:

- timestep: the dam break with every time-step limit scaled by a multiple (policy.py), per
  integrator; the result is the largest multiple up to which every run is clean. Up to
  STABLE_MULTIPLE every run is judged like any case; beyond it a run may lose accuracy or be
  stopped as blown up or diverged, and passes if that is reported: no NaN without
  SimulationDiverged, no particle outside, no crash, no particle lost;
- resize: random resizes of a tank, walls at 2 and 5 m/s: shrinks to the minimum, growth,
  extreme aspect ratios (clamped by the core to the smallest allowed size), thousands of steps;
- impact: a block dropped 2 m onto a thin film on the floor, and a block thrown at 10 m/s into
  a wall;
- range: sound-speed factor, viscosities and near pressure at the ends of their allowed ranges;
- soak: a sloshing tank (tilted free surface, free decay) for >= 100 000 steps (full mode);
- guard: a force pass that leaves a NaN mid-step must be caught by SimulationDiverged, named,
  and the last good positions/velocities kept;
- bodies: a paddle driven back and forth at 3 m/s through a tank, a body three times as dense
  as the liquid dropped into it from above (it must come to rest on the floor), and one of a
  fifth of the liquid's density released a quarter of the depth above the floor (it must
  surface); besides nothing lost,
  no liquid particle may be inside a body and no body outside the container at any check. The
  bodies exchange energy with the liquid and the paddle does work: no energy bound.
Scales: FULL and QUICK for the command, TEST for the test suite (seconds per case).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from sph_ros.core import BodySpec, SimConfig, Simulation, TwistProgram, scene_parameters, scenes
from sph_ros.core.config import SOLVERS, field_spec
from sph_ros.core.body_passes import BODY_INSET
from sph_ros.core.rigid_body import CONTACT_GAP

from . import machine, policy, report
from .measure import RunRecord, run, solver_available
from .progress import Progress
from .stress_baseline import MEASURED


@dataclass(frozen=True)
class Scale:
    dx: float
    sweep_duration: float     # dam break per time-step multiple [s]
    resize_duration: float
    impact_duration: float
    range_duration: float
    soak_steps: int
    multiples: tuple = (1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0)   # 8 x 0.25 = 2.0, the CFL maximum
    impact_dx: float | None = None   # the blocks need more particles than the coarsest dx gives
    max_wall_s: float = 3600.0       # per case: a case slower than this fails as "stopped"
    name: str = ""                   # the key of its measured values in stress_baseline


FULL = Scale(dx=0.04, sweep_duration=1.5, resize_duration=6.0, impact_duration=1.2,
             range_duration=0.5, soak_steps=100_000, name="full")
QUICK = Scale(dx=0.05, sweep_duration=1.0, resize_duration=2.0, impact_duration=1.0,
              range_duration=0.25, soak_steps=20_000, max_wall_s=120.0, name="quick")
TEST = Scale(dx=0.1, sweep_duration=0.3, resize_duration=0.6, impact_duration=0.9,
             range_duration=0.15, soak_steps=2_000, multiples=(1.0, 2.0), impact_dx=0.05,
             max_wall_s=60.0, name="test")

DENSITY_BOUND = 0.10   # 10x the ~1 % a weakly compressible liquid is designed for
# A liquid stopped at speed v compresses by about v / c0 (water hammer: the pressure rho0 c0 v
# of the stopping front is c0^2 drho); impacts and moving walls may reach twice that.
IMPACT_FACTOR = 2.0
ENERGY_BOUND = 0.02    # mechanical energy may not grow by more than 2 % of the start
BLOWN_UP = 1.0         # a run compressed by 100 % has failed; it is stopped there
STABLE_MULTIPLE = 2.0  # time-step multiples up to this are judged like any case (both solvers
                       # ran clean to x2 at every scale when measured; WCSPH to x8)
REGRESSION_FACTOR = 2.0
DENSITY_FLOOR = 0.01   # regression limits never below 1 % compression ...
ENERGY_FLOOR = 0.005   # ... or 0.5 % energy gain (noise of a clean run)


@dataclass
class Case:
    name: str
    group: str
    build: Callable[[], Simulation]
    duration: float | None = None
    steps: int | None = None
    chunk: float = 0.02
    events: Callable[[Simulation], None] | None = None
    density_bound: float | None = DENSITY_BOUND
    energy_bound: float | None = ENERGY_BOUND
    impact_speed: float | None = None   # sets the density bound from the water-hammer estimate
    expect_divergence: bool = False
    prepare: Callable[[Simulation], None] | None = None   # applied after build, before the run
    meta: dict = field(default_factory=dict)
    max_wall_s: float | None = None
    beyond_limit: bool = False     # a time-step multiple past STABLE_MULTIPLE (see the docstring)
    regression: tuple | None = None   # (density error, energy gain) measured at this scale
    observe: Callable[[Simulation], dict] | None = None   # recorded after every chunk
    judge: Callable[[Simulation, RunRecord], list[str]] | None = None   # more reasons to fail


# ---- scenes that the core's scene list does not have --------------------------------------------
def block(cfg: SimConfig, x0, y0, width, height, container, velocity=(0.0, 0.0),
          surface: Callable | None = None) -> Simulation:
    """A lattice block of liquid (optionally cut by a free surface y < surface(x)) with a
    uniform initial velocity, in a container of its own."""
    dx = cfg.dx
    xs = x0 + (np.arange(int(round(width / dx))) + 0.5) * dx
    ys = y0 + (np.arange(int(round(height / dx))) + 0.5) * dx
    X, Y = (a.ravel() for a in np.meshgrid(xs, ys))
    keep = Y < surface(X) if surface is not None else np.ones(X.shape, bool)
    pos = np.column_stack([X[keep], Y[keep]])
    return Simulation(cfg, pos, container, np.tile(np.asarray(velocity, float), (len(pos), 1)))


def sloshing_tank(dx: float, solver: str, depth=0.6, width=2.0, height=1.5, tilt=0.2):
    """A tank whose free surface starts tilted by +-tilt at the walls (first sloshing mode)."""
    cfg = SimConfig(dx=dx, solver=solver, reference_height=depth + tilt)
    return block(cfg, 0.0, 0.0, width, depth + tilt, (width, height),
                 surface=lambda x: depth + tilt * (1.0 - 2.0 * x / width))


class RandomResizes:
    """Every `every` simulated seconds a new target from a seeded draw: the minimum, a wide-flat
    or a tall-narrow extreme (the core clamps them to the smallest allowed area or side), growth
    or a random size. Records what was asked and what the core made of it."""

    KINDS = ("minimum", "wide", "tall", "grow", "random")

    def __init__(self, seed: int, every: float):
        self.rng = np.random.default_rng(seed)
        self.every = every
        self.next = 0.0
        self.log: list[tuple] = []

    def target(self, kind: str) -> tuple[float, float]:
        # every draw is made on every call, so the sequence depends on the seed alone
        r = self.rng.uniform
        return {"minimum": (1e-3, 1e-3), "wide": (r(6.0, 10.0), 0.05), "tall": (0.05, r(5.0, 9.0)),
                "grow": (r(4.0, 6.0), r(3.0, 5.0)), "random": (r(0.3, 5.0), r(0.3, 5.0))}[kind]

    def __call__(self, sim: Simulation) -> None:
        if sim.time + 1e-12 < self.next:
            return
        self.next = sim.time + self.every
        kind = self.KINDS[self.rng.integers(len(self.KINDS))]
        res = sim.resize(*self.target(kind))
        self.log.append((round(sim.time, 4), kind, round(res.width, 4), round(res.height, 4),
                         res.clamped is not None))


def corrupt_acceleration(sim: Simulation) -> None:
    """From now on the non-pressure force pass leaves a NaN in one particle's acceleration, as a
    broken force term would, in the middle of the next step of any solver. The guard must stop
    that step, name the quantity, and restore the state from before the call."""
    compute = sim.fluid.non_pressure_acceleration

    def broken(acc, *args, **kwargs):
        compute(acc, *args, **kwargs)
        acc[acc.shape[0] // 2, 0] = np.nan

    sim.fluid.non_pressure_acceleration = broken


# ---- bodies ---------------------------------------------------------------------------------
def body_tank(dx: float, solver: str, specs, depth=0.6, width=3.0, height=2.0,
              programs=None) -> Simulation:
    """A tank at rest with rigid bodies (their area left free of liquid)."""
    cfg = SimConfig(dx=dx, solver=solver, reference_height=depth)
    pos = scenes.liquid_block(cfg, 0.0, 0.0, width, depth, fit_width=True)
    pos = scenes.outside_bodies(pos, specs, scenes.BODY_CLEARANCE * dx)
    sim = Simulation(cfg, pos, (width, height), bodies=specs)
    for name, program in (programs or {}).items():
        sim.set_body_program(name, program)
    return sim


def body_health(sim: Simulation) -> dict:
    """The closest any liquid particle came to a body's surface (negative: inside), as a
    multiple of the clamp distance, and how far any body reaches outside the container."""
    W, H = sim.container
    closest, outside = math.inf, 0.0
    for name in sim.bodies:
        body = sim.fluid.bodies.items[sim.fluid.bodies.index[name]]
        d = body.shape.signed_distance(body.to_body(sim.particles.pos))
        closest = min(closest, float(d.min()) / (BODY_INSET * sim.config.dx))
        x0, y0, x1, y1 = body.extent()
        outside = max(outside, -x0, -y0, x1 - W, y1 - H)
    return {"closest": closest, "body_outside": outside}


def _judge_bodies(final=None):
    """Reasons to fail from the samples of body_health, and `final(sim)` at the end."""
    def judge(sim, rec) -> list[str]:
        why = []
        worst = min((s["closest"] for s in rec.samples), default=math.inf)
        if worst < 1.0 - 1e-9:
            why.append(f"a liquid particle at {worst:.3g} x the clamp distance from a body")
        out = max((s["body_outside"] for s in rec.samples), default=0.0)
        if out > 1e-9:
            why.append(f"a body {out:.3g} m outside the container")
        if final is not None:
            why += final(sim)
        return why
    return judge


def _rests_on_floor(name, height):
    def final(sim) -> list[str]:
        st = sim.body_state(name)
        gap = CONTACT_GAP * sim.config.dx
        bottom = st.position[1] - 0.5 * height
        if abs(bottom - gap) > 0.25 * sim.config.dx or math.hypot(*st.velocity) > 0.05:
            return [f"{name} did not come to rest on the floor: bottom {bottom:.4g} m, speed "
                    f"{math.hypot(*st.velocity):.3g} m/s"]
        return []
    return final


def _surfaced(name, depth, height):
    def final(sim) -> list[str]:
        y = sim.body_state(name).position[1]
        if y < depth - height:
            return [f"{name} did not reach the surface: centre at {y:.4g} m"]
        return []
    return final


def body_cases(dx: float, solver: str, scale: Scale) -> list[Case]:
    depth, g = 0.6, SimConfig().gravity
    speed, stroke = 3.0, 1.5
    paddle = BodySpec(name="paddle", kind="driven", size=(0.12, 0.7),
                      position=(0.75, 0.06 + 0.35), max_speed=speed, max_acceleration=50.0)
    sweep = TwistProgram(((0.0, (speed, 0.0), 0.0), (stroke / speed, (-speed, 0.0), 0.0)),
                         period=2.0 * stroke / speed)
    drop = 0.6                  # the heavy body's fall to the surface [m]
    heavy = BodySpec(name="heavy", shape="circle", kind="free", size=(0.15,), density=3000.0,
                     position=(1.5, depth + drop + 0.15))
    light = BodySpec(name="light", kind="free", size=(0.3, 0.2), density=200.0,
                     position=(1.5, 0.25 * depth + 0.1))
    short = scale.impact_duration
    common = dict(group="bodies", energy_bound=None, observe=body_health)
    return [
        Case(f"bodies: paddle driven back and forth at {speed:g} m/s", build=lambda: body_tank(
            dx, solver, [paddle], depth, programs={"paddle": sweep}),
            duration=max(short, 2.0 * stroke / speed), impact_speed=2.0 * speed,
            judge=_judge_bodies(), **common),
        Case(f"bodies: a body of 3 rho0 dropped {drop:g} m into the tank",
             build=lambda: body_tank(dx, solver, [heavy], depth), duration=max(short, 1.5),
             impact_speed=math.sqrt(2.0 * g * drop),
             judge=_judge_bodies(_rests_on_floor("heavy", 0.3)), **common),
        Case("bodies: a body of 0.2 rho0 released under the surface",
             build=lambda: body_tank(dx, solver, [light], depth), duration=max(short, 1.2),
             impact_speed=math.sqrt(2.0 * g * depth),
             judge=_judge_bodies(_surfaced("light", depth, 0.2)), **common),
    ]


# ---- the cases ----------------------------------------------------------------------------
def cases(scale: Scale, solver: str) -> list[Case]:
    dx = scale.dx
    idx = scale.impact_dx or dx
    d = SimConfig()

    def dam(**cfg):
        return lambda: Simulation.from_scene("dam_break", dx=dx, solver=solver, **cfg)

    # The dam-break front hits the far wall at about Ritter's dry-bed front speed 2 sqrt(g H).
    front = 2.0 * math.sqrt(d.gravity * scene_parameters("dam_break")["column_height"])
    out = []
    for p in policy.sweep(scale.multiples):
        out.append(Case(f"timestep: {p.name}", "timestep", dam(**p.config()),
                        duration=scale.sweep_duration, impact_speed=front,
                        beyond_limit=p.multiple > STABLE_MULTIPLE,
                        meta={"integrator": p.integrator, "multiple": p.multiple}))
    # A wall moving in meets liquid moving toward it: the impact speed is the wall's plus the
    # liquid's, which a tank whose walls moved out reaches as a dam-break front (measured: the
    # 5 m/s corner case read 35.9 % where the wall met liquid at 3.8 m/s, 2 x 8.8 / c0 = 40 %).
    tank_front = 2.0 * math.sqrt(d.gravity * 1.0)
    for speed in (d.wall_speed, 5.0):
        resizes = RandomResizes(seed=4, every=0.2)
        out.append(Case(f"resize: random, walls at {speed:g} m/s", "resize",
                        lambda speed=speed: Simulation.from_scene(
                            "tank", dx=dx, solver=solver, wall_speed=speed, depth=1.0, width=2.0,
                            height=1.5),
                        duration=scale.resize_duration, chunk=0.01, events=resizes,
                        energy_bound=None, impact_speed=speed + tank_front,
                        meta={"resizes": resizes.log}))
    out.append(Case("impact: 0.6 m block dropped 2 m onto the floor", "impact",
                    lambda: Simulation.from_scene("drop", dx=idx, solver=solver,
                                                  pool_depth=max(2 * idx, 0.1), block_width=0.6,
                                                  block_height=0.6, drop_height=2.0),
                    duration=scale.impact_duration, impact_speed=math.sqrt(2 * d.gravity * 2.0)))
    v = 10.0   # c0 from the impact speed: reference height v^2 / 2g
    out.append(Case("impact: 0.5 m block thrown at 10 m/s into a wall", "impact",
                    lambda: block(SimConfig(dx=idx, solver=solver,
                                            reference_height=v * v / (2 * d.gravity)),
                                  0.3, 0.3, 0.5, 0.5, (2.5, 2.0), velocity=(v, 0.0)),
                    duration=min(scale.impact_duration, 0.6), impact_speed=v))
    ends = [("sound_speed_factor", "lo"), ("sound_speed_factor", "hi"), ("viscosity", "hi"),
            ("artificial_viscosity", "lo"), ("artificial_viscosity", "hi"),
            ("near_pressure", "hi")]
    for name, end in ends:
        lo, hi = field_spec(name).metadata["range"]
        value = lo if end == "lo" else hi
        # The softest liquid (c0 = the flow speed) compresses by design, by ~50 % under its own
        # weight, and the elastic energy it releases is not in the mechanical energy: both are
        # reported, not judged; nothing may still be lost.
        soft = name == "sound_speed_factor" and end == "lo"
        out.append(Case(f"range: {name} = {value:g} ({'min' if end == 'lo' else 'max'})",
                        "range", dam(**{name: value}), duration=scale.range_duration,
                        impact_speed=front,
                        density_bound=None if soft else DENSITY_BOUND,
                        energy_bound=None if soft else ENERGY_BOUND))
    out.append(Case(f"soak: sloshing tank, {scale.soak_steps} steps", "soak",
                    lambda: sloshing_tank(dx, solver), steps=scale.soak_steps, chunk=0.05))
    out.append(Case("guard: NaN acceleration is caught", "guard", dam(), duration=0.05,
                    expect_divergence=True, prepare=corrupt_acceleration))
    out += body_cases(idx, solver, scale)
    measured = MEASURED.get(scale.name, {}).get(solver, {})
    for case in out:
        case.max_wall_s = scale.max_wall_s
        case.regression = measured.get(case.name)
    return out


# ---- running and judging ------------------------------------------------------------------
@dataclass
class Outcome:
    case: Case
    record: RunRecord
    why: list[str]                 # reasons it failed; empty = passed
    density_bound: float | None
    energy_bound: float | None
    sim: Simulation                # the state after the run, for tests to look at

    @property
    def passed(self) -> bool:
        return not self.why


def run_case(case: Case, progress: bool = True) -> Outcome:
    sim = case.build()
    before = (sim.positions, sim.velocities)
    if case.prepare is not None:
        case.prepare(sim)
    rec = run(sim, case.name, duration=case.duration, steps=case.steps, chunk=case.chunk,
              events=case.events, progress=Progress(case.name, enabled=progress),
              max_wall_s=case.max_wall_s, max_density_error=BLOWN_UP, observe=case.observe)
    if case.expect_divergence:
        return Outcome(case, rec, _judge_guard(rec, sim, before), None, None, sim)
    if case.beyond_limit:
        return Outcome(case, rec, _judge_beyond_limit(rec), None, None, sim)
    why = list(rec.lost)
    if case.judge is not None and not rec.lost:
        why += case.judge(sim, rec)
    bound = density_bound(case, sim)
    ebound = energy_bound(case)
    walls = rec.density_error_max_container or (math.nan, math.nan)
    if bound is not None and rec.density_error_max > bound:
        why.append(f"max density error {rec.density_error_max:.1%} > {bound:.0%} at "
                   f"t = {rec.density_error_max_time:.3f} s, walls {walls[0]:g} x {walls[1]:g} m"
                   f" (max speed {rec.speed_max:.1f} m/s, c0 = {sim.config.c0:.0f} m/s)")
    if ebound is not None and rec.energy_gain > ebound:
        why.append(f"energy gain {rec.energy_gain:+.2%} > {ebound:.2%}")
    return Outcome(case, rec, why, bound, ebound, sim)


def density_bound(case: Case, sim: Simulation) -> float | None:
    """The physical bound (DENSITY_BOUND or the water hammer), tightened to the regression
    limit where this scale has a measured value."""
    if case.density_bound is None:
        return None
    bound = case.density_bound
    if case.impact_speed is not None:
        bound = max(bound, IMPACT_FACTOR * case.impact_speed / sim.config.c0)
    if case.regression is not None:
        bound = min(bound, max(REGRESSION_FACTOR * case.regression[0], DENSITY_FLOOR))
    return bound


def energy_bound(case: Case) -> float | None:
    if case.energy_bound is None:
        return None
    if case.regression is None:
        return case.energy_bound
    return min(case.energy_bound, max(REGRESSION_FACTOR * case.regression[1], ENERGY_FLOOR))


def _judge_beyond_limit(rec: RunRecord) -> list[str]:
    """Past the stable time step a run may be inaccurate or stop as blown up; what it may not
    do is fail silently."""
    why = []
    if rec.error:
        why.append(f"error: {rec.error}")
    if rec.silent_nan:
        why.append("NaN without SimulationDiverged")
    if rec.outside_max:
        why.append(f"{rec.outside_max} particles outside the container")
    if rec.n_end != rec.n_start:
        why.append(f"particle count {rec.n_start} -> {rec.n_end}")
    return why


def _judge_guard(rec: RunRecord, sim: Simulation, before) -> list[str]:
    if rec.silent_nan:
        return ["NaN spread without SimulationDiverged"]
    if rec.diverged is None:
        return [rec.error or "no SimulationDiverged raised"]
    why = []
    if not (np.array_equal(sim.positions, before[0]) and np.array_equal(sim.velocities, before[1])):
        why.append("positions/velocities not restored to the last good state")
    return why


def timestep_limits(rows: list[dict]) -> list[dict]:
    """Per solver and integrator: the largest multiple up to which every sweep run passed."""
    out = []
    sweeps = sorted({(r["solver"], r["integrator"]) for r in rows if r["group"] == "timestep"})
    for solver, integ in sweeps:
        sweep = sorted((r for r in rows if r["group"] == "timestep" and r["solver"] == solver
                        and r["integrator"] == integ), key=lambda r: r["multiple"])
        clean = 0.0
        for r in sweep:
            if not r["passed"]:
                break
            clean = r["multiple"]
        first_fail = next((r for r in sweep if not r["passed"]), None)
        out.append({"solver": solver, "integrator": integ, "largest_clean_multiple": clean,
                    "tried_up_to": sweep[-1]["multiple"],
                    "first_failure": f"x{first_fail['multiple']:g}: {first_fail['why']}"
                    if first_fail else "none"})
    return out


COLUMNS = [("solver", "solver", ""), ("case", "case", ""), ("particles", "particles", "d"),
           ("steps", "steps", "d"), ("sim s", "sim_time", ".3g"), ("wall s", "wall_s", ".1f"),
           ("NaN", "nan_count", "d"), ("outside", "outside_max", "d"),
           ("max density error", "density_error_max", ".2%"),
           ("density bound", "density_bound", ".1%"), ("max speed [m/s]", "speed_max", ".1f"),
           ("energy drift", "energy_drift", "+.2%"), ("energy gain", "energy_gain", "+.2%"),
           ("energy bound", "energy_bound", ".2%"),
           ("wall clamps", "wall_corrections", "d"), ("result", "result", ""),
           ("why / details", "why", "")]


def row(o: Outcome, solver: str) -> dict:
    rec = o.record
    details = o.why or ([rec.diverged["message"]] if rec.diverged else [])
    return {"solver": solver, "case": o.case.name, "group": o.case.group, **o.case.meta,
            "particles": rec.n_start, "steps": rec.steps, "sim_time": rec.sim_time,
            "wall_s": rec.wall_s, "nan_count": rec.nan_count, "outside_max": rec.outside_max,
            "density_error_max": rec.density_error_max, "density_bound": o.density_bound,
            "speed_max": rec.speed_max, "energy_drift": rec.energy_drift,
            "energy_gain": rec.energy_gain, "energy_bound": o.energy_bound,
            "wall_corrections": rec.wall_corrections, "passed": o.passed,
            "result": "PASS" if o.passed else "FAIL", "why": "; ".join(details),
            "record": rec.as_dict()}


def main(quick: bool, out: Path, only: list[str] | None = None) -> int:
    scale = QUICK if quick else FULL
    info = machine.describe()
    rows, skipped = [], []
    for solver in SOLVERS:
        reason = solver_available(solver)
        if reason:
            skipped.append({"solver": solver, "reason": reason})
            continue
        for case in cases(scale, solver):
            if only and not any(case.name.startswith(p) for p in only):
                continue
            rows.append(row(run_case(case), solver))
            r = rows[-1]
            Progress(case.name).done(f"{r['result']} ({r['steps']} steps, {r['wall_s']:.1f} s)"
                                     + (f": {r['why']}" if not r["passed"] else ""))
    info["load_average_end"] = machine.load_average()
    limits = timestep_limits(rows) if any(r["group"] == "timestep" for r in rows) else []
    failed = [r for r in rows if not r["passed"]]
    md = [f"## Stress ({'quick' if quick else 'full'}, dx = {scale.dx:g} m)", "",
          f"Machine: {machine.summary(info)}", "",
          f"Pass = nothing lost (no divergence, NaN, particle outside, particle count change); "
          f"plus, where set, max density error <= its bound ({DENSITY_BOUND:.0%}, or "
          f"{IMPACT_FACTOR:g} v/c0 where liquid is stopped at speed v) and energy gain <= "
          f"{ENERGY_BOUND:.0%}, each tightened to {REGRESSION_FACTOR:g}x the value measured at "
          f"this scale where one is recorded (stress_baseline.py). Time-step multiples above "
          f"{STABLE_MULTIPLE:g} pass when any failure is reported (no silent NaN, nobody "
          f"outside, no crash). Checks after every chunk of 0.01-0.05 s simulated; a run "
          f"compressed by more than {BLOWN_UP:.0%} is stopped.", "",
          report.table(rows, COLUMNS), ""]
    if limits:
        md += ["### Time-step limit (multiples of the default CFL, force and viscous numbers and "
               "dt_max)", "",
               report.table(limits, [("solver", "solver", ""), ("integrator", "integrator", ""),
                                     ("largest clean multiple", "largest_clean_multiple", "g"),
                                     ("tried up to", "tried_up_to", "g"),
                                     ("first failure", "first_failure", "")]), ""]
    md.append(f"{len(rows) - len(failed)} of {len(rows)} cases passed.")
    for s in skipped:
        md.append(f"Skipped solver `{s['solver']}`: {s['reason']}")
    text = "\n".join(md)
    report.write(out, "stress", text, {"machine": info, "scale": scale.__dict__, "cases": rows,
                                       "timestep_limits": limits, "skipped": skipped})
    print(text)
    return 1 if failed else 0
