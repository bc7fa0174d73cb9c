"""sph_bench precision: error against run time for every solver x kernel x resolution x
time-step policy, on errors that rank the methods.

Work-precision, each error against wall seconds per simulated second of its run:
- wall pressure: the dam break of Marrone et al. (2011) against Buchner's (2002) pressure at
  P1 (validation.py), mean |p - p_exp| over 2.4 <= T <= 6.4, at H/dx = plan.impact
  (quick 20, 40; full 20, 40, 80); Marrone's published delta-SPH error at H/40 and H/80 is the
  reference line (buchner.DELTA_SPH);
- sloshing: a tank L = 1 m wide, h = 0.5 m deep given a 0.1 m/s push in 0.05 s; the period of
  the damped sinusoid fitted to the wall force over three periods (container.fit_period)
  against linear theory, omega^2 = g k tanh(k h), k = pi / L: |T / T_lin - 1|;
- hydrostatics: a 2 m x 1 m tank settled for a while; floor pressure against rho0 g D (averaged
  over the last third of the run, when sound waves have mostly decayed): |p / rho0 g D - 1|.
Tables only (their error does not tell one method from another):
- dam break front Z(T) of a 1 m x 2 m column (n^2 = 2) against Martin & Moyce (1952), RMS
  over their points with 0.4 <= T <= 2.5, as measured and after the best constant gate delay
  (see experiments.py), and against the same solver and kernel at a finer dx.
Then the validation table (validation.py) at plan.validation particles per column height, each
case at the spacings plan.validation_spacings.
Cost is wall seconds per simulated second of each run (after JIT: a warm-up run goes first).
DFSPH has no integrator choice: its runs take the kdk policies only.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sph_ros.core import SimConfig, Simulation
from sph_ros.core.config import KERNELS, SOLVERS

from . import buchner, container, experiments, gauges, machine, report, validation
from .measure import RunRecord, run, solver_available
from .policy import DEFAULT as DEFAULT_POLICY
from .policy import Policy, sweep
from .progress import Progress

COLUMN = 1.0                                   # a: column width [m]; the scene's default
DAM = dict(column_width=COLUMN, column_height=2.0 * COLUMN, width=4.0, height=3.0)
TANK = dict(depth=1.0, width=2.0, height=1.5)
SLOSH = dict(depth=0.5, width=1.0, height=0.9)  # h / L = 0.5
SLOSH_PUSH = (0.1, 2.0)                        # container speed [m/s] reached at [m/s^2]
SLOSH_SETTLE = 0.2                             # [s] at rest before the push
SLOSH_PERIODS = 3                              # periods fitted
T_GRID = np.round(np.arange(0.0, experiments.T_WINDOW[1] + 1e-9, 0.05), 10)
MAX_DELAY_T = 0.5                              # largest gate delay the fit may use
POLICIES = tuple(sweep((1.0, 2.0)))


# named here: inside Plan the field `validation` hides the module
VALIDATION_SPACINGS = validation.SPACINGS


@dataclass(frozen=True)
class Plan:
    dx: tuple              # dam break front and hydrostatics spacings [m]
    reference_dx: float
    settle: float          # tank settling time [s]
    max_wall_s: float      # per run: a setting slower than this is reported as stopped
    policies: tuple = POLICIES
    validation: tuple = (40, 80)   # particles per column height of the Buchner table
    validation_spacings: tuple = VALIDATION_SPACINGS   # its runs per case (multiples of dx)
    validation_config: tuple = ()  # (field, value) SimConfig overrides of its runs
    impact: tuple = (20, 40, 80)   # particles per column height of the P1 work-precision
    slosh_dx: tuple = (0.04, 0.02, 0.01)   # sloshing tank spacings [m]


QUICK = Plan(dx=(0.1, 0.05), reference_dx=0.025, settle=1.0, max_wall_s=30.0,
             policies=(DEFAULT_POLICY, Policy("kdk", 2.0), Policy("euler", 1.0)),
             validation=(40,), validation_spacings=(1.0,), impact=(20, 40),
             slosh_dx=(0.05, 0.025))
FULL = Plan(dx=(0.08, 0.04, 0.02), reference_dx=0.01, settle=3.0, max_wall_s=1800.0)


def policies_of(solver: str, policies) -> list[Policy]:
    """The policies a solver runs: DFSPH has no integrator choice (its kdk and euler runs are
    the same run), so it takes the kdk ones."""
    if solver == "dfsph":
        return [p for p in policies if p.integrator == "kdk"]
    return list(policies)


# ---- the runs -------------------------------------------------------------------------------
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


def sloshing(solver: str, kernel: str, dx: float, policy: Policy, max_wall_s: float) -> dict:
    """The first sloshing mode's period against linear theory (module docstring)."""
    sim = Simulation.from_scene("tank", dx=dx, solver=solver, kernel=kernel, **policy.config(),
                                **SLOSH)
    g = sim.config.gravity
    T0 = container.first_mode_period(SLOSH["width"], SLOSH["depth"], g)
    label = f"sloshing {solver}/{kernel} dx={dx:g} {policy.name}"
    settled = run(sim, label, duration=SLOSH_SETTLE, max_wall_s=max_wall_s)
    speed, accel = SLOSH_PUSH
    sim.set_container_motion(velocity=(speed, 0.0), acceleration=accel)
    push = speed / accel
    times = push + np.arange(1, 50 * SLOSH_PERIODS + 1) * T0 / 50
    # the wall force of a sample is the mean over the advance() call that ends there: one
    # call per sample interval
    rec = run(sim, label, duration=times[-1], sample_times=times, progress=Progress(label),
              observe=lambda s: {"force": s.diagnostics()["wall_force_x"]},
              max_wall_s=max_wall_s, chunk=T0 / 50)
    _done(label, rec)
    wall, sim_time = settled.wall_s + rec.wall_s, settled.sim_time + rec.sim_time
    lost = settled.lost + rec.lost
    period = math.nan
    if not lost and len(rec.samples) == len(times):
        t = np.array([s["t"] for s in rec.samples])
        period = container.fit_period(t, np.array([s["force"] for s in rec.samples]), T0)
    return {"solver": solver, "kernel": kernel, "dx": dx, "policy": policy.name,
            "particles": sim.n, "steps": settled.steps + rec.steps,
            "wall_per_sim_s": wall / sim_time if sim_time > 0 else math.nan,
            "period_linear": T0, "period": period, "period_error": period / T0 - 1.0,
            "note": "; ".join(lost)}


