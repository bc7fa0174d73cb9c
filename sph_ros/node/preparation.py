"""Making a simulation ready off the executor thread.

Building a scene and running its first frame is where numba loads its kernels from the cache
(about a second) or, without a usable cache (the first start after an install, a solver or
kernel not run before), compiles them: measured at 10-30 s on 2 cores shared with other runs,
over a minute at load 9. So that work runs on a worker thread. At start the node waits for it,
saying what it is doing, and a signal stops the wait at once (the worker is abandoned with the
process). On ~/reset the executor goes on running frames and answering calls, and the frame
loop swaps the new simulation in once it is ready.

A compile in a thread of the node's own process would share its interpreter lock with the
frames, which then stall for up to a second and more (measured: 0.3-1.8 s gaps between clouds
while DFSPH compiled beside a running WCSPH). So a rebuild that needs kernels this process has
not run yet first builds the scene in a child process, which compiles them into numba's cache,
and then builds it here, loading them from there. The child only speeds things up: whatever it
did, the build here is the one that counts.
"""
from __future__ import annotations

import copy
import dataclasses
import json
import os
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Callable, Mapping

from rclpy.executors import ExternalShutdownException

from sph_ros.bridge.body_parameters import declared_bodies
from sph_ros.bridge.parameters import SIM_FIELDS
from sph_ros.core import Simulation, SimulationDiverged, scene_parameters
from sph_ros.core.scenes import BODY_SCENES

# After LOADING_S the node says it is compiling, then every PROGRESS_S how long so far.
LOADING_S = 3.0
PROGRESS_S = 10.0
COMPILE_ESTIMATE = "about 30 s on 2 cores, longer on a busy machine"
PREPARE_THREAD = "sph_prepare"
POLL_S = 0.05   # how often a waiting thread looks for a signal


def scene_arguments(values: Mapping[str, object]) -> tuple[str, dict]:
    """(scene, keywords for Simulation.from_scene) from parameter values, the declared bodies
    among them (`bodies`: mappings of BodySpec fields); ValueError if the container size names
    a side the scene does not have, or a body is not allowed."""
    scene = values["scene"]
    kwargs = {name: values[name] for name in SIM_FIELDS}
    scene_params = scene_parameters(scene)
    for key in ("width", "height"):
        value = values[f"container_{key}"]
        if value > 0.0:
            if key not in scene_params:
                raise ValueError(f"scene {scene!r} has no container {key} to set")
            kwargs[key] = value
    # the bodies' poses are in the container frame, whose pivot is the floor's centre
    width = kwargs.get("width", scene_params.get("width", 0.0))
    kwargs["bodies"] = [dataclasses.asdict(b) for b in declared_bodies(values, width)]
    return scene, kwargs


def build_simulation(values: Mapping[str, object]) -> Simulation:
    """A fresh simulation from parameter values (ValueError if they do not build a scene)."""
    scene, kwargs = scene_arguments(values)
    try:
        return Simulation.from_scene(scene, **kwargs)
    except ValueError as e:
        if not kwargs["bodies"]:
            raise
        raise ValueError(f"{e} (the core's coordinates start at the container's lower left "
                         "corner; a body.NAME.pose at its floor's centre)") from None


def warm_up(sim: Simulation, frame_step: float) -> None:
    """One frame and the diagnostics of a copy of `sim`: what the node runs every frame and
    every second, so that its first frame and its first status compile nothing (the status
    runs a pass of its own: WCSPH's wall forces)."""
    trial = copy.deepcopy(sim)
    trial.advance(frame_step)
    trial.diagnostics()


def kernels_of(values: Mapping[str, object]) -> tuple:
    """What decides which compiled passes a simulation runs: its solver, its kernel and
    whether it has bodies (declared, or the scene's own)."""
    return (values["solver"], values["kernel"],
            bool(values.get("bodies")) or values["scene"] in BODY_SCENES)


def kernels_loaded(key: tuple) -> set:
    """The kernels_of keys whose passes a simulation of `key` has run: with bodies, those
    without them too."""
    solver, kernel, _ = key
    return {key, (solver, kernel, False)}


# Builds the scene and warms it up (as warm_up does), so numba compiles and caches what it
# needs; a build that fails says why on stderr and exits 3.
_COMPILE = """
import copy, json, sys
from sph_ros.core import Simulation
job = json.load(sys.stdin)
try:
    sim = Simulation.from_scene(job["scene"], **job["kwargs"])
except ValueError as e:
    print(e, file=sys.stderr)
    sys.exit(3)
trial = copy.deepcopy(sim)
trial.advance(job["frame_step"])
trial.diagnostics()
"""
_PACKAGE_ROOT = str(Path(__file__).resolve().parents[2])   # where `import sph_ros` finds this


