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


def measure(sim, repeats: int = 20) -> dict:
    """{"cloud_ms", "rerun_ms", "rerun_flush_ms", "note"}: per-frame costs of one state [ms],
    None where not measured (with the reason in note)."""
    out = {"cloud_ms": None, "rerun_ms": None, "rerun_flush_ms": None, "note": ""}
    notes = []
    try:
        from std_msgs.msg import Header

        from sph_ros.bridge.pointcloud import cloud_from_simulation
        header = Header(frame_id="map")
        cloud_from_simulation(header, sim)                      # first call imports/allocates
        out["cloud_ms"] = _median_ms(lambda: cloud_from_simulation(header, sim), repeats)
    except (ImportError, AttributeError, TypeError) as exc:
        notes.append(f"PointCloud2 not measured: {type(exc).__name__}: {exc}")
    try:
        from sph_ros.bridge.rerun_log import RerunLog
        with tempfile.TemporaryDirectory() as tmp:
            log = RerunLog(f"save:{Path(tmp) / 'bench.rrd'}", rate=1e6)
            values = sim.diagnostics()
            log.log(sim, values, force=True)
            out["rerun_ms"] = _median_ms(lambda: log.log(sim, values, force=True), repeats)
            tic = time.perf_counter()
            log.close()              # what the calls queued for rerun's writer thread
            out["rerun_flush_ms"] = (time.perf_counter() - tic) * 1e3 / (repeats + 1)
    except (ImportError, AttributeError, TypeError) as exc:
        notes.append(f"rerun not measured: {type(exc).__name__}: {exc}")
    out["note"] = "; ".join(notes)
    return out


def node_dx(default: float = 0.05) -> float:
    """The node's default particle spacing, if the bridge is there to say it."""
    try:
        from sph_ros.bridge.parameters import NODE_DX
        return float(NODE_DX)
    except ImportError:
        return default