def impact(solver: str, kernel: str, per_height: int, policy: Policy, max_wall_s: float,
           config: tuple = ()) -> dict:
    """The Buchner dam break at H / per_height with this kernel and policy (validation.py)."""
    settings = (("kernel", kernel), *policy.config().items(), *config)
    row = validation.run_case(validation.Case(solver, per_height, 1.0, tuple(settings)),
                              max_wall_s)
    return {**row, "kernel": kernel, "policy": policy.name}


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
    dam_rows, tank_rows, slosh_rows, wp_rows, skipped = [], [], [], [], []
    available = [s for s in SOLVERS if not solver_available(s)]
    impact_rows = validation.benchmark(available, plan.validation, plan.max_wall_s,
                                       plan.validation_spacings, plan.validation_config)
    if validation_only:
        return {"dam_break": dam_rows, "hydrostatics": tank_rows, "impact": impact_rows,
                "sloshing": slosh_rows, "impact_precision": wp_rows, "skipped": skipped}
    default_kernel = SimConfig().kernel
    done = {(r["solver"], r["per_height"]): r for r in impact_rows}   # runs at dx x 1
    for solver in SOLVERS:
        why = solver_available(solver)
        if why:
            skipped.append({"solver": solver, "reason": why})
            continue
        policies = policies_of(solver, plan.policies)
        for kernel in KERNELS:
            _warm_up(solver, kernel)
            rec, Z_ref = dam_break(solver, kernel, plan.reference_dx, DEFAULT_POLICY,
                                   plan.max_wall_s)
            dam_rows.append(_dam_row(solver, kernel, plan.reference_dx, DEFAULT_POLICY, rec,
                                     Z_ref, None, reference=True))
            for policy in policies:
                for dx in plan.dx:
                    rec, Z = dam_break(solver, kernel, dx, policy, plan.max_wall_s)
                    dam_rows.append(_dam_row(solver, kernel, dx, policy, rec, Z, Z_ref))
                    tank_rows.append({"solver": solver, "kernel": kernel, "dx": dx,
                                      "policy": policy.name,
                                      **hydrostatics(solver, kernel, dx, policy, plan.settle,
                                                     plan.max_wall_s)})
                for dx in plan.slosh_dx:
                    slosh_rows.append(sloshing(solver, kernel, dx, policy, plan.max_wall_s))
                for k in plan.impact:
                    reuse = (kernel == default_kernel and policy == DEFAULT_POLICY
                             and not plan.validation_config and (solver, k) in done)
                    row = ({**done[solver, k], "kernel": kernel, "policy": policy.name}
                           if reuse else impact(solver, kernel, k, policy, plan.max_wall_s))
                    wp_rows.append(_impact_row(row))
        if solver == "dfsph":
            # BK's per-step divergence test, against the flow horizon of the default
            # (docs/dfsph.md, "A liquid at rest")
            for dx in plan.dx:
                tank_rows.append({"solver": "dfsph, per-step test", "kernel": default_kernel,
                                  "dx": dx, "policy": DEFAULT_POLICY.name,
                                  **hydrostatics(solver, default_kernel, dx, DEFAULT_POLICY,
                                                 plan.settle, plan.max_wall_s,
                                                 divergence_horizon=False)})
    return {"dam_break": dam_rows, "hydrostatics": tank_rows, "impact": impact_rows,
            "sloshing": slosh_rows, "impact_precision": wp_rows, "skipped": skipped}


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


