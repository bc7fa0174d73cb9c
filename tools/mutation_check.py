#!/usr/bin/env python3
"""Plant realistic defects one at a time and check that the test suite catches each.

    python tools/mutation_check.py                 # every mutant (slow: ~1 min each)
    python tools/mutation_check.py --list          # the mutants and their tests
    python tools/mutation_check.py -k verlet -k tait
    python tools/mutation_check.py --markdown docs/results/mutation.md

Each mutant is a text replacement in one source file of sph_ros, found by its text (not by
path, so a file that moves still gets its mutant; a pattern that no longer matches exactly
once is reported as STALE, never as caught). For each mutant the package and the tests are
copied to a temporary directory, the replacement is applied there, and the mutant's test
selection runs with `pytest -x` and a fresh, empty numba cache (NUMBA_CACHE_DIR), so no
kernel compiled from the clean source is reused. A mutant is caught when pytest fails.
The clean tree is checked first with the union of the selections: a failure there makes
every result meaningless and stops the run.
"""
from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


@dataclass(frozen=True)
class Mutant:
    name: str
    area: str
    old: str                 # exact text, must occur once in one file under sph_ros/
    new: str
    tests: tuple             # pytest arguments (files, -k selections)
    what: str


REFS = "test/test_physics_refs.py"
BANDS = "test/test_physics_bands.py"
ANYDX = "test/test_scenes_any_dx.py"
PROPS = "test/test_properties.py"