class CompileChild:
    """The compile of a scene's kernels in a child process (see the module's docstring)."""

    def __init__(self, values: Mapping[str, object], frame_step: float):
        scene, kwargs = scene_arguments(values)
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [_PACKAGE_ROOT,
                                                          env.get("PYTHONPATH")]))
        self.proc = subprocess.Popen([sys.executable, "-c", _COMPILE], env=env,
                                     stdin=subprocess.PIPE, stdout=subprocess.DEVNULL,
                                     stderr=subprocess.PIPE, text=True)
        self.job = json.dumps({"scene": scene, "kwargs": kwargs, "frame_step": frame_step})

    def refusal(self) -> str | None:
        """Wait for the child; why the parameters build no scene, if that is how it ended."""
        _, err = self.proc.communicate(self.job)
        return err.strip().splitlines()[-1] if self.proc.returncode == 3 and err.strip() \
            else None

    def kill(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()


class Preparation:
    """build() and warm_up() of what it built, on a worker thread: the kernels are compiled
    (or loaded) before the simulation runs, and the real run still starts at t = 0.

    `built` is set once build() returned (`sim`) or raised (`error`), `finished` once
    everything is done; then `diverged` holds the throw-away frame's SimulationDiverged if it
    had one, `error` anything else that went wrong, and `seconds` how long it all took."""

    def __init__(self, build: Callable[[], Simulation], frame_step: float,
                 name: str = PREPARE_THREAD, compile_first: CompileChild | None = None):
        self.compile_first = compile_first   # compiling the kernels in a child process first
        self.sim = None
        self.error: BaseException | None = None
        self.diverged: SimulationDiverged | None = None
        self.seconds = None
        self.built = threading.Event()
        self.finished = threading.Event()
        self._build, self._frame_step = build, frame_step
        self._t0 = time.perf_counter()
        threading.Thread(target=self._work, name=name, daemon=True).start()

    def _work(self) -> None:
        try:
            if self.compile_first is not None:
                refusal = self.compile_first.refusal()
                if refusal is not None:
                    raise ValueError(refusal)
            self.sim = self._build()
        except BaseException as e:   # handed to the thread that takes the result
            self.error = e
        self.built.set()
        if self.error is None:
            try:
                warm_up(self.sim, self._frame_step)
            except SimulationDiverged as e:   # the real run may fare better: it goes on
                self.diverged = e
            except BaseException as e:
                self.error = e
        self.seconds = time.perf_counter() - self._t0
        self.finished.set()

    @property
    def waited(self) -> float:
        """Seconds since the work began."""
        return time.perf_counter() - self._t0

    def done(self) -> bool:
        return self.finished.is_set()

    def cancel(self) -> None:
        """Stop a child still compiling (the node is going away)."""
        if self.compile_first is not None:
            self.compile_first.kill()

    def result(self) -> Simulation:
        """The prepared simulation, or what went wrong raised."""
        if self.error is not None:
            raise self.error
        return self.sim


def wait_watched(done: Callable[[], bool], context, progress=None) -> None:
    """Wait until done(), watching for a signal, which ends the wait at once
    (ExternalShutdownException); progress(seconds waited) is called meanwhile."""
    t0 = time.perf_counter()
    while not done():
        time.sleep(POLL_S)
        if not context.ok():   # a signal: stop before opening anything more
            raise ExternalShutdownException()
        if progress is not None:
            progress(time.perf_counter() - t0)


def run_watched(work: Callable, name: str, context):
    """work() on a worker thread, waited for as wait_watched waits; returns what it returned
    or raises what it raised."""
    result = {}

    def run():
        try:
            result["value"] = work()
        except BaseException as e:   # handed to the waiting thread, raised there
            result["error"] = e

    worker = threading.Thread(target=run, name=name, daemon=True)
    worker.start()
    wait_watched(lambda: not worker.is_alive(), context)
    if "error" in result:
        raise result["error"]
    return result["value"]


class CompileProgress:
    """What the node says while it waits for its first simulation: that numba is compiling
    (after LOADING_S), then how long so far every PROGRESS_S."""

    def __init__(self, logger):
        self.logger = logger
        self.said = 0.0

    def __call__(self, waited: float) -> None:
        if waited >= LOADING_S and self.said == 0.0:
            self.logger.info(
                f"compiling the numba kernels (no usable cache yet): {COMPILE_ESTIMATE}, "
                "once per install; later starts load them in about a second")
            self.said = waited
        elif self.said and waited - self.said >= PROGRESS_S:
            self.logger.info(f"still compiling ({waited:.0f} s so far)")
            self.said = waited