IMPACT_KEYS = ("solver", "kernel", "policy", "per_height", "dx", "particles", "steps",
               "wall_s", "wall_per_sim_s", "P1_error", "plateau", "first_impact",
               "P1_roughness", "force_peak", "jet_peak", "note")


def _impact_row(row: dict) -> dict:
    """A validation run's scores and cost, without its series (the validation table keeps
    those of its own runs)."""
    return {k: row.get(k) for k in IMPACT_KEYS}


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
SLOSH_COLUMNS = [("solver", "solver", ""), ("kernel", "kernel", ""), ("dx [m]", "dx", "g"),
                 ("policy", "policy", ""), ("particles", "particles", "d"),
                 ("steps", "steps", "d"), ("wall s / sim s", "wall_per_sim_s", ".2f"),
                 ("period / linear − 1", "period_error", "+.2%"), ("note", "note", "")]
IMPACT_COLUMNS = [("solver", "solver", ""), ("kernel", "kernel", ""), ("policy", "policy", ""),
                  ("H/dx", "per_height", "d"), ("particles", "particles", "d"),
                  ("steps", "steps", "d"), ("wall s / sim s", "wall_per_sim_s", ".2f"),
                  ("P1 mean abs err", "P1_error", ".3f"), ("plateau", "plateau", ".3f"),
                  ("first impact T", "first_impact", ".2f"),
                  ("P1 roughness per frame", "P1_roughness", ".3f"),
                  ("wall force peak [ρgH²]", "force_peak", ".2f"),
                  ("jet peak [H]", "jet_peak", ".2f"), ("note", "note", "")]


