"""Where a DFSPH (or WCSPH) step's time goes: the dam break at dx, every numba pass timed.

    python tools/dfsph_profile.py --dx 0.02 --duration 0.62 [--out docs/results]
    python tools/dfsph_profile.py --solver wcsph --dx 0.01118 --duration 0.05   # 16 000 particles

Each compiled pass that the core calls from Python (module-level numba functions and the
kernel-specialised ones) is wrapped in a wall-clock timer; what is left is the Python of the
step (control flow, array bookkeeping) plus the timers' own cost, about 0.5 us a call. cProfile
cannot split a step this way: a numba call is charged to its Python caller. A warm-up run
compiles (or loads) everything first. With --out the table goes to DIR/SOLVER_profile.md (and
.json) under a line naming the machine, the revision and the load.
"""
from __future__ import annotations

import argparse
import collections
import importlib
import time
from pathlib import Path

import numba

from sph_ros.bench import machine, report
from sph_ros.bench.progress import Progress
from sph_ros.core import kernels
from sph_ros.core.simulation import Simulation

# the modules whose Python calls numba passes; a jitted pass calling another jitted one
# resolves it at compile time, so wrapping these names changes no compiled code
CALLERS = ["sph_ros.core.solvers.dfsph.solver", "sph_ros.core.solvers.dfsph.cg",
           "sph_ros.core.solvers.coarse", "sph_ros.core.fluid", "sph_ros.core.neighbours",
           "sph_ros.core.simulation", "sph_ros.core.particles", "sph_ros.core.solvers.wcsph"]


def instrument(totals: dict, calls: collections.Counter) -> None:
    def timed(name, f):
        def call(*args):
            t = time.perf_counter()
            out = f(*args)
            totals[name] += time.perf_counter() - t
            calls[name] += 1
            return out
        return call

    done = {}
    for m in CALLERS:
        mod = importlib.import_module(m)
        for attr, value in list(vars(mod).items()):
            if isinstance(value, numba.core.registry.CPUDispatcher):
                if id(value) not in done:
                    done[id(value)] = timed(f"{value.py_func.__module__.rsplit('.', 1)[-1]}."
                                            f"{attr}", value)
                setattr(mod, attr, done[id(value)])
            elif isinstance(value, kernels.specialise) and id(value) not in done:
                done[id(value)] = value
                factory = value._factory

                def made(*key, factory=factory, attr=attr):
                    f = factory(*key)
                    return timed(f"{attr}{list(key)}", f) if isinstance(
                        f, numba.core.registry.CPUDispatcher) else f
                for key, f in list(value._variants.items()):     # compiled by the warm-up
                    if isinstance(f, numba.core.registry.CPUDispatcher):
                        value._variants[key] = timed(f"{attr}{list(key)}", f)
                value._factory = made


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dx", type=float, default=0.02, help="particle spacing [m] (0.02)")
    ap.add_argument("--duration", type=float, default=0.62,
                    help="simulated seconds from the release of the column (0.62)")
    ap.add_argument("--top", type=int, default=16, help="rows of the table (16)")
    ap.add_argument("--solver", choices=("dfsph", "wcsph"), default="dfsph", help="(dfsph)")
    ap.add_argument("--out", type=Path, help="also write SOLVER_profile.md/.json into this folder")
    a = ap.parse_args(argv)
    info = machine.describe()
    Simulation.from_scene("dam_break", dx=a.dx, solver=a.solver).advance(0.01)   # JIT warm-up
    totals, calls = collections.defaultdict(float), collections.Counter()
    instrument(totals, calls)
    sim = Simulation.from_scene("dam_break", dx=a.dx, solver=a.solver)
    steps = its = 0
    prog = Progress(f"dam break dx = {a.dx:g} m")
    t0 = time.perf_counter()
    while sim.time < a.duration - 1e-9:
        k = sim.advance(min(0.02, a.duration - sim.time))
        d = sim.diagnostics()
        its += (d.get("density_iterations_mean", 0) + d.get("divergence_iterations_mean", 0)) * k
        steps += k
        prog.update(sim.time / a.duration)
    wall = time.perf_counter() - t0
    info["load_average_end"] = machine.load_average()
    ranked = sorted(totals.items(), key=lambda kv: -kv[1])
    rows = [{"pass": f"`{name}`", "calls": calls[name], "us_per_call": 1e6 * t / calls[name],
             "ms_per_step": 1e3 * t / steps, "share": 100 * t / wall}
            for name, t in ranked[:a.top]]
    rest = sum(t for _, t in ranked[a.top:])
    python = wall - sum(totals.values())
    rows.append({"pass": "other passes", "ms_per_step": 1e3 * rest / steps,
                 "share": 100 * rest / wall})
    rows.append({"pass": "Python of the step, timers", "ms_per_step": 1e3 * python / steps,
                 "share": 100 * python / wall})
    head = (f"dam break dx = {a.dx:g} m: {sim.n} particles, {steps} steps in {sim.time:.2f} s "
            f"simulated, {wall / sim.time:.2f} s wall per simulated s, "
            f"{1e3 * wall / steps:.2f} ms per step (timers included)")
    table = report.table(rows, [("pass", "pass", ""), ("calls", "calls", "d"),
                                ("us per call", "us_per_call", ".1f"),
                                ("ms per step", "ms_per_step", ".3f"), ("share [%]", "share", ".0f")])
    print(head + "\n\n" + table)
    if a.out is not None:
        flag = "" if a.solver == "dfsph" else f"--solver {a.solver} "
        its_note = (f", {its / steps:.2f} solver iterations a step. Every numba call from "
                    "Python timed per call (the compiled solve is one call)" if a.solver == "dfsph"
                    else ". Every numba call from Python timed per call")
        md = (f"## Where a {a.solver.upper()} step goes (`python tools/dfsph_profile.py {flag}"
              f"--dx {a.dx:g} --duration {a.duration:g}`)\n\nMachine: {machine.summary(info)}"
              f"\n\n{head}{its_note}.\n\n" + table)
        for path in report.write(a.out, f"{a.solver}_profile", md,
                                 {"machine": info, "steps": steps, "sim_s": sim.time,
                                  "wall_s": wall, "particles": sim.n,
                                  "iterations_per_step": its / steps, "rows": rows}):
            print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
