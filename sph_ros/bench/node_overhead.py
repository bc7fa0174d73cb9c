"""The node's per-frame cost beyond stepping: building the PointCloud2 and logging to rerun.

Both bridge modules import ROS / rerun, so they are imported here lazily; when one is missing
(or its interface is not the one below) the row says why instead of failing the benchmark.
Interfaces used: sph_ros.bridge.pointcloud.cloud_from_simulation(header, sim) and
sph_ros.bridge.rerun_log.RerunLog("save:PATH", rate).log(sim, values, force=True).
"""
from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np


def _median_ms(fn, repeats: int) -> float:
    """Median of `repeats` timed calls [ms] (the median ignores one-off stalls of a busy box)."""
    times = []
    for _ in range(repeats):
        tic = time.perf_counter()
        fn()
        times.append((time.perf_counter() - tic) * 1e3)
    return float(np.median(times))


def measure(sim, frame_step_ms: float, repeats: int = 20) -> list[dict]:
    """Rows {what, ms, fraction}: the cost per frame and its ratio to `frame_step_ms`, the
    stepping time of one frame (ms/step x sub-steps per frame)."""
    rows = []
    try:
        from std_msgs.msg import Header

        from sph_ros.bridge.pointcloud import cloud_from_simulation
        header = Header(frame_id="map")
        cloud_from_simulation(header, sim)                      # first call imports/allocates
        ms = _median_ms(lambda: cloud_from_simulation(header, sim), repeats)
        rows.append({"what": "PointCloud2 build (cloud_from_simulation)", "ms": ms,
                     "fraction": ms / frame_step_ms, "note": ""})
    except (ImportError, AttributeError, TypeError) as exc:
        rows.append({"what": "PointCloud2 build", "ms": None, "fraction": None,
                     "note": f"not measured: {type(exc).__name__}: {exc}"})
    try:
        from sph_ros.bridge.rerun_log import RerunLog
        with tempfile.TemporaryDirectory() as tmp:
            log = RerunLog(f"save:{Path(tmp) / 'bench.rrd'}", rate=1e6)
            values = sim.diagnostics()
            log.log(sim, values, force=True)
            ms = _median_ms(lambda: log.log(sim, values, force=True), repeats)
            tic = time.perf_counter()
            log.close()                                          # flush: what the calls queued
            flush_ms = (time.perf_counter() - tic) * 1e3 / (repeats + 1)
        rows.append({"what": "rerun log call (RerunLog.log, save sink)", "ms": ms,
                     "fraction": ms / frame_step_ms,
                     "note": f"+ {flush_ms:.2f} ms/frame finishing in rerun's writer thread"})
    except (ImportError, AttributeError, TypeError) as exc:
        rows.append({"what": "rerun log", "ms": None, "fraction": None,
                     "note": f"not measured: {type(exc).__name__}: {exc}"})
    return rows