def _series(rows, key, label, absolute=False) -> dict:
    out: dict = {}
    for r in rows:
        if r.get("reference"):
            continue
        e = r.get(key)
        e = abs(e) if absolute and e is not None else e
        out.setdefault((f"{r['solver']}/{r['kernel']}", r["policy"]), []).append(
            (r["wall_per_sim_s"], e if e is not None else math.nan, label(r)))
    return out


def pareto_panels(result: dict) -> list[dict]:
    """The work-precision panels: P1 error (with delta-SPH's), sloshing period error and
    floor pressure error against cost."""
    return [
        {"title": "dam break against Buchner (2002): P1 pressure\n(dotted: Marrone et al. "
                  "2011, δ-SPH)", "ylabel": "mean |p − p_exp| / ρgH, 2.4 ≤ T ≤ 6.4",
         "series": _series(result.get("impact_precision", []), "P1_error",
                           lambda r: f"H/{r['per_height']}"),
         "references": [(v["P1_error"], f"δ-SPH H/{k}") for k, v in buchner.DELTA_SPH.items()
                        if k <= 80]},
        {"title": "sloshing tank h/L = 0.5: first-mode period\nagainst linear theory",
         "ylabel": "|T / T_linear − 1|",
         "series": _series(result.get("sloshing", []), "period_error",
                           lambda r: f"{r['dx']:g}", absolute=True)},
        {"title": "tank at rest: floor pressure", "ylabel": "|p_floor / ρ0 g D − 1|",
         "series": _series(result["hydrostatics"], "floor_pressure_error",
                           lambda r: f"{r['dx']:g}", absolute=True)},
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
                              f"sph_bench precision{' --quick' if quick else ''}: points "
                              "labelled by H/dx (wall pressure) or dx [m]")
    refs = "; ".join(f"H/{k}: {v['P1_error']:.3f}" for k, v in buchner.DELTA_SPH.items())
    md = [f"## Work-precision benchmark ({'quick' if quick else 'full'})", "",
          f"Machine: {machine.summary(info)}", "",
          "Errors against wall seconds per simulated second (plot: "
          f"{plot.name}, next to this file); DFSPH runs the kdk policies only (it has no "
          "integrator choice).", "",
          "### Wall pressure: dam break against Buchner (2002) at P1 (0.2 H)", "",
          f"{buchner.DELTA_SPH_REFERENCE}, scored the same way: {refs}.", "",
          report.table(result["impact_precision"], IMPACT_COLUMNS), "",
          f"### Sloshing (tank {SLOSH['width']:g} m wide, {SLOSH['depth']:g} m deep, a "
          f"{SLOSH_PUSH[0]:g} m/s push; period fitted over {SLOSH_PERIODS} periods)", "",
          report.table(result["sloshing"], SLOSH_COLUMNS), "",
          f"### Hydrostatics (tank {TANK['width']:g} m wide, {TANK['depth']:g} m deep, "
          f"settled {plan.settle:g} s; floor pressure averaged over the last third)", "",
          report.table(result["hydrostatics"], TANK_COLUMNS), "",
          "### Dam break front (column 1 m x 2 m in a 4 m x 3 m container)", "",
          f"Experiment: {experiments.REFERENCE}; {len(experiments.surge_front())} points with "
          f"{experiments.T_WINDOW[0]} <= T <= {experiments.T_WINDOW[1]}. Gate delay fitted in "
          f"[0, {MAX_DELAY_T}] (T units). Self reference: dx = {plan.reference_dx:g} m, "
          f"policy {DEFAULT_POLICY.name}.", "",
          report.table(result["dam_break"], DAM_COLUMNS), "", impact_md, ""]
    for s in result["skipped"]:
        md.append(f"Skipped solver `{s['solver']}`: {s['reason']}")
    text = "\n".join(md)
    plan_info = {**plan.__dict__, "policies": [p.name for p in plan.policies]}
    report.write(out, "precision", text, {"machine": info, "plan": plan_info, **result})
    print(text)
    return 0
