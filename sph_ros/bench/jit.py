"""JIT compile time, cold and with numba's cache warm.

`cold_and_warm` runs this module as a fresh Python process twice with NUMBA_CACHE_DIR pointed at
a new empty directory: the first process compiles everything and writes the cache (cold), the
second loads it (warm). Each process times: importing the core, building the dam break
(dx = 0.02 m, with the given solver; this runs the first density and force passes) and its first
frame (1/60 s), and then reports the steady ms/step for comparison.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

FRAME = 1.0 / 60.0


def probe(dx: float, solver: str) -> dict:
    t0 = time.perf_counter()
    from sph_ros.core import Simulation
    t1 = time.perf_counter()
    sim = Simulation.from_scene("dam_break", dx=dx, solver=solver)
    t2 = time.perf_counter()
    sim.advance(FRAME)
    t3 = time.perf_counter()
    steps = sim.advance(0.02)
    t4 = time.perf_counter()
    return {"import_s": t1 - t0, "build_s": t2 - t1, "first_frame_s": t3 - t2,
            "to_first_frame_s": t3 - t0, "steady_ms_per_step": (t4 - t3) * 1e3 / steps,
            "particles": sim.n}


def cold_and_warm(solver: str, dx: float = 0.02, timeout: float = 600.0) -> dict:
    with tempfile.TemporaryDirectory(prefix="sph_bench_numba_") as cache:
        # the child must import this very package, installed or not
        root = str(Path(__file__).resolve().parents[2])
        path = os.pathsep.join(p for p in (root, os.environ.get("PYTHONPATH")) if p)
        env = dict(os.environ, NUMBA_CACHE_DIR=cache, PYTHONPATH=path)
        out = {}
        for which in ("cold", "warm"):
            proc = subprocess.run([sys.executable, "-m", "sph_ros.bench.jit", str(dx), solver],
                                  env=env, capture_output=True, text=True, timeout=timeout)
            if proc.returncode != 0:
                out[which] = {"error": proc.stderr.strip().splitlines()[-1:]}
                continue
            out[which] = json.loads(proc.stdout.strip().splitlines()[-1])
        return out


if __name__ == "__main__":
    print(json.dumps(probe(float(sys.argv[1]), sys.argv[2])))
