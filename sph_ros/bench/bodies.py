"""sph_bench bodies: rigid bodies in the liquid against analytic answers and the liquid's own
momentum balance, for both solvers; test/test_body_physics.py asserts the same physics.

- archimedes: a fixed box (0.4 x 0.2 m) and circle (r = 0.2 m) submerged in a tank at rest
  (2 x 1 m): the liquid's mean force over two periods of the tank's first sloshing mode
  (3.3 s) after 1.5 s of settling, upward against rho0 g V and sideways as a share of it;
- floating: a free box (0.4 x 0.2 m) of 0.5 rho0: its draft below the surface that the
  liquid's rest area and the submerged box fill, averaged over 2 s after 1 s, against
  0.5 x its height; and of 2 rho0: the gap under it after 2.5 s against the wall gap
  (CONTACT_GAP dx) and its speed;
- momentum: a free box (0.5 rho0, thrown at 0.54 m/s and 1 rad/s) in a zero-gravity blob far
  from the walls: the change of liquid + body momentum over 0.4 s as a share of the momentum
  the liquid took from the body, raw and less the added-mass correction's booked defect;
- paddle: a driven plate (0.08 x 0.5 m) at 0.25, 0.5 and 1 m/s through a zero-gravity blob:
  its reported mean force over 0.3 s against the liquid's momentum change;
- added mass: a box of 0.2 rho0 released 0.55 m under a tank's surface (DFSPH), with and
  without the added-mass correction: its largest speed over 0.6 s, or the divergence;
- clamps: the clamp's events per sub-step in the three body scenes (a liquid particle found
  closer to a body than the clamp distance, counted every step it is held there);
- cost: ms per sub-step of the tank at rest with the fixed box against the same tank without
  it, in turn.
"""
from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from sph_ros.core import BodySpec, SimConfig, Simulation, SimulationDiverged, scenes
from sph_ros.core import rigid_body
from sph_ros.core.config import SOLVERS

from . import machine, report
from .progress import Progress

RHO0, G = 1000.0, 9.81


def tank(specs, dx, solver, width=2.0, depth=1.0, height=1.5, **cfg) -> Simulation:
    cfg = SimConfig(dx=dx, solver=solver, reference_height=depth, **cfg)
    pos = scenes.outside_bodies(scenes.liquid_block(cfg, 0, 0, width, depth, fit_width=True),
                                specs, scenes.BODY_CLEARANCE * dx)
    return Simulation(cfg, pos, (width, height), bodies=specs)


def blob(spec, dx, solver) -> Simulation:
    cfg = SimConfig(dx=dx, solver=solver, gravity=0.0, reference_height=1.0, sound_speed=30.0)
    pos = scenes.outside_bodies(scenes.liquid_block(cfg, 0.6, 0.9, 2.0, 1.2, precompress=False),
                                [spec], scenes.BODY_CLEARANCE * dx)
    return Simulation(cfg, pos, (3.5, 3.0), bodies=[spec])


def archimedes(solver, dx, shape):
    spec, area = {"box": (BodySpec(name="b", size=(0.4, 0.2), position=(1.0, 0.5)), 0.08),
                  "circle": (BodySpec(name="b", shape="circle", size=(0.2,),
                                      position=(1.0, 0.5)), math.pi * 0.2 ** 2)}[shape]
    sim = tank([spec], dx, solver)
    sim.advance(1.5)
    k = math.pi / 2.0           # two periods of the tank's first sloshing mode
    sim.advance(2.0 * 2.0 * math.pi / math.sqrt(G * k * math.tanh(k * 1.0)))
    fx, fy, _ = sim.body_wrench("b")
    ref = RHO0 * G * area
    return {"case": f"archimedes: fixed {shape}", "value": fy / ref, "target": 1.0,
            "tolerance": 0.02, "side": abs(fx) / ref, "n": sim.n}