MUTANTS = [
    # ---- kernels
    Mutant("poly6 constant +10 %", "kernels",
           "return 4.0 / (math.pi * R ** 8) * d * d * d",
           "return 4.4 / (math.pi * R ** 8) * d * d * d",
           ("test/test_kernels.py",), "poly6 W(r) normalised to 1.1"),
    Mutant("spiky gradient x3", "kernels",
           "-30.0 / (math.pi * R ** 5) * d * d / max(r, 1e-9 * R)",
           "-90.0 / (math.pi * R ** 5) * d * d / max(r, 1e-9 * R)",
           (REFS, "test/test_kernels.py"), "(dW/dr)/r of spiky three times too large"),
    Mutant("near kernel derivative -10 %", "kernels",
           "-60.0 / (math.pi * R ** 6) * d * d * d / max(r, 1e-9 * R)",
           "-54.0 / (math.pi * R ** 6) * d * d * d / max(r, 1e-9 * R)",
           (REFS, "test/test_kernels.py"), "spiky4 (near-pressure) gradient constant off 10 %"),
    Mutant("wendland gradient sign", "kernels",
           "return -140.0 / (math.pi * R ** 4) * d * d * d",
           "return 140.0 / (math.pi * R ** 4) * d * d * d",
           (REFS,), "Wendland (dW/dr)/r with the wrong sign"),
    # ---- density and equations of state
    Mutant("density without self term", "density",
           "s = kernel_w(kid, 0.0, R)", "s = 0.0",
           (REFS, "test/test_passes.py", ANYDX), "the density sum leaves out W(0)"),
    Mutant("density without lattice scaling", "density",
           "scale = mass / lattice\n        for i in prange(n):\n            xi, yi = pos[i, 0], "
           "pos[i, 1]\n            s = kernel_w",
           "scale = mass\n        for i in prange(n):\n            xi, yi = pos[i, 0], "
           "pos[i, 1]\n            s = kernel_w",
           ("test/test_passes.py", REFS), "rho not divided by the lattice sum"),
    Mutant("DFSPH density without lattice scaling", "DFSPH",
           "scale = mass / lattice\n        for i in prange(n):\n            xi, yi = pos[i, 0], "
           "pos[i, 1]\n            sx = 0.0",
           "scale = mass\n        for i in prange(n):\n            xi, yi = pos[i, 0], "
           "pos[i, 1]\n            sx = 0.0",
           ("test/test_passes.py::test_dfsph_density_and_factor_pass_matches_naive",),
           "the density and factor pass's rho not divided by the lattice sum"),
    Mutant("Tait B = rho0 c0^2", "EOS",
           "B = rho0 * c0 * c0 / 7.0\n    for i in range(rho.shape[0]):",
           "B = rho0 * c0 * c0\n    for i in range(rho.shape[0]):",
           (REFS,), "Tait law without the 1/7"),
    Mutant("linear law p = c0 (rho - rho0)", "EOS",
           "k = c0 * c0\n", "k = c0\n",
           (REFS,), "linear law with c0 instead of c0^2"),
    Mutant("hydrostatic start density wrong", "EOS",
           "return rho0 + p / (c0 * c0)", "return rho0 + 2.0 * p / (c0 * c0)",
           (REFS, ANYDX), "the linear law's pre-compression doubled"),
    Mutant("near-pressure from the total near-density", "density",
           "p_near[i] = k_near * max(rho_near[i] - rest, 0.0)",
           "p_near[i] = k_near * max(rho_near[i], 0.0)",
           (REFS,), "near-pressure ignores its rest value"),
    # ---- pair forces
    Mutant("artificial viscosity removed", "forces",
           "c += a * k_av * min(vr, 0.0) * inv", "c += 0.0 * a * k_av * min(vr, 0.0) * inv",
           (BANDS + "::test_artificial_viscosity_damps_the_mode_at_its_equivalent_viscosity",
            "test/test_passes.py"), "Monaghan's viscosity never acts"),
    Mutant("viscosity switch stuck at its base alpha", "forces",
           "a = alpha_min + span * (1.0 - 1.0 / (1.0 + x))",
           "a = alpha_min + 0.0 * span * (1.0 - 1.0 / (1.0 + x))",
           ("test/test_impact.py::test_no_liquid_is_thrown_up_the_wall_faster_than_it_arrives",
            "test/test_passes.py::test_switched_viscosity_matches_naive"),
           "the impact stays elastic: the corner throws the tongue to the lid"),
    Mutant("viscosity switch driven by expansion", "forces",
           "x = -div[i] * k if div[i] < 0.0 else 0.0", "x = div[i] * k if div[i] > 0.0 else 0.0",
           ("test/test_passes.py::test_switched_viscosity_matches_naive",),
           "alpha rises where the liquid spreads instead of where it is compressed"),
    Mutant("divergence with a wrong sign in x", "forces",
           "d += ((vel[j, 0] - vel[i, 0]) * dx", "d += ((vel[i, 0] - vel[j, 0]) * dx",
           ("test/test_passes.py::test_switched_viscosity_matches_naive",),
           "div v from the density pass is not the divergence"),
    Mutant("pair impulse decayed by one explicit step", "forces",
           "f = 0.5 * u * (math.exp(-lam_dt) - 1.0) / r2", "f = 0.5 * u * (-lam_dt) / r2",
           ("test/test_passes.py::test_pairwise_viscosity_decays_one_pair_exactly_and_never_reverses_it",),
           "DFSPH's viscosity impulse is the explicit Euler step: long steps reverse a pair"),
    Mutant("mirror pair leaves the image's source alone", "forces",
           "vel[s, 1] -= -fy if c & (BOTTOM | TOP) else fy",
           "vel[s, 1] -= 0.0 * (-fy if c & (BOTTOM | TOP) else fy)",
           ("test/test_impact.py::test_a_film_sliding_up_a_free_slip_wall_is_ballistic",),
           "a wall pair's impulse along the wall is not given back: the wall drags the liquid"),
    Mutant("pair-impulse sweep takes two of its four block classes", "forces",
           "for cls in range(4):", "for cls in range(2):",
           ("test/test_passes.py::test_pairwise_viscosity_is_monaghans_viscosity_over_a_short_step",),
           "the pairs of the odd grid rows get no viscosity"),
    Mutant("a shorter step loosens the divergence solve", "DFSPH",
           "scale = max(1.0, HORIZON_CFL / self.cfl)", "scale = 1.0",
           ("test/test_dfsph.py::test_a_shorter_step_creates_no_energy",),
           "BK's per-step test at a tenth of the default CFL: the dam break gains energy"),
    Mutant("laminar viscosity at the full explicit limit", "dt limits",
           "LAMINAR_SHARE = 0.5", "LAMINAR_SHARE = 1.0",
           ("test/test_dfsph.py::test_a_viscous_tank_at_rest_stays_at_rest",),
           "dt <= viscous_number h^2 / nu: a viscous tank at rest starts moving"),
    Mutant("walls travel each at wall_speed on its own", "walls",
           "        share = min(1.0, self.wall_speed * dt / far)\n"
           "        return (dW * share / dt, dH * share / dt)",
           "        step = self.wall_speed * dt\n"
           "        return (min(max(dW, -step), step) / dt, min(max(dH, -step), step) / dt)",
           (PROPS + "::test_walls_on_their_way_never_hold_less_area_than_both_ends",),
           "a wall going in arrives first and squeezes the liquid on the way"),
    Mutant("area clamp undone by the max side", "walls",
           "        W, H = max_side, max(H, min_area / max_side)",
           "        W = max_side",
           (PROPS + "::test_a_size_clamped_under_a_low_max_side_still_holds_the_liquid",),
           "a side clamped down to max_container_size leaves the area too small"),
    Mutant("container sides unchecked at construction", "walls",
           "        _check_sides(W, H, self.fluid.min_side, config)\n", "",
           ("test/test_config.py::test_a_container_too_narrow_for_its_walls_or_too_large_is_refused",),
           "a scene narrower than two neighbour-list radii is built"),
    Mutant("viscosity sweep holds its block pass in its closure", "numba cache",
           "    @njit(parallel=True, **JIT)\n    def pairwise_viscosity(",
           "    _block_impulses = globals()['_block_impulses']\n\n"
           "    @njit(parallel=True, **JIT)\n    def pairwise_viscosity(",
           ("test/test_architecture.py::test_a_second_process_compiles_nothing",),
           "the sweep's cache key changes in every process: it compiles again in each"),
    Mutant("capped solve lets negative pressures pile up", "DFSPH",
           "if (res_a <= self.tolerance and (self.neg or not self._capped())) or res_i > res_a:",
           "if (res_a <= self.tolerance and not self._capped()) or res_i > res_a:",
           ("test/test_dfsph.py::test_fine_dam_break_collapse_converges_every_step",),
           "CG goes on for one over-compressed particle while half the active set goes negative"),
    Mutant("no pressure speed at rest", "DFSPH",
           "            speed = max(speed, math.sqrt(max(pmax, 0.0) / cfg.rest_density)\n"
           "                        / PRESSURE_CFL_SHARE)",
           "            pass",
           ("test/test_dfsph.py::test_a_throughput_tank_stays_at_rest_in_few_iterations[90-rows]",),
           "a resting liquid steps at dt_max: a deep fine tank's square lattice shears apart"),
    Mutant("pressure speed at the flow CFL", "DFSPH",
           "PRESSURE_CFL_SHARE = 0.75", "PRESSURE_CFL_SHARE = 1.0 ",
           ("test/test_dfsph.py::test_a_throughput_tank_stays_at_rest_in_few_iterations[22-rows]",),
           "a shallow tank's resting lattice sits near its shear threshold: 12 iterations a step"),
    Mutant("no coarse level", "DFSPH",
           "COARSE_BLOCK = 2 ", "COARSE_BLOCK = 0 ",
           ("test/test_dfsph.py::test_a_deep_narrow_tank_stays_at_rest_with_the_coarse_level",),
           "one-level CG lets a 100-row liquid's smooth mode through: its floor pressure swings"),
    Mutant("solves' matrix without the walls' reflection", "DFSPH",
           "image_velocities(dv, n, src, code, 0.0, 0.0, v_all)",
           "image_velocities(dv, n, src, code * 0, 0.0, 0.0, v_all)",
           ("test/test_coarse.py::test_the_solves_matrix_is_the_kinetic_energy_of_its_push",),
           "the images of a velocity change keep their source's velocity: A is no Gram matrix"),
    Mutant("pressure neither solve holds is kept", "DFSPH",
           "    p[dens_idle & (div_active == 0)] = 0.0", "    return",
           ("test/test_dfsph.py::test_the_free_surface_of_a_tank_at_rest_stays_down",),
           "surface particles idle in both solves keep pressure too small to release: every "
           "warm start throws them up"),
    Mutant("small held pressure kept over the tolerance", "DFSPH",
           "        elif (res <= self.tolerance < res + held and self.iterations > 0",
           "        elif (False and self.iterations > 0",
           ("test/test_dfsph.py::test_a_throughput_tank_stays_at_rest_in_few_iterations[90-rows]",),
           "a solve restarts on the same state until max_iterations"),
    Mutant("validation reads P1 on the floor", "bench",
           'SENSORS = {"P1": 0.2 * H, "P2": 0.584}', 'SENSORS = {"P1": 0.006, "P2": 0.584}',
           ("test/test_impact.py::test_coarse_dam_break_impact_obeys_the_physical_bounds",),
           "the measured P1 series is scored against the pressure 6 mm above the floor"),
    Mutant("laminar viscosity halved", "forces",
           "k_nu = 16.0 * nu * mass               # m / rho_avg",
           "k_nu = 8.0 * nu * mass               # m / rho_avg",
           ("test/test_passes.py",), "Morris/Monaghan factor 4 instead of 8"),
    # ---- neighbour grid and list
    Mutant("Verlet kept while moved < skin", "neighbours",
           "return 2.0 * moved < self.skin", "return moved < self.skin",
           (REFS + "::test_verlet_list_is_rebuilt_before_a_head_on_pair_closes_the_skin",
            "test/test_neighbours.py"), "the list is kept until one displacement fills the skin"),
    Mutant("Verlet ignores the wall travel", "neighbours",
           "moved = math.sqrt(max_displacement2(pos, ref)) + math.hypot(W - W0, H - H0)",
           "moved = math.sqrt(max_displacement2(pos, ref))",
           (REFS, "test/test_neighbours.py"), "moving walls do not invalidate the list"),
    Mutant("grid stencil misses the upper row", "neighbours",
           "for row in range(max(cy - 1, 0), min(cy + 1, ny - 1) + 1):",
           "for row in range(max(cy - 1, 0), min(cy + 1, ny - 1)):",
           ("test/test_neighbours.py",), "3x2 stencil"),
    Mutant("neighbour radius 10 % short", "neighbours",
           "inside = dx * dx + dy * dy < r2max and",
           "inside = dx * dx + dy * dy < 0.81 * r2max and",
           ("test/test_neighbours.py",), "pairs near the support edge are dropped"),
    # ---- walls and clamp
    Mutant("image of a moving wall ignores its velocity", "walls",
           "return 2.0 * L - x, 2.0 * vL - v", "return 2.0 * L - x, -v",
           ("test/test_neighbours.py", "test/test_simulation.py"),
           "images mirrored about a wall at rest"),
    Mutant("no corner image", "walls",
           "for c in (xs, ys, xs | ys if (xs and ys) else 0):", "for c in (xs, ys, 0):",
           ("test/test_neighbours.py", ANYDX), "a particle near a corner misses its third image"),
    Mutant("hydrostatic image pressure sign", "walls",
           "v = p[i] + rho0 * g_acc * (pos[i, 1] - gpos[k, 1])",
           "v = p[i] - rho0 * g_acc * (pos[i, 1] - gpos[k, 1])",
           ("test/test_passes.py", ANYDX), "the pressure folds at the floor"),
    Mutant("left clamp keeps the outward velocity", "clamp",
           "vel[i, 0] = max(vel[i, 0], 0.0)", "vel[i, 0] = vel[i, 0]",
           (REFS + "::test_clamp_at_each_wall",), "left wall"),
    Mutant("floor clamp keeps the outward velocity", "clamp",
           "vel[i, 1] = max(vel[i, 1], 0.0)", "vel[i, 1] = vel[i, 1]",
           (REFS + "::test_clamp_at_each_wall",), "floor"),
    Mutant("right clamp ignores the wall's velocity", "clamp",
           "vel[i, 0] = min(vel[i, 0], vW)", "vel[i, 0] = min(vel[i, 0], 0.0)",
           (REFS + "::test_clamp_at_each_wall",), "moving right wall"),
    Mutant("clamp counts resting particles again", "clamp",
           "hit |= x0 != inset", "hit |= True",
           (REFS + "::test_clamp_at_each_wall",), "wall_corrections counts every step"),
    Mutant("walls travel at twice wall_speed", "walls",
           "share = min(1.0, self.wall_speed * dt / far)",
           "share = min(1.0, 2.0 * self.wall_speed * dt / far)",
           ("test/test_simulation.py",), "Container.velocity_for"),
    # ---- integrators
    Mutant("symplectic Euler kicks with dt/2", "integrators",
           "kick(P.vel, P.acc, 0.5 * dt if kdk else dt)",
           "kick(P.vel, P.acc, 0.5 * dt if kdk else 0.5 * dt)",
           (REFS + "::test_free_fall_follows_the_exact_discrete_trajectory",
            BANDS + "::test_dam_break_front_is_within_five_percent_of_the_converged_front"),
           "the euler integrator"),
    Mutant("kdk without its second half kick", "integrators",
           "vmax2, vsum2 = kick(P.vel, P.acc, 0.5 * dt)",
           "vmax2, vsum2 = kick(P.vel, P.acc, 0.0 * dt)",
           (REFS + "::test_free_fall_follows_the_exact_discrete_trajectory",), "kick-drift"),
    Mutant("gravity 10 % weak", "integrators",
           "acc[i, 1] = -g", "acc[i, 1] = -0.9 * g",
           (REFS + "::test_free_fall_follows_the_exact_discrete_trajectory",), "set_gravity"),
    # ---- time-step limits
    Mutant("CFL limit doubled", "dt limits",
           "dt = min(dt, cfg.cfl_number * h / speed)",
           "dt = min(dt, 2.0 * cfg.cfl_number * h / speed)",
           (BANDS + "::test_wcsph_time_step_never_exceeds_its_cfl_limit",), "common_dt_limit"),
    Mutant("DFSPH flow CFL doubled", "dt limits",
           "CFL_FACTOR = 1.6 ", "CFL_FACTOR = 3.2 ",
           (BANDS + "::test_dfsph_time_step_never_exceeds_its_cfl_limit", "test/test_dfsph.py"),
           "dfsph max_dt"),
    # ---- DFSPH
    Mutant("DFSPH drops the divergence solve's pressure", "DFSPH",
           "P.p += pv ", "P.p += 0.0 * pv ",
           (ANYDX + "::test_tank_at_any_dx_stays_at_rest", "test/test_dfsph.py"),
           "the next warm start lacks the divergence part"),
    Mutant("DFSPH without warm start", "DFSPH",
           "fluid.pressure_acceleration(fluid.with_ghosts(P.p, hydrostatic=True), acc,",
           "fluid.pressure_acceleration(fluid.with_ghosts(0.0 * P.p, hydrostatic=True), acc,",
           ("test/test_dfsph.py",), "the previous pressure is not applied"),
    Mutant("DFSPH density tolerance x10", "DFSPH",
           "tolerance=cfg.density_tolerance * P.n * cfg.rest_density,",
           "tolerance=10.0 * cfg.density_tolerance * P.n * cfg.rest_density,",
           ("test/test_dfsph.py",), "the density solve stops early"),
    # ---- scenes and guards
    Mutant("scene lattice not fitted", "scenes",
           "sx = width / nx if fit_width else dx", "sx = dx",
           (ANYDX,), "round(W/dx) columns of dx between two walls"),
    Mutant("speed guard off", "guards",
           "if not top <= limit:", "if False:",
           (ANYDX + "::test_speed_guard_stops_a_finite_runaway_and_keeps_the_last_good_state",),
           "DivergenceGuard.check_speed"),
    Mutant("density guard at 100 x", "guards",
           "if not top <= cfg.guard_density_ratio * cfg.rest_density:",
           "if not top <= 100.0 * cfg.guard_density_ratio * cfg.rest_density:",
           ("test/test_simulation.py",), "DivergenceGuard.check_density"),
    # ---- the point cloud and the node's input checks
    Mutant("cloud z from x", "bridge",
           'points["z"] = positions[:, 1]', 'points["z"] = positions[:, 0]',
           ("test/test_bridge.py",), "REP-103 mapping broken"),
    Mutant("size check lets zero through", "bridge",
           "if v <= 0.0:\n            raise ValueError(f\"container {name} {v:g} m must be > 0\")",
           "if v < 0.0:\n            raise ValueError(f\"container {name} {v:g} m must be > 0\")",
           (PROPS + "::test_container_size_message_check", "test/test_bridge.py"),
           "container_size 0 accepted"),
    Mutant("range check ignores open bounds", "input checks",
           'return lo <= v <= hi and not (spec.get("lo_open") and v <= lo)',
           "return lo <= v <= hi",
           (PROPS + "::test_parameter_validation_accepts_exactly_the_declared_range",
            PROPS + "::test_simconfig_numbers_accept_exactly_their_range"),
           "max_container_speed = 0 and real_time_factor = 0 accepted (config and node)"),
    Mutant("finite-number rule accepts NaN and inf", "input checks",
           "and not isinstance(value, (bool, np.bool_)) and math.isfinite(value))",
           "and not isinstance(value, (bool, np.bool_)))",
           (PROPS, "test/test_config.py", "test/test_simulation.py"),
           "validation.is_finite_number without isfinite"),
]


