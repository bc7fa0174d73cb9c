"""sph_bench precision: error against run time for every solver x kernel x dx x time-step policy.

Three measurements per setting:
- dam break vs experiment: surge front Z(T) of a 1 m x 2 m column (n^2 = 2) against Martin &
  Moyce (1952), RMS over their points with 0.4 <= T <= 2.5, as measured and after the best
  constant gate delay (see experiments.py);
- self-convergence: the same front against a run of the same solver and kernel at a finer dx
  (the reference), RMS over a dense T grid in the same window;
- hydrostatics: a 2 m x 1 m tank settled for a while; floor pressure vs rho0 g D (averaged over
  the last third of the run, when sound waves have mostly decayed), density error, residual speed.
Then the impact validation (validation.py): the dam break of Marrone et al. (2011) against
Buchner's (2002) wall pressures, run-up, surge front and force on the far wall, per solver at
plan.validation particles per column height.
Cost is wall seconds per simulated second of each run (after JIT: a warm-up run goes first).
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sph_ros.core import SimConfig, Simulation
from sph_ros.core.config import KERNELS, SOLVERS

from . import experiments, gauges, machine, report, validation
from .measure import RunRecord, run, solver_available
from .policy import DEFAULT as DEFAULT_POLICY
from .policy import Policy, sweep
from .progress import Progress

COLUMN = 1.0                                   # a: column width [m]; the scene's default
DAM = dict(column_width=COLUMN, column_height=2.0 * COLUMN, width=4.0, height=3.0)
TANK = dict(depth=1.0, width=2.0, height=1.5)
T_GRID = np.round(np.arange(0.0, experiments.T_WINDOW[1] + 1e-9, 0.05), 10)
MAX_DELAY_T = 0.5                              # largest gate delay the fit may use
POLICIES = tuple(sweep((1.0, 2.0)))


# named here: inside Plan the field `validation` hides the module
VALIDATION_SPACINGS = validation.SPACINGS


@dataclass(frozen=True)
class Plan:
    dx: tuple
    reference_dx: float
    settle: float          # tank settling time [s]
    max_wall_s: float      # per run: a setting slower than this is reported as stopped
    policies: tuple = POLICIES
    validation: tuple = (40, 80)   # particles per column height of the Buchner dam break
    validation_spacings: tuple = VALIDATION_SPACINGS   # its runs per case (multiples of dx)
    validation_config: tuple = ()  # (field, value) SimConfig overrides of its runs


QUICK = Plan(dx=(0.1, 0.05), reference_dx=0.025, settle=1.0, max_wall_s=30.0,
             policies=(DEFAULT_POLICY, Policy("kdk", 2.0), Policy("euler", 1.0)),
             validation=(40,), validation_spacings=(1.0,))
FULL = Plan(dx=(0.08, 0.04, 0.02), reference_dx=0.01, settle=3.0, max_wall_s=1800.0)


# ---- the two runs -------------------------------------------------------------------------------
def dam_break(solver: str, kernel: str, dx: float, policy: Policy, max_wall_s: float
              ) -> tuple[RunRecord, np.ndarray]:
    """Run the dam break through T = 2.5; returns the record and Z on T_GRID (NaN if cut short)."""
    sim = Simulation.from_scene("dam_break", dx=dx, solver=solver, kernel=kernel,
                                **policy.config(), **DAM)
    scale = experiments.time_scale(COLUMN, sim.config.gravity)
    # The gauge must reach the bottom particle row at any dx; the gap is one kernel support.
    gauge, gap = max(0.05 * COLUMN, dx), sim.config.support
    label = f"dam_break {solver}/{kernel} dx={dx:g} {policy.name}"
    rec = run(sim, label, duration=T_GRID[-1] / scale, sample_times=T_GRID / scale,
              observe=lambda s: {"Z": gauges.surge_front(s.positions, gauge, gap) / COLUMN},
              progress=Progress(label), max_wall_s=max_wall_s)
    _done(label, rec)
    Z = np.full(T_GRID.shape, np.nan)
    for k, smp in enumerate(rec.samples[:len(T_GRID)]):
        Z[k] = smp["Z"]
    return rec, Z


def hydrostatics(solver: str, kernel: str, dx: float, policy: Policy, settle: float,
                 max_wall_s: float, **options) -> dict:
    sim = Simulation.from_scene("tank", dx=dx, solver=solver, kernel=kernel, **policy.config(),
                                **options, **TANK)
    cfg = sim.config
    depth = sim.n * dx * dx / sim.container[0]          # rest depth of the liquid actually there
    p_ref = cfg.rest_density * cfg.gravity * depth
    times = np.arange(2.0 * settle / 3.0, settle + 1e-9, 0.05)
    label = f"tank {solver}/{kernel} dx={dx:g} {policy.name}" + "".join(f" {k}" for k in options)
    rec = run(sim, label, duration=settle, sample_times=times, progress=Progress(label),
              observe=lambda s: {"p_floor": gauges.floor_pressure(
                  s.positions, s.pressures, cfg.rest_density, cfg.gravity, dx)},
              max_wall_s=max_wall_s)
    _done(label, rec)
    p_floor = np.mean([s["p_floor"] for s in rec.samples]) if rec.samples else math.nan
    return {"particles": rec.n_start, "steps": rec.steps, "wall_per_sim_s": rec.wall_per_sim_s,
            "cpu_per_sim_s": rec.cpu_per_sim_s,
            "final": rec.final,
            "floor_pressure_error": p_floor / p_ref - 1.0,
            "density_error_mean": rec.final.get("density_error_mean"),
            "density_error_max": rec.final.get("density_error_max"),
            "residual_speed": rec.final.get("max_speed", math.nan) / math.sqrt(cfg.gravity * depth),
            "note": "; ".join(rec.lost)}


def _done(label: str, rec: RunRecord) -> None:
    Progress(label).done(f"{rec.steps} steps, {rec.wall_s:.1f} s"
                         + (f" ({'; '.join(rec.lost)})" if rec.lost else ""))


# ---- errors --------------------------------------------------------------------------------------
def front_errors(Z: np.ndarray, Z_ref: np.ndarray | None) -> dict:
    """RMS front errors in units of the column width a."""
    exp = experiments.surge_front()
    out = {"exp_rms": math.nan, "exp_rms_delayed": math.nan, "delay_T": math.nan,
           "ref_rms": math.nan}
    if np.isnan(Z).any():
        return out
    out["exp_rms"] = _rms(np.interp(exp[:, 0], T_GRID, Z) - exp[:, 1])
    # Gate delay: the simulated front at T - dT, dT >= 0 fitted on a 0.01 grid.
    delays = np.arange(0.0, MAX_DELAY_T + 1e-9, 0.01)
    fits = [_rms(np.interp(exp[:, 0] - d, T_GRID, Z) - exp[:, 1]) for d in delays]
    best = int(np.argmin(fits))
    out["exp_rms_delayed"], out["delay_T"] = fits[best], float(delays[best])
    if Z_ref is not None and not np.isnan(Z_ref).any():
        window = T_GRID >= experiments.T_WINDOW[0]
        out["ref_rms"] = _rms(Z[window] - Z_ref[window])
    return out


def _rms(e) -> float:
    return float(np.sqrt(np.mean(np.square(e))))


# ---- the benchmark -------------------------------------------------------------------------------
def benchmark(plan: Plan, validation_only: bool = False) -> dict:
    dam_rows, tank_rows, skipped = [], [], []
    available = [s for s in SOLVERS if not solver_available(s)]
    impact_rows = validation.benchmark(available, plan.validation, plan.max_wall_s,
                                       plan.validation_spacings, plan.validation_config)
    if validation_only:
        return {"dam_break": dam_rows, "hydrostatics": tank_rows, "impact": impact_rows,
                "skipped": skipped}
    for solver in SOLVERS:
        why = solver_available(solver)
        if why:
            skipped.append({"solver": solver, "reason": why})
            continue
        for kernel in KERNELS:
            _warm_up(solver, kernel)
            rec, Z_ref = dam_break(solver, kernel, plan.reference_dx, DEFAULT_POLICY,
                                   plan.max_wall_s)
            dam_rows.append(_dam_row(solver, kernel, plan.reference_dx, DEFAULT_POLICY, rec,
                                     Z_ref, None, reference=True))
            for policy in plan.policies:
                for dx in plan.dx:
                    rec, Z = dam_break(solver, kernel, dx, policy, plan.max_wall_s)
                    dam_rows.append(_dam_row(solver, kernel, dx, policy, rec, Z, Z_ref))
                    tank_rows.append({"solver": solver, "kernel": kernel, "dx": dx,
                                      "policy": policy.name,
                                      **hydrostatics(solver, kernel, dx, policy, plan.settle,
                                                     plan.max_wall_s)})
        if solver == "dfsph":
            # BK's per-step divergence test, against the flow horizon of the default
            # (docs/dfsph.md, "A liquid at rest")
            kernel = SimConfig().kernel
            for dx in plan.dx:
                tank_rows.append({"solver": "dfsph, per-step test", "kernel": kernel, "dx": dx,
                                  "policy": DEFAULT_POLICY.name,
                                  **hydrostatics(solver, kernel, dx, DEFAULT_POLICY, plan.settle,
                                                 plan.max_wall_s, divergence_horizon=False)})
    return {"dam_break": dam_rows, "hydrostatics": tank_rows, "impact": impact_rows,
            "skipped": skipped}


def _warm_up(solver: str, kernel: str) -> None:
    """Compile every pass this solver and kernel use (both integrators) outside the timed runs."""
    for policy in POLICIES:
        for scene in ("dam_break", "tank"):
            sim = Simulation.from_scene(scene, dx=0.1, solver=solver, kernel=kernel,
                                        **policy.config())
            run(sim, "warm-up", duration=0.01, max_wall_s=60.0)


def _dam_row(solver, kernel, dx, policy, rec: RunRecord, Z, Z_ref, reference=False) -> dict:
    row = {"solver": solver, "kernel": kernel, "dx": dx, "policy": policy.name,
           "particles": rec.n_start, "steps": rec.steps, "wall_s": rec.wall_s,
           "mean_dt_ms": 1e3 * rec.sim_time / rec.steps if rec.steps else math.nan,
           "wall_per_sim_s": rec.wall_per_sim_s, "cpu_per_sim_s": rec.cpu_per_sim_s,
           **front_errors(Z, Z_ref),
           "density_error_max": rec.density_error_max, "reference": reference,
           "Z": Z.tolist(), "final": rec.final, "note": "; ".join(rec.lost)}
    if reference:
        row["note"] = "; ".join(["self-convergence reference", *rec.lost])
    return row


DAM_COLUMNS = [("solver", "solver", ""), ("kernel", "kernel", ""), ("dx [m]", "dx", "g"),
               ("policy", "policy", ""), ("particles", "particles", "d"), ("steps", "steps", "d"),
               ("mean dt [ms]", "mean_dt_ms", ".3f"), ("wall s / sim s", "wall_per_sim_s", ".2f"),
               ("CPU s / sim s", "cpu_per_sim_s", ".2f"),
               ("front vs M&M, RMS ΔZ", "exp_rms", ".3f"),
               ("after gate delay", "exp_rms_delayed", ".3f"), ("delay ΔT", "delay_T", ".2f"),
               ("vs reference, RMS ΔZ", "ref_rms", ".3f"),
               ("max density error", "density_error_max", ".2%"), ("note", "note", "")]
TANK_COLUMNS = [("solver", "solver", ""), ("kernel", "kernel", ""), ("dx [m]", "dx", "g"),
                ("policy", "policy", ""), ("particles", "particles", "d"), ("steps", "steps", "d"),
                ("wall s / sim s", "wall_per_sim_s", ".2f"),
                ("CPU s / sim s", "cpu_per_sim_s", ".2f"),
                ("floor p / ρ0gD − 1", "floor_pressure_error", "+.2%"),
                ("mean density error", "density_error_mean", ".3%"),
                ("max density error", "density_error_max", ".2%"),
                ("residual speed / √(gD)", "residual_speed", ".4f"), ("note", "note", "")]


def pareto_panels(result: dict) -> list[dict]:
    def series(rows, key, absolute=False):
        out: dict = {}
        for r in rows:
            if r.get("reference"):
                continue
            e = r.get(key)
            e = abs(e) if absolute and e is not None else e
            out.setdefault((f"{r['solver']}/{r['kernel']}", r["policy"]), []).append(
                (r["wall_per_sim_s"], e if e is not None else math.nan, f"{r['dx']:g}"))
        return out
    return [
        {"title": "dam break front vs Martin & Moyce\n(solid: as measured; dashed: after the "
                  "fitted gate delay)", "ylabel": "RMS ΔZ (Z = x/a)",
         "series": series(result["dam_break"], "exp_rms"),
         "alt_series": series(result["dam_break"], "exp_rms_delayed")},
        {"title": "dam break front vs finest-dx self reference", "ylabel": "RMS ΔZ",
         "series": series(result["dam_break"], "ref_rms")},
        {"title": "tank at rest: floor pressure", "ylabel": "|p_floor / ρ0 g D − 1|",
         "series": series(result["hydrostatics"], "floor_pressure_error", absolute=True)},
    ]


def main(quick: bool, out: Path, dx: tuple | None = None, reference_dx: float | None = None,
         validation_only: bool = False, validation_config: tuple = ()) -> int:
    plan = QUICK if quick else FULL
    plan = dataclasses.replace(plan, dx=tuple(sorted(dx or plan.dx, reverse=True)),
                               reference_dx=reference_dx or plan.reference_dx,
                               validation_config=tuple(validation_config))
    info = machine.describe()
    result = benchmark(plan, validation_only)
    info["load_average_end"] = machine.load_average()
    out.mkdir(parents=True, exist_ok=True)
    impact_plot = validation.plot(
        out / "validation_dam_break.png", result["impact"],
        f"sph_bench precision{' --quick' if quick else ''}: dam break vs Buchner (2002)")
    impact_md = validation.markdown(result["impact"], impact_plot.name)
    if validation_only:
        overrides = ", ".join(f"{k} = {v!r}" for k, v in plan.validation_config)
        text = "\n".join([f"## Validation benchmark ({'quick' if quick else 'full'} plan)", "",
                          f"Machine: {machine.summary(info)}", "",
                          *([f"Configuration overrides: {overrides}.", ""] if overrides else []),
                          impact_md])
        report.write(out, "validation", text, {"machine": info, "impact": result["impact"]})
        print(text)
        return 0
    plot = report.pareto_plot(out / "precision.png", pareto_panels(result),
                              f"sph_bench precision{' --quick' if quick else ''}: points labelled "
                              "by dx [m]")
    md = [f"## Work-precision benchmark ({'quick' if quick else 'full'})", "",
          f"Machine: {machine.summary(info)}", "",
          f"Experiment: {experiments.REFERENCE}; {len(experiments.surge_front())} points with "
          f"{experiments.T_WINDOW[0]} <= T <= {experiments.T_WINDOW[1]}. Gate delay fitted in "
          f"[0, {MAX_DELAY_T}] (T units). Self reference: dx = {plan.reference_dx:g} m, "
          f"policy {DEFAULT_POLICY.name}.", "",
          "### Dam break (column 1 m x 2 m in a 4 m x 3 m container)", "",
          report.table(result["dam_break"], DAM_COLUMNS), "",
          f"### Hydrostatics (tank {TANK['width']:g} m wide, {TANK['depth']:g} m deep, "
          f"settled {plan.settle:g} s; floor pressure averaged over the last third)", "",
          report.table(result["hydrostatics"], TANK_COLUMNS), "", impact_md, ""]
    for s in result["skipped"]:
        md.append(f"Skipped solver `{s['solver']}`: {s['reason']}")
    md.append(f"\nPlot: {plot.name} (next to this file)")
    text = "\n".join(md)
    plan_info = {**plan.__dict__, "policies": [p.name for p in plan.policies]}
    report.write(out, "precision", text, {"machine": info, "plan": plan_info, **result})
    print(text)
    return 0