def floating(solver, dx, ratio):
    sim = Simulation.from_scene("floating_box", dx=dx, solver=solver, density_ratio=ratio)
    b = sim.fluid.bodies.items[0]
    w, h = b.spec.size
    if ratio < 1.0:
        sim.advance(1.0)
        drafts = []
        for _ in range(40):
            sim.advance(0.05)
            bottom = b.position[1] - 0.5 * h
            drafts.append((sim.n * dx * dx - 2.0 * bottom) / (2.0 - w))
        return {"case": f"floating: box of {ratio:g} rho0, draft / height", "n": sim.n,
                "value": float(np.mean(drafts)) / h, "target": ratio,
                "tolerance": max(0.02 * ratio, 0.25 * dx / h), "side": float(np.std(drafts)) / h}
    sim.advance(2.5)
    gap = b.position[1] - 0.5 * h
    return {"case": f"sinking: box of {ratio:g} rho0, gap under it / dx", "n": sim.n,
            "value": gap / dx, "target": rigid_body.CONTACT_GAP, "tolerance": 0.025,
            "side": float(np.hypot(*b.velocity))}


def momentum(solver, dx):
    spec = BodySpec(name="b", kind="free", size=(0.3, 0.2), density=500.0, position=(1.6, 1.5),
                    velocity=(0.5, 0.2), angular_velocity=1.0)
    sim = blob(spec, dx, solver)
    b = sim.fluid.bodies.items[0]

    def total():
        return sim.config.mass * sim.particles.vel.sum(axis=0) + b.mass * b.velocity
    p0 = total()
    sim.advance(0.4)
    exchanged = b.mass * float(np.hypot(*(b.velocity - spec.velocity)))
    dp = total() - p0
    defect = sim.fluid.bodies.defect[0, :2]
    return {"case": "momentum: free box in a zero-g blob, |dP| / exchanged", "n": sim.n,
            "value": float(np.abs(dp - defect).max()) / exchanged, "target": 0.0,
            "tolerance": 1e-12 if solver == "wcsph" else sim.config.density_tolerance,
            "side": float(np.abs(dp).max()) / exchanged}


def paddle(solver, dx, speed):
    spec = BodySpec(name="p", kind="driven", size=(0.08, 0.5), position=(1.0, 1.5),
                    max_acceleration=50.0)
    sim = blob(spec, dx, solver)
    sim.advance(0.05)
    sim.set_body_motion("p", (speed, 0.0), 0.0)
    sim.advance(0.1)
    m = sim.config.mass
    p0 = m * sim.particles.vel.sum(axis=0)
    sim.advance(0.3)
    liquid = (m * sim.particles.vel.sum(axis=0) - p0)[0] / 0.3
    force = sim.body_wrench("p")[0]
    return {"case": f"paddle at {speed:g} m/s: reported / -(liquid's dP/dt)", "n": sim.n,
            "value": force / -liquid, "target": 1.0, "tolerance": 0.01, "side": force}


def added_mass(dx, factor):
    saved = rigid_body.ADDED_MASS_FACTOR
    rigid_body.ADDED_MASS_FACTOR = factor
    try:
        spec = BodySpec(name="b", kind="free", size=(0.3, 0.2), density=200.0,
                        position=(1.0, 0.45))
        sim = tank([spec], dx, "dfsph")
    finally:
        rigid_body.ADDED_MASS_FACTOR = saved
    top = 0.0
    try:
        for _ in range(6):
            sim.advance(0.1)
            top = max(top, float(np.hypot(*sim.body_state("b").velocity)))
        outcome = f"largest speed {top:.3g} m/s"
    except SimulationDiverged as e:
        outcome, top = f"diverged at step {e.step}", math.inf
    return {"case": f"added mass: 0.2 rho0 box rising, correction x{factor:g}", "n": sim.n,
            "value": top, "target": None, "tolerance": None, "side": outcome}


