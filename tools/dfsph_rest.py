#!/usr/bin/env python3
"""A DFSPH tank at rest, sampled at every step: iterations per step, ms/step, floor pressure.

    python tools/dfsph_rest.py --n 16000 --duration 1.0          # sph_bench throughput's tank
    python tools/dfsph_rest.py --dx 0.02 --duration 3.0          # 2 m x 1 m, 1 m deep
    python tools/dfsph_rest.py --dx 0.02 --set coarse_block=0 --config divergence_horizon=True

Floor pressure is gauges.floor_pressure (p + rho0 g y over the bottom layer) against rho0 g D,
D = n dx^2 / width, at every step of the last `--last` seconds; iterations and ms/step over the
steps after the first `--skip` seconds. Prints one line of key=value.
"""
from __future__ import annotations

import argparse
import ast
import time

import numpy as np

from sph_ros.bench import gauges
from sph_ros.bench.throughput import tank
from sph_ros.core import Simulation


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, help="throughput tank of about n particles (dx 0.01 m)")
    ap.add_argument("--dx", type=float, help="2 m x 1 m tank, 1 m deep, at this dx")
    ap.add_argument("--duration", type=float, default=3.0)
    ap.add_argument("--last", type=float, default=0.5)
    ap.add_argument("--skip", type=float, default=0.0)
    ap.add_argument("--config", action="append", default=[], help="SimConfig key=value")
    ap.add_argument("--set", action="append", default=[], help="sim.solver attribute key=value")
    args = ap.parse_args(argv)
    config = {k: ast.literal_eval(v) for k, v in (c.split("=", 1) for c in args.config)}
    if args.n:
        sim = tank(args.n, "dfsph", **config)
    else:
        sim = Simulation.from_scene("tank", dx=args.dx, solver="dfsph", depth=1.0, width=2.0,
                                    height=1.5, **config)
    for s in args.set:
        k, v = s.split("=", 1)
        setattr(sim.solver, k, ast.literal_eval(v))
    cfg = sim.config
    width = sim.container[0]
    D = sim.n * cfg.dx ** 2 / width
    ref = cfg.rest_density * cfg.gravity * D
    sim.step()                                            # JIT
    rho, div, ms, ratio, derr, speed, rms = [], [], [], [], [], [], []
    failed = 0
    while sim.time < args.duration - 1e-9:
        t0 = time.perf_counter()
        sim.step()
        wall = time.perf_counter() - t0
        d = sim.diagnostics()
        failed += d["nonconverged_solves"]
        derr.append(d["density_error_mean"])
        if sim.time >= args.skip:
            rho.append(d["density_iterations"])
            div.append(d["divergence_iterations"])
            ms.append(wall * 1e3)
        if sim.time > args.duration - args.last:
            ratio.append(gauges.floor_pressure(sim.positions, sim.pressures, cfg.rest_density,
                                               cfg.gravity, cfg.dx) / ref)
            speed.append(d["max_speed"])
            v = np.linalg.norm(sim.velocities, axis=1)
            rms.append(float(np.sqrt(np.mean(v * v))))
    r = np.array(ratio)
    print(f"n={sim.n} dx={cfg.dx:g} steps={sim.steps} t={sim.time:.3f} "
          f"dens_it_mean={np.mean(rho):.2f} dens_it_max={max(rho)} "
          f"div_it_mean={np.mean(div):.2f} div_it_max={max(div)} "
          f"ms_step_median={np.median(ms):.1f} ms_step_mean={np.mean(ms):.1f} "
          f"floor_min={r.min():.4f} floor_max={r.max():.4f} floor_mean={r.mean():.4f} "
          f"max_speed_last={max(speed):.4f} rms_speed_last={max(rms):.4f} max_density_err={max(derr):.2e} "
          f"nonconverged={failed}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
