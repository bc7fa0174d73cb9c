"""Two revisions of the core timed on the same run, interleaved (A B A B ...): the DFSPH dam break
over its first 0.62 s (as `sph_bench peers` runs sph_ros) and the WCSPH dam break's
particle-steps per second at about 16 000 particles (as `sph_bench throughput` times it).

    python tools/ab_speed.py --a /path/to/revision_a --b /path/to/revision_b \
        [--case dfsph:0.02] [--case dfsph:0.01] [--case wcsph:16000] [--rounds 2]

Each run is a fresh process with PYTHONPATH set to the revision's checkout (its numba cache
is its own: a warm-up run compiles or loads first). On a machine whose speed drifts over
minutes, only ratios within a round mean much; the table prints every run.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys

DFSPH = """
import json, sys, time
from sph_ros.bench.peers import run_sph_ros
r = run_sph_ros({dx}, 0.62)
print("RESULT " + json.dumps({{"steps": r["steps"], "iterations": r["iterations"],
      "particles": r["particles"], "value": r["wall_s_per_sim_s"], "note": r["note"]}}))
"""

WCSPH = """
import json
from sph_ros.bench.throughput import dam_break, time_steps
sim = dam_break({n}, "wcsph")
r = time_steps(sim, "wcsph dam break", 2.0)
print("RESULT " + json.dumps({{"steps": sim.steps, "iterations": 0, "particles": sim.n,
      "value": r["particle_steps_per_s"], "note": r["note"]}}))
"""


def run(path: str, case: str) -> dict:
    solver, arg = case.split(":")
    code = DFSPH.format(dx=float(arg)) if solver == "dfsph" else WCSPH.format(n=int(arg))
    env = dict(os.environ, PYTHONPATH=os.path.abspath(path))
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=True).stdout
    line = next(s for s in out.splitlines() if s.startswith("RESULT "))
    return json.loads(line[len("RESULT "):])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--a", required=True, help="checkout of revision A (the reference)")
    ap.add_argument("--b", required=True, help="checkout of revision B")
    ap.add_argument("--case", action="append",
                    help="dfsph:DX (wall s per simulated s over 0.62 s) or wcsph:N "
                         "(particle-steps/s); repeatable (default: dfsph:0.02)")
    ap.add_argument("--rounds", type=int, default=2, help="A B rounds per case (2)")
    a = ap.parse_args(argv)
    cases = a.case or ["dfsph:0.02"]
    print("| case | round | revision | particles | steps | iterations / step | value | B / A | "
          "note |\n|---|---|---|---|---|---|---|---|---|", flush=True)
    for case in cases:
        unit = "wall s per simulated s" if case.startswith("dfsph") else "particle-steps/s"
        for k in range(a.rounds):
            ra = run(a.a, case)
            rb = run(a.b, case)
            for name, r in (("A", ra), ("B", rb)):
                ratio = f"{rb['value'] / ra['value']:.3f}" if name == "B" else ""
                print(f"| {case} ({unit}) | {k + 1} | {name} | {r['particles']} | {r['steps']} | "
                      f"{r['iterations']:.3f} | {r['value']:.4g} | {ratio} | {r['note']} |",
                      flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