def cost(solver, dx, rounds=3):
    """ms per sub-step of a tank at rest with the fixed submerged box and without it, in
    turn (both liquids at rest: the difference is what the body's coupling costs)."""
    box = BodySpec(name="b", size=(0.4, 0.2), position=(1.0, 0.5))
    sims = {"with": tank([box], dx, solver), "without": tank([], dx, solver)}
    for s in sims.values():
        s.advance(0.2)
    ms = {k: [] for k in sims}
    for _ in range(rounds):
        for k, s in sims.items():
            t = time.perf_counter()
            steps = s.advance(0.2)
            ms[k].append((time.perf_counter() - t) / steps * 1e3)
    w, wo = np.median(ms["with"]), np.median(ms["without"])
    return {"case": "cost: ms/step, tank with a fixed box / without", "n": sims["with"].n,
            "value": w / wo, "target": None, "tolerance": None,
            "side": f"{w:.3g} / {wo:.3g} ms"}


def clamps(solver, dx, scene):
    """The clamp's events per sub-step over 1.5 s of a body scene (after 0.5 s): how often a
    liquid particle had come closer to a body than the clamp distance."""
    sim = Simulation.from_scene(scene, dx=dx, solver=solver)
    sim.advance(0.5)
    before = sim.fluid.bodies.corrections
    steps = sim.advance(1.5)
    return {"case": f"clamp events per step: {scene}", "n": sim.n,
            "value": (sim.fluid.bodies.corrections - before) / steps, "target": None,
            "tolerance": None, "side": f"{steps} steps"}


def plan(quick: bool) -> list:
    """(solver, case) pairs of the plan; the full plan adds the floating box at dx = 0.02 m."""
    dx = 0.04
    out = []
    for solver in SOLVERS:
        out += [(solver, lambda s=solver, sh=sh: archimedes(s, dx, sh)) for sh in ("box",
                                                                                 "circle")]
        out += [(solver, lambda s=solver, r=r: floating(s, dx, r)) for r in (0.5, 2.0)]
        if not quick:
            out.append((solver, lambda s=solver: floating(s, 0.02, 0.5)))
        out.append((solver, lambda s=solver: momentum(s, dx)))
        out += [(solver, lambda s=solver, v=v: paddle(s, dx, v)) for v in (0.25, 0.5, 1.0)]
        out += [(solver, lambda s=solver, sc=sc: clamps(s, dx, sc))
                for sc in ("floating_box", "paddle", "dam_break_obstacle")]
        out.append((solver, lambda s=solver: cost(s, dx)))
    out += [("dfsph", lambda f=f: added_mass(dx, f))
            for f in (rigid_body.ADDED_MASS_FACTOR, 0.0)]
    return out


COLUMNS = [("solver", "solver", ""), ("case", "case", ""), ("particles", "n", "d"),
           ("measured", "value", ".5g"), ("target", "target", "g"),
           ("tolerance", "tolerance", ".3g"), ("side / detail", "side", ".3g"),
           ("wall s", "wall_s", ".1f"), ("result", "result", "")]


def main(quick: bool, out: Path) -> int:
    info = machine.describe()
    cases = plan(quick)
    rows = []
    progress = Progress("bodies")
    for k, (solver, case) in enumerate(cases):
        t = time.perf_counter()
        row = case()
        row["solver"], row["wall_s"] = solver, time.perf_counter() - t
        ok = row["tolerance"] is None or abs(row["value"] - row["target"]) <= row["tolerance"]
        row["result"] = "PASS" if ok else "FAIL"
        rows.append(row)
        progress.update((k + 1) / len(cases), row["case"])
    info["load_average_end"] = machine.load_average()
    failed = [r for r in rows if r["result"] == "FAIL"]
    md = [f"## Rigid bodies ({'quick' if quick else 'full'})", "",
          f"Machine: {machine.summary(info)}", "",
          "Measured against the analytic answer (Archimedes) or the liquid's momentum balance; "
          "see sph_ros/bench/bodies.py for each case.", "",
          report.table(rows, COLUMNS), "", f"{len(rows) - len(failed)} of {len(rows)} within "
          "tolerance (cases without one are reported)."]
    text = "\n".join(md)
    report.write(out, "bodies", text, {"machine": info, "cases": rows})
    print(text)
    return 1 if failed else 0
