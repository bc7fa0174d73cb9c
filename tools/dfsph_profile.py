"""Where a DFSPH step's time goes: the dam break at dx, every numba pass timed per call.

    python tools/dfsph_profile.py --dx 0.02 --duration 0.62

Each compiled pass that the core calls from Python (module-level numba functions and the
kernel-specialised ones) is wrapped in a wall-clock timer; what is left is the Python of the
step (control flow, array bookkeeping) plus the timers' own cost, about 0.5 us a call. cProfile
cannot split a step this way: a numba call is charged to its Python caller. A warm-up run
compiles (or loads) everything first.
"""
from __future__ import annotations

import argparse
import collections
import importlib
import time

import numba

from sph_ros.bench.progress import Progress
from sph_ros.core import kernels
from sph_ros.core.simulation import Simulation

# the modules whose Python calls numba passes; a jitted pass calling another jitted one
# resolves it at compile time, so wrapping these names changes no compiled code
CALLERS = ["sph_ros.core.solvers.dfsph.solver", "sph_ros.core.solvers.dfsph.cg",
           "sph_ros.core.solvers.coarse", "sph_ros.core.fluid", "sph_ros.core.neighbours",
           "sph_ros.core.simulation", "sph_ros.core.particles"]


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
    a = ap.parse_args(argv)
    Simulation.from_scene("dam_break", dx=a.dx, solver="dfsph").advance(0.01)   # JIT warm-up
    totals, calls = collections.defaultdict(float), collections.Counter()
    instrument(totals, calls)
    sim = Simulation.from_scene("dam_break", dx=a.dx, solver="dfsph")
    steps = 0
    prog = Progress(f"dam break dx = {a.dx:g} m")
    t0 = time.perf_counter()
    while sim.time < a.duration - 1e-9:
        steps += sim.advance(min(0.02, a.duration - sim.time))
        prog.update(sim.time / a.duration)
    wall = time.perf_counter() - t0
    print(f"dam break dx = {a.dx:g} m: {sim.n} particles, {steps} steps in {sim.time:.2f} s "
          f"simulated, {wall / sim.time:.2f} s wall per simulated s, "
          f"{1e3 * wall / steps:.2f} ms per step (timers included)\n")
    print("| pass | calls | us per call | ms per step | share |\n|---|---|---|---|---|")
    ranked = sorted(totals.items(), key=lambda kv: -kv[1])
    for name, t in ranked[:a.top]:
        print(f"| `{name}` | {calls[name]} | {1e6 * t / calls[name]:.1f} | "
              f"{1e3 * t / steps:.3f} | {100 * t / wall:.0f} % |")
    rest = sum(t for _, t in ranked[a.top:])
    python = wall - sum(totals.values())
    print(f"| other passes | | | {1e3 * rest / steps:.3f} | {100 * rest / wall:.0f} % |")
    print(f"| Python of the step, timers | | | {1e3 * python / steps:.3f} | "
          f"{100 * python / wall:.0f} % |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
