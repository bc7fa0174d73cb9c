"""`sph_bench peers`: sph_ros's DFSPH against SPlisHSPlasH's on the same dam break, in one run.

For each spacing dx the peer (pysplishsplash, in its own Python: splishsplash_runner.py) runs at
particle radius dx / 2, then sph_ros (`solver="dfsph"`, defaults) at dx, both to the same
simulated time, one after the other so that both see the same machine load, in `rounds`
alternating rounds (peer, sph_ros, peer, sph_ros, ...): a machine whose speed drifts over
minutes then reads in the median ratio of the rounds, not in one pair. Each reports wall
seconds per simulated second with its initialisation excluded (the peer: between its first
and last time-step callbacks; sph_ros: Simulation.advance after a JIT warm-up, its first step
included). Both run with passive OpenMP waiting: on a shared machine a spinning OpenMP team
slows its own code many times over (the peer: 16 s against 103 s per simulated second at
radius 0.01 m, load average 7).

pysplishsplash installs from PyPI into a virtual environment of its own:

    python3 -m venv ~/peers-venv && ~/peers-venv/bin/pip install pysplishsplash numpy
    sph_bench peers --peer-python ~/peers-venv/bin/python

(or set SPH_PEER_PYTHON). Its import needs the system's libGLdispatch.so.0 preloaded, which the
runner does (LD_PRELOAD).
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import time
import warnings
from pathlib import Path

from . import machine, report
from .progress import Progress

RUNNER = Path(__file__).with_name("splishsplash_runner.py")
PRELOAD = "libGLdispatch.so.0"
T_END = 0.62          # s simulated: the collapse and the front's run to the far wall
INSTALL = ("pysplishsplash is not importable by {python}. Install it into a virtual "
           "environment of its own and point sph_bench at it:\n"
           "  python3 -m venv ~/peers-venv && ~/peers-venv/bin/pip install pysplishsplash numpy\n"
           "  sph_bench peers --peer-python ~/peers-venv/bin/python   (or SPH_PEER_PYTHON=...)")

COLUMNS = [("code", "code", ""), ("round", "round", ""), ("dx [m]", "dx", "g"),
           ("particle radius [m]", "radius", "g"), ("particles", "particles", "d"),
           ("viscosity [m^2/s]", "viscosity", "g"),
           ("steps", "steps", "d"),
           ("iterations / step", "iterations", ".2f"),
           ("wall s per simulated s", "wall_s_per_sim_s", ".2f"),
           ("sph_ros / SPlisHSPlasH", "ratio", ".2f"), ("note", "note", "")]


def peer_env() -> dict:
    env = dict(os.environ)
    env["LD_PRELOAD"] = " ".join(v for v in (env.get("LD_PRELOAD", ""), PRELOAD) if v)
    env.setdefault("OMP_WAIT_POLICY", "PASSIVE")
    return env


def peer_available(python: str) -> str | None:
    """None when `python` imports pysplishsplash, else why not."""
    try:
        r = subprocess.run([python, "-c", "import pysplishsplash"], env=peer_env(),
                           capture_output=True, timeout=120)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return f"{python}: {exc}"
    return None if r.returncode == 0 else f"{python}: exit status {r.returncode}"


def run_peer(python: str, dx: float, t_end: float) -> dict:
    r = subprocess.run([python, str(RUNNER), repr(0.5 * dx), repr(t_end)], env=peer_env(),
                       capture_output=True, text=True, timeout=3600)
    # the result line counts even if the peer crashed on its way out after printing it
    lines = [ln for ln in r.stdout.splitlines() if ln.startswith("{")]
    if not lines:
        return {"code": "SPlisHSPlasH", "dx": dx, "radius": 0.5 * dx,
                "note": f"failed (exit {r.returncode}): {r.stderr.strip()[-200:]}"}
    row = json.loads(lines[-1])
    row.update(code=f"SPlisHSPlasH {row.pop('version', '')}".strip(), dx=dx, note="")
    return row


def run_sph_ros(dx: float, t_end: float, coarse_block: int | None = None) -> dict:
    from ..core.simulation import Simulation
    from ..core.solvers.dfsph import DFSPHConvergenceWarning
    Simulation.from_scene("dam_break", dx=dx, solver="dfsph").advance(0.01)   # JIT warm-up
    sim = Simulation.from_scene("dam_break", dx=dx, solver="dfsph")
    if coarse_block is not None:
        sim.solver.coarse_block = coarse_block     # the solves' coarse level in every step
        sim.solver.coarse_in_flow = True
    its = steps = 0
    prog = Progress(f"sph_ros dx = {dx:g} m")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", DFSPHConvergenceWarning)
        t0 = time.perf_counter()
        while sim.time < t_end - 1e-9:
            steps += sim.advance(min(0.02, t_end - sim.time))
            d = sim.diagnostics()
            its += (d["density_iterations_mean"] + d["divergence_iterations_mean"]) * d["substeps"]
            prog.update(sim.time / t_end)
        wall = time.perf_counter() - t0
    failed = [w for w in caught if issubclass(w.category, DFSPHConvergenceWarning)]
    code = "sph_ros dfsph" + ("" if coarse_block is None else f", coarse level {coarse_block}")
    return {"code": code, "dx": dx, "radius": 0.5 * dx, "particles": sim.n,
            "viscosity": sim.config.viscosity,
            "steps": steps, "sim_s": sim.time, "wall_s": wall, "iterations": its / max(steps, 1),
            "wall_s_per_sim_s": wall / sim.time,
            "note": f"{len(failed)} DFSPHConvergenceWarning" if failed else ""}


def _median(values):
    v = sorted(values)
    k = len(v) // 2
    return v[k] if len(v) % 2 else 0.5 * (v[k - 1] + v[k])


def _median_rows(runs: list[dict]) -> list[dict]:
    """One row per code: the median wall time over its rounds, and the median of the rounds'
    ratios (each sph_ros run against the peer run of its own round)."""
    out = []
    for code in dict.fromkeys(r["code"] for r in runs):
        mine = [r for r in runs if r["code"] == code and r.get("wall_s_per_sim_s")]
        if not mine:
            continue
        row = {k: mine[0][k] for k in ("code", "dx", "radius", "particles") if k in mine[0]}
        row["round"] = f"median of {len(mine)}"
        row["wall_s_per_sim_s"] = _median([r["wall_s_per_sim_s"] for r in mine])
        ratios = [r["ratio"] for r in mine if "ratio" in r]
        if ratios:
            row["ratio"] = _median(ratios)
        row["note"] = ""
        out.append(row)
    return out


def main(quick: bool, out: Path, dxs=None, peer_python: str | None = None,
         t_end: float = T_END, coarse_block: int = 0, rounds: int = 1) -> int:
    python = peer_python or os.environ.get("SPH_PEER_PYTHON") or sys.executable
    why = peer_available(python)
    if why:
        print(INSTALL.format(python=python) + f"\n({why})", file=sys.stderr)
        return 2
    dxs = dxs or ((0.02,) if quick else (0.02, 0.01))
    info = machine.describe()
    rows = []
    for dx in dxs:
        runs = []
        for k in range(1, rounds + 1):
            Progress("peers").done(f"round {k}/{rounds}: SPlisHSPlasH, radius {0.5 * dx:g} m ...")
            peer = run_peer(python, dx, t_end)
            Progress("peers").done(f"round {k}/{rounds}: sph_ros, dx {dx:g} m ...")
            ours = [run_sph_ros(dx, t_end)]
            if coarse_block > 0:
                ours.append(run_sph_ros(dx, t_end, coarse_block))
            for row in ours:
                if peer.get("wall_s_per_sim_s"):
                    row["ratio"] = row["wall_s_per_sim_s"] / peer["wall_s_per_sim_s"]
            for row in (peer, *ours):
                row["round"] = str(k)
            runs += [peer, *ours]
        rows += runs
        if rounds > 1:
            rows += _median_rows(runs)
    info["load_average_end"] = machine.load_average()
    md = [f"## Peers: dam break against SPlisHSPlasH ({t_end:g} s simulated)", "",
          f"Machine: {machine.summary(info)}", "",
          "1 m x 2 m column, DFSPH both, density and divergence tolerances 0.1 %, matched "
          "spacing (SPlisHSPlasH particle radius = dx / 2), run one after the other in "
          f"{rounds} alternating round(s); wall time without initialisation; passive OpenMP "
          "waiting for both. The median row's ratio is the median of the rounds' ratios.", "",
          report.table(rows, COLUMNS), ""]
    text = "\n".join(md)
    print(text)
    report.write(out, "peers", text, {"machine": info, "rows": rows})
    return 0
