#!/usr/bin/env python3
"""What one numba parallel region costs on this machine, against the same loop serial.

    python tools/region_cost.py                # 5 000 elements, numba's threading layer
    python tools/region_cost.py --n 20000 --rounds 5

A DFSPH step starts a few dozen parallel regions (every pair pass, and one or two an iteration
in the solves); this bounds what merging them can save. Three timings per round, in microseconds:
a call into a jitted function whose loop is a prange, a call into the same loop serial, and one
prange region inside a jitted function that starts many of them (no call cost).
"""
from __future__ import annotations

import argparse
import time

import numba as nb
import numpy as np

from sph_ros.core import numba_config  # noqa: F401  (the project's threading layer choice)


@nb.njit(parallel=True)
def _parallel(a, out):
    for i in nb.prange(a.shape[0]):
        out[i] = a[i] * 1.0001


@nb.njit
def _serial(a, out):
    for i in range(a.shape[0]):
        out[i] = a[i] * 1.0001


@nb.njit(parallel=True)
def _regions(a, out, k):
    for _ in range(k):
        for i in nb.prange(a.shape[0]):
            out[i] = a[i] * 1.0001


def _per_call(f, calls: int) -> float:
    t0 = time.perf_counter()
    for _ in range(calls):
        f()
    return (time.perf_counter() - t0) / calls


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=5000, help="loop length (particles)")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--calls", type=int, default=2000, help="calls timed per row and round")
    args = ap.parse_args(argv)
    a = np.random.default_rng(0).random(args.n)
    out = np.empty_like(a)
    _parallel(a, out), _serial(a, out), _regions(a, out, 2)       # compile
    inner = 100
    print(f"threading layer {nb.threading_layer()}, {nb.get_num_threads()} threads, "
          f"n = {args.n}")
    print("| round | parallel call [us] | serial call [us] | region inside a call [us] |")
    print("|---|---|---|---|")
    for r in range(1, args.rounds + 1):
        par = _per_call(lambda: _parallel(a, out), args.calls)
        ser = _per_call(lambda: _serial(a, out), args.calls)
        reg = _per_call(lambda: _regions(a, out, inner), max(1, args.calls // inner)) / inner
        print(f"| {r} | {par * 1e6:.2f} | {ser * 1e6:.2f} | {reg * 1e6:.2f} |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
