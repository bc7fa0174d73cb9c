"""Whether two revisions of the core step the same states bit for bit.

    PYTHONPATH=/path/to/revision_a python tools/bit_identity.py dump a.npz
    PYTHONPATH=/path/to/revision_b python tools/bit_identity.py dump b.npz
    python tools/bit_identity.py compare a.npz b.npz

`dump` runs the body scenes and the dam break with both solvers for a fixed number of sub-steps
(and the floating box again in a container carried sideways and turned, the paddle under a
command of its own halfway) and saves every particle array, every body's state and wrench, and the diagnostics' numbers
(the step's wall time left out) after each sub-step; `compare` checks each with
np.array_equal and lists what differs. Dump each revision twice and compare the second dumps:
the first run after numba recompiles a changed module can differ in the last bits from the
runs that load its cache.
"""
from __future__ import annotations

import argparse
import sys

import numpy as np

SCENES = ("floating_box", "paddle", "dam_break_obstacle", "dam_break")
SOLVERS = ("wcsph", "dfsph")
DX = 0.04
STEPS = 40


def _record(sim, out: dict, key: str) -> None:
    for name in ("positions", "velocities", "densities", "pressures"):
        out.setdefault(f"{key}/{name}", []).append(getattr(sim, name))
    for name in sim.bodies:
        st = sim.body_state(name)
        out.setdefault(f"{key}/body/{name}", []).append(np.array(
            [*st.position, st.angle, *st.velocity, st.angular_velocity, *st.force, st.torque,
             *sim.body_wrench(name)]))
        out.setdefault(f"{key}/outline/{name}", []).append(sim.body_outline(name))
    d = sim.diagnostics()
    numbers = sorted(k for k, v in d.items() if k != "step_ms"
                     and isinstance(v, (int, float, np.floating, np.integer)))
    out.setdefault(f"{key}/diagnostics", []).append(np.array([float(d[k]) for k in numbers]))
    out[f"{key}/diagnostic_names"] = [np.array(numbers)]


def dump(path: str, solvers=SOLVERS) -> None:
    import sph_ros
    from sph_ros.core import Simulation
    print(f"sph_ros from {sph_ros.__file__}")
    out: dict = {}
    for scene in SCENES + ("floating_box/moving",):
        for solver in solvers:
            key = f"{scene}/{solver}"
            sim = Simulation.from_scene(scene.split("/")[0], dx=DX, solver=solver)
            if scene.endswith("/moving"):
                sim.set_container_motion((0.5, 0.0), 0.3)
            for k in range(STEPS):
                if scene == "paddle" and k == STEPS // 2:
                    sim.set_body_motion("paddle", (-0.3, 0.1), 0.5)
                sim.step()
                _record(sim, out, key)
            sim.advance(0.02)        # the advance() clock with its split last steps
            _record(sim, out, key)
            print(f"{key}: {sim.n} particles, {sim.steps} sub-steps, t = {sim.time:.6g} s",
                  flush=True)
    np.savez_compressed(path, **{k: np.array(v) for k, v in out.items()})


def compare(a: str, b: str) -> int:
    A, B = np.load(a), np.load(b)
    differ = sorted(k for k in set(A.files) | set(B.files)
                    if k not in A.files or k not in B.files or not np.array_equal(A[k], B[k]))
    same = len(set(A.files) & set(B.files)) - len([k for k in differ if k in A.files
                                                    and k in B.files])
    print(f"{same} arrays bit-identical, {len(differ)} differ" + (":" if differ else ""))
    for k in differ:
        print("  ", k)
    return 1 if differ else 0


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="command", required=True)
    d = sub.add_parser("dump", help="run the scenes, save their states")
    d.add_argument("out")
    # a shared pass (the pressure pass) can round differently in a process that ran the other
    # solver first and after a recompile: where only one solver's code changed, compare it alone
    d.add_argument("--solver", choices=SOLVERS, action="append",
                   help="only this solver (repeatable; default: both, in one process)")
    c = sub.add_parser("compare", help="compare two dumps with np.array_equal")
    c.add_argument("a")
    c.add_argument("b")
    opts = p.parse_args(argv)
    if opts.command == "dump":
        dump(opts.out, tuple(opts.solver or SOLVERS))
        return 0
    return compare(opts.a, opts.b)


if __name__ == "__main__":
    sys.exit(main())
