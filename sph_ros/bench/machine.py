"""What a benchmark ran on, recorded next to its numbers (a timing without its machine is noise)."""
from __future__ import annotations

import datetime
import hashlib
import os
import platform
import subprocess
from pathlib import Path


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def _memory_gib() -> float | None:
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemTotal:"):
                return round(int(line.split()[1]) / 2 ** 20, 1)
    except OSError:
        pass
    return None


def _git_revision() -> str:
    root = Path(__file__).resolve().parents[2]
    try:
        rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=root, text=True,
                             capture_output=True, timeout=5).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--", "sph_ros/core"], cwd=root,
                               text=True, capture_output=True, timeout=5).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    # The core is what the numbers measure: say when it differs from the commit.
    return f"{rev}{' + uncommitted core changes' if dirty else ''}" if rev else "unknown"


def core_digest() -> str:
    """Short hash of the core's sources: names the exact code measured, committed or not."""
    core = Path(__file__).resolve().parents[1] / "core"
    h = hashlib.sha1()
    for f in sorted(core.rglob("*.py")):
        h.update(f.relative_to(core).as_posix().encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:10]


def load_average() -> tuple | None:
    try:
        return tuple(round(v, 2) for v in os.getloadavg())
    except OSError:
        return None


def describe() -> dict:
    import numba
    import numpy
    return {
        "date": datetime.datetime.now().astimezone().isoformat(timespec="seconds"),
        "cpu": _cpu_model(),
        "cores": os.cpu_count(),
        "numba_threads": numba.config.NUMBA_NUM_THREADS,
        "memory_gib": _memory_gib(),
        "os": f"{platform.system()} {platform.release()}",
        "python": platform.python_version(),
        "numpy": numpy.__version__,
        "numba": numba.__version__,
        "revision": _git_revision(),
        "core_digest": core_digest(),
        # Other work on the machine slows every timing; the load says how much to trust them.
        "load_average_start": load_average(),
    }


def summary(info: dict) -> str:
    """One line for the head of a report."""
    return (f"{info['cpu']}, {info['cores']} cores ({info['numba_threads']} numba threads), "
            f"{info['memory_gib']} GiB, {info['os']}, Python {info['python']}, numpy "
            f"{info['numpy']}, numba {info['numba']}; sph_ros {info['revision']} (core sources "
            f"{info['core_digest']}); {info['date']}; "
            f"load average at start {info['load_average_start']}, at end "
            f"{info.get('load_average_end')}")