def locate(tree: Path, old: str) -> tuple[Path | None, int]:
    """The one file under tree/sph_ros holding `old`, and how many times it occurs in all."""
    hits, count = [], 0
    for f in sorted((tree / "sph_ros").rglob("*.py")):
        c = f.read_text().count(old)
        if c:
            hits.append(f)
            count += c
    return (hits[0] if len(hits) == 1 else None), count


def copy_tree(dest: Path) -> None:
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", ".hypothesis")
    for name in ("sph_ros", "test", "setup.py", "setup.cfg", "package.xml", "resource", "config"):
        src = ROOT / name
        if src.is_dir():
            shutil.copytree(src, dest / name, ignore=ignore)
        elif src.exists():
            shutil.copy2(src, dest / name)


def run_tests(tree: Path, tests, timeout: float) -> tuple[int, float, str]:
    cache = tempfile.mkdtemp(prefix="numba_cache_")
    env = dict(os.environ, NUMBA_CACHE_DIR=cache, PYTHONPATH=str(tree),
               PYTHONDONTWRITEBYTECODE="1")
    cmd = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider",
           "-W", "ignore", *tests]
    t0 = time.perf_counter()
    try:
        p = subprocess.run(cmd, cwd=tree, env=env, capture_output=True, text=True,
                           timeout=timeout)
        rc, out = p.returncode, p.stdout + p.stderr
    except subprocess.TimeoutExpired:
        rc, out = -1, "timeout"
    finally:
        shutil.rmtree(cache, ignore_errors=True)
    last = [line for line in out.strip().splitlines() if line.strip()]
    return rc, time.perf_counter() - t0, last[-1] if last else ""


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0], epilog=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("-k", action="append", default=[], metavar="TEXT",
                    help="only mutants whose name contains TEXT (repeatable)")
    ap.add_argument("--list", action="store_true", help="list the mutants and exit")
    ap.add_argument("--timeout", type=float, default=900.0, help="seconds per mutant")
    ap.add_argument("--skip-clean", action="store_true",
                    help="do not run the clean tree first")
    ap.add_argument("--markdown", type=Path, help="also write the table to this file")
    args = ap.parse_args(argv)
    chosen = [m for m in MUTANTS if not args.k or any(k.lower() in m.name.lower() for k in args.k)]
    if args.list:
        for m in chosen:
            print(f"{m.area:12s} {m.name:45s} {' '.join(m.tests)}")
        print(f"{len(chosen)} mutants")
        return 0
    rows = []
    with tempfile.TemporaryDirectory(prefix="mutation_") as tmp:
        clean = Path(tmp) / "clean"
        copy_tree(clean)
        if not args.skip_clean:
            union = sorted({t for m in chosen for t in m.tests})
            rc, secs, last = run_tests(clean, union, args.timeout * 2)
            print(f"clean tree: {'passes' if rc == 0 else 'FAILS'} ({secs:.0f} s): {last}",
                  flush=True)
            if rc != 0:
                return 2
        for k, m in enumerate(chosen, 1):
            tree = Path(tmp) / f"m{k}"
            copy_tree(tree)
            path, count = locate(tree, m.old)
            if path is None or count != 1:
                result, secs, last = "STALE", 0.0, f"pattern found {count} times"
            else:
                path.write_text(path.read_text().replace(m.old, m.new))
                rc, secs, last = run_tests(tree, m.tests, args.timeout)
                result = "caught" if rc not in (0, 5) else ("MISSED" if rc == 0 else "NO TESTS")
                if rc == -1:
                    result = "caught (timeout)"
            shutil.rmtree(tree, ignore_errors=True)
            rows.append((m, result, secs, last))
            print(f"[{k}/{len(chosen)}] {result:8s} {m.area:12s} {m.name} ({secs:.0f} s) "
                  f"{last[:90]}", flush=True)
    caught = sum(r[1].startswith("caught") for r in rows)
    lines = ["| area | defect | tests run | result | seconds |", "|---|---|---|---|---|"]
    for m, result, secs, _ in rows:
        tests = ", ".join(f"`{t.replace('test/', '')}`" for t in m.tests)
        lines.append(f"| {m.area} | {m.name}: {m.what} | {tests} | {result} | {secs:.0f} |")
    lines.append("")
    lines.append(f"{caught} of {len(rows)} caught.")
    table = "\n".join(lines)
    print(table)
    if args.markdown:
        args.markdown.write_text(table + "\n")
    return 0 if caught == len(rows) else 1


if __name__ == "__main__":
    sys.exit(main())
