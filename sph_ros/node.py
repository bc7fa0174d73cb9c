"""sph_sim: steps the SPH liquid on a timer and publishes it.

    ros2 run sph_ros sph_node            (or: sph_node, python -m sph_ros.node)
        sub  container_size  geometry_msgs/Vector3        x = width, y = height [m], z ignored
        sub  container_motion geometry_msgs/TwistStamped  the container's velocity twist
                                                          (linear.x, linear.z, angular.y)
        sub  poke            geometry_msgs/PointStamped   push the liquid at a point (x, z)
        pub  container_pose  geometry_msgs/PoseStamped    the container frame in frame_id
        pub  wall_wrench     geometry_msgs/WrenchStamped  the liquid's load on the container
        pub  particles       sensor_msgs/PointCloud2      x, y(=0), z, vx, vz, density, pressure
        pub  container       geometry_msgs/PolygonStamped the walls in frame_id, latched
        pub  /diagnostics    diagnostic_msgs/DiagnosticArray, 1 Hz
        srv  ~/reset (Trigger), ~/pause (SetBool), ~/step (Trigger, one frame while paused)

`sph_node --help` lists all of this with every parameter; `sph_ctl` calls the services and sets
the parameters without the ros2 CLI.

The node only wires ROS to the simulation; messages, parameters, pacing and rerun logging live in
sph_ros.bridge. Everything runs on one executor thread, so callbacks never race the step.
"""
from __future__ import annotations

import argparse
import copy
import difflib
import functools
import os
import sys
import threading
import time
from collections import deque

import rclpy
from geometry_msgs.msg import (PointStamped, PolygonStamped, PoseStamped, TwistStamped, Vector3,
                               WrenchStamped)
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.executors import ExternalShutdownException
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from diagnostic_msgs.msg import DiagnosticArray
from sensor_msgs.msg import PointCloud2
from std_msgs.msg import Header
from std_srvs.srv import SetBool, Trigger

from sph_ros.bridge import qos
from sph_ros.bridge.container import apply_size, check_fits, check_size_message
from sph_ros.bridge.diagnostics import diagnostic_array
from sph_ros.bridge.motion import (MotionCommands, cloud_arrays, poke_point, pose_message,
                                   world_polygon, wrench_message)
from sph_ros.bridge.pacing import FramePacer
from sph_ros.bridge.parameters import (PARAMS_FILE, SIM_FIELDS, SPECS, ros_type_name,
                                      without_ros_args)
from sph_ros.bridge.pointcloud import NonFiniteCloud, make_cloud
from sph_ros.bridge.rerun_log import RerunLog, SinkUnavailable, check_sink, parse_sink
from sph_ros.bridge.pacing import RealTimeWatch
from sph_ros.core import Simulation, SimulationDiverged, scene_parameters

DIAGNOSTICS_PERIOD = 1.0   # s
WARN_THROTTLE = 2.0        # s between repeats of the same warning
# Preparing the solver loads the numba kernels from the cache in about a second; without a
# usable cache (first start after an install or an update) it compiles them, measured at
# 20-30 s on 2 cores shared with other runs (load average 4-7), over a minute at load 9.
# After LOADING_S the node says it is compiling, then every PROGRESS_S how long so far.
LOADING_S = 3.0
PROGRESS_S = 10.0
COMPILE_ESTIMATE = "about 30 s on 2 cores, longer on a busy machine"
PREPARE_THREAD = "sph_prepare"
RECORDER_THREAD = "sph_recorder"
SEEN_SIZES = 64            # size messages remembered to answer each one once


class StartupError(ValueError):
    """A start-up parameter the node cannot run with; main() prints it as one line."""


def _tolerates_shutdown(callback):
    """SIGTERM shuts the context down from another thread, possibly halfway through a frame;
    the publishers then fail. That frame is simply abandoned: spin() ends right after it."""
    @functools.wraps(callback)
    def guarded(self, *args):
        try:
            return callback(self, *args)
        except _rclpy.RCLError:
            if self.context.ok():
                raise
    return guarded


class SphSim(Node):
    recorder: RerunLog | None = None   # until the constructor opens one (it may fail first)

    def __init__(self, node_name: str = "sph_sim", **node_kwargs):
        super().__init__(node_name, **node_kwargs)
        self._declare_parameters()
        self._sink = self._check_sink()
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.add_post_set_parameters_callback(self._on_parameters_set)

        frame_step = self._param("real_time_factor") / self._param("frame_rate")
        try:
            self.sim, self.warm_up_s = self._prepare(self._build_simulation, frame_step)
        except ValueError as e:
            raise StartupError(f"the parameters do not build a scene: {e} (container_width "
                               "and container_height 0.0 take the scene's own)") from None
        self.get_logger().info(f"solver ready in {self.warm_up_s:.1f} s (scene built, numba "
                               "kernels loaded or compiled, one frame run)")
        self.pacer = FramePacer(self._param("frame_rate"), self._param("real_time_factor"))
        self.watch = RealTimeWatch()
        self.recorder = self._open_recorder()
        if not self.context.ok():   # a signal while the recorder opened (a viewer: seconds)
            self._close_recorder()
            raise ExternalShutdownException()
        self.frame_id = self._param("frame_id")
        self.paused = False
        self._halted = False            # paused by a rebuild that failed: ~/reset resumes
        self.counts = {"resizes": 0, "rejected_sizes": 0, "divergences": 0, "clouds": 0}
        self._pending_size = None       # newest valid request, applied once per frame
        self._pending_config = {}       # live SimConfig changes for the next frame
        self._published_walls = None    # (W, H, frame_id) last sent on `container`
        self._seen_sizes = deque(maxlen=SEEN_SIZES)   # (publisher, sequence) already answered
        self._achieved_factor = 0.0
        self._diverged_recently = False
        self.motion = MotionCommands()
        self._poke_until = None         # node clock [s] until which the poke acts

        self.particles_pub = self.create_publisher(PointCloud2, "particles", qos.CLOUD)
        self.container_pub = self.create_publisher(PolygonStamped, "container", qos.CONTAINER)
        self.diagnostics_pub = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        quiet = SubscriptionEventCallbacks(incompatible_qos=lambda event: None)
        # A latched publisher matches both subscriptions, so one message can arrive twice:
        # _on_container_size answers each (publisher, sequence number) once.
        self.size_subs = [
            self.create_subscription(Vector3, "container_size", self._on_container_size,
                                     qos.SIZE_LIVE),
            # volatile publishers are the live subscription's business: no warning for them here
            self.create_subscription(Vector3, "container_size", self._on_container_size,
                                     qos.SIZE_LATCHED, event_callbacks=quiet),
        ]
        self.pose_pub = self.create_publisher(PoseStamped, "container_pose", 10)
        self.wrench_pub = self.create_publisher(WrenchStamped, "wall_wrench", 10)
        self.motion_sub = self.create_subscription(TwistStamped, "container_motion",
                                                   self._on_container_motion, 10)
        self.poke_sub = self.create_subscription(PointStamped, "poke", self._on_poke, 10)
        self.reset_srv = self.create_service(Trigger, "~/reset", self._on_reset)
        self.pause_srv = self.create_service(SetBool, "~/pause", self._on_pause)
        self.step_srv = self.create_service(Trigger, "~/step", self._on_step)
        self.frame_timer = self.create_timer(self.pacer.period, self._on_frame_timer)
        self.diagnostics_timer = self.create_timer(DIAGNOSTICS_PERIOD, self._on_diagnostics_timer)
        self.get_logger().info(
            f"{self.sim.scene}: {self.sim.n} particles, dx = {self.sim.dx:g} m, "
            f"{self.sim.config.solver}, container {_size_text(self.sim.container)}, "
            f"{1.0 / self.pacer.period:g} Hz x {self.pacer.real_time_factor:g} real time, "
            f"rerun {self.recorder.describe()}")

    # ---- set-up -----------------------------------------------------------------------------
    def _param(self, name: str):
        return self.get_parameter(name).value

    def _declare_parameters(self) -> None:
        """Declare every parameter; StartupError lists each override that cannot be used."""
        reasons = []
        for spec in SPECS.values():
            try:
                self.declare_parameter(spec.name, spec.default, spec.descriptor())
                continue
            except InvalidParameterTypeException:
                value = _override(self, spec.name)
                given = _kind(value)
                hint = " (write 1.0, not 1)" if given == "integer" and \
                    isinstance(spec.default, float) else ""
                reasons.append(f"{spec.name} := {_as_typed(value)} is {_article(given)}, "
                               f"expected {spec.describe_range()}{hint}")
            except InvalidParameterValueException:
                reasons.append(f"{spec.name} := {_as_typed(_override(self, spec.name))} is not "
                               f"allowed: must be {spec.describe_range()}")
            # declared with its default so the rest of the checks can run
            self.declare_parameter(spec.name, spec.default, spec.descriptor(),
                                   ignore_override=True)
        # rclpy checks types and closed ranges on declare; choices and open bounds are ours
        reasons += [r for r in (s.check(self._param(s.name)) for s in SPECS.values()) if r]
        reasons += self._unknown_overrides()
        if reasons:
            raise StartupError("; ".join(reasons))

    def _unknown_overrides(self) -> list[str]:
        """A reason for each -p NAME:=VALUE (or parameter file entry) that names no parameter:
        a misspelt name would otherwise be ignored without a word."""
        reasons = []
        for name in self._parameter_overrides:   # rclpy keeps those for this node there
            if self.has_parameter(name) or name.startswith("qos_overrides."):
                continue
            close = difflib.get_close_matches(name, list(SPECS), n=3, cutoff=0.6)
            hint = f"did you mean {' or '.join(close)}?" if close else \
                "sph_node --help lists the parameters"
            reasons.append(f"{name} is not a parameter of {self.get_name()} ({hint})")
        return reasons

    def _build_simulation(self) -> Simulation:
        """A fresh simulation from the current parameters (ValueError if they do not fit)."""
        scene = self._param("scene")
        kwargs = {name: self._param(name) for name in SIM_FIELDS}
        scene_params = scene_parameters(scene)
        for key in ("width", "height"):
            value = self._param(f"container_{key}")
            if value > 0.0:
                if key not in scene_params:
                    raise ValueError(f"scene {scene!r} has no container {key} to set")
                kwargs[key] = value
        return Simulation.from_scene(scene, **kwargs)

    def _prepare(self, build, frame_step: float):
        """build() and one throw-away frame, so the numba kernels are compiled (or loaded)
        before the timer starts and the real run still starts at t = 0. It runs on a worker
        thread: the node can say what it is doing, and a signal stops it at once (the kernels
        the worker was compiling are abandoned with the process). Returns (sim, seconds)."""
        def work():
            sim = build()
            try:
                copy.deepcopy(sim).advance(frame_step)
            except SimulationDiverged as e:
                return sim, e
            return sim, None

        said = 0.0

        def progress(waited: float) -> None:
            nonlocal said
            if waited >= LOADING_S and said == 0.0:
                self.get_logger().info(
                    f"compiling the numba kernels (no usable cache yet): {COMPILE_ESTIMATE}, "
                    "once per install; later starts load them in about a second")
                said = waited
            elif said and waited - said >= PROGRESS_S:
                self.get_logger().info(f"still compiling ({waited:.0f} s so far)")
                said = waited

        t0 = time.perf_counter()
        sim, diverged = self._watched(work, PREPARE_THREAD, progress)
        if diverged:
            self.get_logger().warning(f"warm-up frame diverged ({diverged}); continuing")
        return sim, time.perf_counter() - t0

    def _watched(self, work, name: str, progress=None):
        """work() on a worker thread while this one watches for a signal, which stops the wait
        at once (ExternalShutdownException; the worker is abandoned with the process). Returns
        what work() returned or raises what it raised; progress(seconds) is called meanwhile."""
        result = {}

        def run():
            try:
                result["value"] = work()
            except BaseException as e:   # handed to the waiting thread, raised there
                result["error"] = e

        t0 = time.perf_counter()
        worker = threading.Thread(target=run, name=name, daemon=True)
        worker.start()
        while worker.is_alive():
            worker.join(0.05)
            if not self.context.ok():   # a signal: stop before opening anything more
                raise ExternalShutdownException()
            if progress is not None:
                progress(time.perf_counter() - t0)
        if "error" in result:
            raise result["error"]
        return result["value"]

    def _check_sink(self) -> str:
        """The rerun sink to open: a file that cannot be written is a start-up error (nothing
        would be recorded); a viewer that cannot open leaves the node running unrecorded."""
        sink = self._param("rerun")
        try:
            check_sink(*parse_sink(sink))
        except SinkUnavailable as e:
            if parse_sink(sink)[0] == "save":
                raise StartupError(str(e)) from None
            self.get_logger().error(f"{e}; running without recording")
            return "off"
        return sink

    def _open_recorder(self) -> RerunLog:
        """Opening waits for a viewer (seconds when none answers), so a signal stops the wait."""
        def work():
            recorder = RerunLog(self._sink, self._param("rerun_rate"))
            if not self.context.ok():   # abandoned by the signal: closed, not dropped
                recorder.close()
            return recorder
        return self._watched(work, RECORDER_THREAD)

    # ---- frames -----------------------------------------------------------------------------
    @_tolerates_shutdown
    def _on_frame_timer(self) -> None:
        self.pacer.frame_started()
        self._apply_pending()
        simulated = 0.0 if self.paused else self._advance()
        self._publish_frame()
        self.pacer.frame_done(simulated)

    def _advance(self) -> float:
        """One frame of simulated time; returns the seconds advanced (0 if it diverged and the
        scene had to be rebuilt)."""
        try:
            self.sim.advance(self.pacer.sim_step)
        except SimulationDiverged as e:
            self.counts["divergences"] += 1
            self._diverged_recently = True
            self.get_logger().error(f"{e}; rebuilding the scene")
            self.recorder.note(f"diverged: {e}; scene rebuilt", self.sim.time, level="ERROR")
            try:
                self._replace_simulation(self._build_simulation())
            except ValueError as why:   # parameters changed since start no longer build
                self.paused = self._halted = True
                self.get_logger().error(f"cannot rebuild ({why}); paused at the last good "
                                        "state: fix the parameters and call ~/reset, which "
                                        "runs it again")
            return 0.0
        return self.pacer.sim_step

    def _apply_pending(self) -> None:
        """What arrived since the last frame; also while paused, so a refusal is immediate."""
        if self._pending_config:
            changes, self._pending_config = self._pending_config, {}
            try:
                self.sim.update_config(**changes)
            except ValueError as e:
                self.get_logger().error(f"could not apply {changes}: {e}")
        if self._pending_size is not None:
            size, self._pending_size = self._pending_size, None
            if size != tuple(self.sim.container_target):
                try:
                    apply_size(self.sim, *size)
                    self.counts["resizes"] += 1
                except ValueError as e:
                    self._reject(str(e))
        now = self._now()
        if self.motion.check_stale(self.sim, now, self._param("motion_timeout"),
                                   self._param("motion_stop_acceleration")):
            self.get_logger().info("no container_motion for motion_timeout: ramping to rest")
        if self._poke_until is not None and now > self._poke_until:
            self.sim.clear_interaction()
            self._poke_until = None

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _publish_frame(self) -> None:
        stamp = self.get_clock().now().to_msg()
        header = Header(stamp=stamp, frame_id=self.frame_id)
        in_container = Header(stamp=stamp, frame_id=self._param("container_frame_id"))
        state = self.sim.container_state
        walls = (*self.sim.container, self.frame_id, state.position, state.angle)
        if walls != self._published_walls:
            self.container_pub.publish(world_polygon(header, self.sim))
            self._published_walls = walls
        self.pose_pub.publish(pose_message(header, self.sim))
        fx, fy, tau = self.sim.mean_wall_wrench
        try:
            self.wrench_pub.publish(wrench_message(
                in_container, {"wall_force_x": fx, "wall_force_y": fy, "wall_torque": tau},
                self._param("container_depth")))
        except ValueError as e:
            self.get_logger().error(str(e), throttle_duration_sec=WARN_THROTTLE)
        if self.particles_pub.get_subscription_count() > 0:   # nobody listening: build nothing
            frame = self._param("cloud_frame")
            pos, vel = cloud_arrays(self.sim, frame)
            try:
                self.particles_pub.publish(make_cloud(
                    in_container if frame == "container" else header, pos, vel,
                    self.sim.densities, self.sim.pressures))
                self.counts["clouds"] += 1
            except NonFiniteCloud as e:
                self.get_logger().error(str(e), throttle_duration_sec=WARN_THROTTLE)
        if self.recorder.due(self.sim.time):
            values = self.sim.diagnostics()
            values["real_time_factor"] = self._achieved_factor
            self.recorder.log(self.sim, values)

    def _replace_simulation(self, sim: Simulation) -> None:
        self.recorder.restart(self.sim.time)
        self.sim = sim
        self._pending_size = None
        self._pending_config = {}
        self.motion = MotionCommands()
        self._poke_until = None

    # ---- container size ---------------------------------------------------------------------
    def _on_container_size(self, msg: Vector3, info) -> None:
        # the newest valid size is applied once, on the next frame; a refused one leaves it
        key = _message_key(info)
        if key is not None:
            if key in self._seen_sizes:   # the same sample through the other subscription
                return
            self._seen_sizes.append(key)
        try:
            size = check_size_message(msg, self.sim.config.max_container_size)
            check_fits(self.sim, *size)
        except ValueError as e:
            self._reject(str(e))
            return
        self._pending_size = size

    def _reject(self, reason: str) -> None:
        self.counts["rejected_sizes"] += 1
        self.get_logger().warning(
            f"container_size rejected ({self.counts['rejected_sizes']} so far): {reason}; "
            f"walls unchanged at {_size_text(self.sim.container_target)}",
            throttle_duration_sec=WARN_THROTTLE)

    # ---- container motion and poke ---------------------------------------------------------
    def _on_container_motion(self, msg: TwistStamped) -> None:
        try:
            self.motion.on_twist(self.sim, msg, self._now(), self.frame_id)
        except ValueError as e:
            self.get_logger().warning(
                f"container_motion rejected ({self.motion.rejected} so far): {e}; motion "
                "unchanged", throttle_duration_sec=WARN_THROTTLE)

    def _on_poke(self, msg: PointStamped) -> None:
        try:
            x, y = poke_point(self.sim, msg, self.frame_id)
            self.sim.set_interaction(x, y, self._poke_radius(), -self._param("poke_strength"))
        except ValueError as e:
            self.get_logger().warning(f"poke rejected: {e}", throttle_duration_sec=WARN_THROTTLE)
            return
        self._poke_until = self._now() + self._param("poke_timeout")

    def _poke_radius(self) -> float:
        """poke_radius, at most max_container_size (the largest reach the simulation takes)."""
        radius, largest = self._param("poke_radius"), self.sim.config.max_container_size
        if radius > largest:
            self.get_logger().warning(
                f"poke_radius {radius:g} m exceeds max_container_size {largest:g} m: poking "
                f"with {largest:g} m", throttle_duration_sec=WARN_THROTTLE)
        return min(radius, largest)

    # ---- services ---------------------------------------------------------------------------
    def _on_reset(self, request, response):
        try:   # a new solver or kernel compiles here, not in a late frame
            sim, _ = self._prepare(self._build_simulation, self.pacer.sim_step)
        except ValueError as e:
            response.success, response.message = False, f"reset refused, nothing changed: {e}"
            return response
        self.recorder.note(f"reset: {sim.scene}, {sim.n} particles, dx = {sim.dx:g} m",
                           self.sim.time)
        self._replace_simulation(sim)
        self._publish_frame()
        resumed, self._halted = self._halted, False
        self.paused = self.paused and not resumed
        response.success = True
        response.message = (f"{sim.scene} rebuilt: {sim.n} particles, dx = {sim.dx:g} m, "
                            f"{sim.config.solver}, container {_size_text(sim.container)}"
                            f"{', running again' if resumed else ''}"
                            f"{', paused (~/pause false runs it)' if self.paused else ''}")
        self.get_logger().info(response.message)
        return response

    def _on_pause(self, request, response):
        if bool(request.data) != self.paused:
            self.pacer.restart_window()   # paused frames simulate nothing: measure apart
        self.paused, self._halted = bool(request.data), False
        response.success = True
        response.message = f"{'paused' if self.paused else 'running'} at t = {self.sim.time:.4f} s"
        return response

    def _on_step(self, request, response):
        if not self.paused:
            response.success = False
            response.message = "~/step runs one frame only while paused; call ~/pause true first"
            return response
        self._apply_pending()
        self._advance()
        self._publish_frame()
        response.success = True
        response.message = f"t = {self.sim.time:.4f} s"
        return response

    # ---- parameters -------------------------------------------------------------------------
    def _on_set_parameters(self, params) -> SetParametersResult:
        """Validation only (rclpy has already checked types, read-only and closed ranges)."""
        for p in params:
            spec = SPECS.get(p.name)
            reason = spec.check(p.value) if spec else None
            if reason:
                return SetParametersResult(successful=False, reason=reason)
        return SetParametersResult(successful=True)

    def _on_parameters_set(self, params) -> None:
        """Side effects of accepted parameters: live ones now or on the next frame."""
        for p in params:
            spec = SPECS.get(p.name)
            if spec is None:
                continue
            if spec.when == "reset":
                self.get_logger().info(f"{p.name} = {p.value!r} applies on ~/reset")
            elif spec.sim_field:
                self._pending_config[p.name] = p.value
            elif p.name in ("frame_rate", "real_time_factor"):
                self.pacer.configure(self._param("frame_rate"), self._param("real_time_factor"))
                self.frame_timer.timer_period_ns = int(round(1e9 * self.pacer.period))
            elif p.name == "frame_id":
                self.frame_id = p.value
            elif p.name == "rerun_rate":
                self.recorder.rate = p.value

    # ---- diagnostics ------------------------------------------------------------------------
    @_tolerates_shutdown
    def _on_diagnostics_timer(self) -> None:
        achieved = self.pacer.achieved_factor()   # None: no whole frame since the last
        measured = achieved is not None
        if measured:
            self._achieved_factor = achieved
        values = self.sim.diagnostics()
        values.update(self.pacer.stats())
        values.update(self.counts)
        values.update(real_time_factor=self._achieved_factor,
                      real_time_factor_requested=self.pacer.real_time_factor,
                      paused=self.paused, scene=self.sim.scene,
                      target_width=self.sim.container_target[0],
                      target_height=self.sim.container_target[1])
        requested = self.pacer.real_time_factor
        change = self.watch.update(self._achieved_factor, requested,
                                   running=measured and not self.paused)
        if change == "behind":
            self.get_logger().warning(
                f"behind real time: {self._achieved_factor:.2f}x of the requested "
                f"{requested:g}x (frames take {1e3 * self.pacer.last_work:.1f} ms, period "
                f"{1e3 * self.pacer.period:.1f} ms); lower frame_rate or real_time_factor, or "
                "raise dx; a line follows when it catches up")
        elif change == "recovered":
            self.get_logger().info(
                f"back to real time: {self._achieved_factor:.2f}x of {requested:g}x, after "
                f"{self.watch.last_spell:.0f} s behind")
        values["behind_s"] = self.watch.behind_s
        if self._diverged_recently:
            level, message = "error", "diverged; scene rebuilt"
        elif self.paused:
            level, message = "ok", "paused"
        elif self.watch.behind:
            level = "warn"
            message = f"behind real time: {self._achieved_factor:.2f}x of {requested:g}x"
        else:
            level, message = "ok", f"running at {self._achieved_factor:.2f}x real time"
        self._diverged_recently = False
        header = Header(stamp=self.get_clock().now().to_msg(), frame_id=self.frame_id)
        self.diagnostics_pub.publish(diagnostic_array(
            header, f"{self.get_name()}: simulation", "sph_ros", level, message, values))

    # ---- shutdown ---------------------------------------------------------------------------
    def destroy_node(self) -> None:
        self._close_recorder()   # finalise the recording, even after ROS shut down
        super().destroy_node()

    def _close_recorder(self) -> None:
        if self.recorder is not None:
            problem = self.recorder.close()
            if problem:
                self.get_logger().warning(problem)


def _size_text(size) -> str:
    return f"{size[0]:.3g} x {size[1]:.3g} m"


def _message_key(info):
    """(publisher, sequence number) of a received sample, or None if the middleware has none."""
    if not info:
        return None
    gid = info.get("publisher_gid")
    seq = info.get("publication_sequence_number")
    if not gid or seq is None:
        return None
    return bytes(gid.get("data", b"")), seq


def _override(node: Node, name: str):
    """The value a -p NAME:=VALUE override (or a parameter file) gave, of whatever type: read
    through a dynamically typed declaration that is withdrawn again at once."""
    value = node.declare_parameter(name, None, ParameterDescriptor(dynamic_typing=True)).value
    node.undeclare_parameter(name)
    return value


def _kind(value) -> str:
    """What ROS made of a value written on the command line."""
    for t, word in ((bool, "bool"), (int, "integer"), (float, "double"), (str, "string")):
        if isinstance(value, t):
            return word
    return "list"


def _as_typed(value) -> str:
    """A value written as on the command line (true, 1, 1.0, text)."""
    if isinstance(value, bool):
        return str(value).lower()
    return value if isinstance(value, str) else repr(value)


def _article(word: str) -> str:
    return ("an " if word[:1] in "aeiou" else "a ") + word


def help_text() -> str:
    """What `sph_node --help` prints: the interface, every parameter, how to set them."""
    rows = [f"  {s.name} ({ros_type_name(s.ros_type)}, default {s.default!r}, {s.when}): "
            f"{s.doc}; {s.describe_range()}" for s in SPECS.values()]
    head, interface = __doc__.split("\n\n")[:2]
    return "\n".join([
        "usage: sph_node [--help] [--print-params] [--params-file FILE] [--ros-args ...]",
        "", head, "", interface, "",
        "options:",
        "  -h, --help            this text, then exit",
        "  --print-params        print the packaged parameter file (YAML), then exit",
        "  --params-file FILE    read parameters from FILE (same as --ros-args --params-file)",
        "",
        "parameters: -p NAME:=VALUE after --ros-args, or while running `sph_ctl set NAME VALUE`",
        "(live: next frame; reset: on ~/reset; startup: read-only once running). Doubles need",
        "a decimal point (1.0, not 1).",
        *rows,
        "",
        "examples:",
        "  sph_node --ros-args -p dx:=0.04 -p rerun:=save:run.rrd",
        "  sph_node --print-params > my.yaml && sph_node --params-file my.yaml",
    ])


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="sph_node", add_help=False)
    p.add_argument("-h", "--help", action="store_true")
    p.add_argument("--print-params", action="store_true")
    p.add_argument("--params-file", metavar="FILE")
    return p


def parse_arguments(argv: list[str]):
    """The node's own options (outside the ROS arguments) and the arguments for rclpy.init."""
    opts, unknown = build_parser().parse_known_args(_without_ros_args(argv)[1:])
    if unknown:
        raise StartupError(f"unknown option(s) {' '.join(unknown)}; see sph_node --help")
    ros_args = list(argv)
    if opts.params_file:
        if not os.path.isfile(opts.params_file):
            raise StartupError(f"--params-file {opts.params_file}: no such file")
        ros_args += ["--ros-args", "--params-file", opts.params_file]
        _without_ros_args(ros_args)   # the file parses, or rclpy.init would fail on it
    return opts, ros_args


def _without_ros_args(argv: list[str]) -> list[str]:
    try:
        return without_ros_args(argv)
    except ValueError as e:
        raise StartupError(str(e)) from None


def main(args=None) -> int:
    argv = sys.argv if args is None else list(args)
    try:
        opts, ros_args = parse_arguments(argv)
    except StartupError as e:
        print(f"sph_node: {e}", file=sys.stderr)
        return 2
    if opts.help:
        print(help_text())
        return 0
    if opts.print_params:
        print(f"# {PARAMS_FILE}")
        print(PARAMS_FILE.read_text(), end="")
        return 0
    node = None
    try:
        with rclpy.init(args=ros_args):
            try:
                node = SphSim()
            except StartupError as e:
                print(f"sph_node: {e}", file=sys.stderr)
                return 2
            except _rclpy.RCLError:   # a signal between its last check and a publisher
                if rclpy.ok():
                    raise
                raise ExternalShutdownException() from None
            with node:
                try:
                    rclpy.spin(node)
                except (_rclpy.RCLError, RuntimeError):
                    # a signal can shut the context down while the executor waits or takes:
                    # it then fails to build its wait set (RCLError) or to take a message
                    # ("Unable to convert call argument", RuntimeError; each seen in the
                    # process tests). That is a shutdown, not an error, once the context is
                    # no longer ok.
                    if node.context.ok():
                        raise
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    if node is None:
        print("sph_node: stopped while starting (preparing the solver or opening the "
              "recording); nothing was recorded")
    elif node.recorder is not None and node.recorder.kind == "save":
        print(f"sph_node: recording finalised in {node.recorder.target}")
    return 0


def run() -> None:
    """The console script: main(), then leave at once. Everything is closed by then (node,
    recording, ROS); the interpreter's own teardown of what numba, rerun and rclpy loaded took
    seconds more on a busy 2-core machine (and waits for a compile still running on the worker
    thread), which a Ctrl-C should not wait for."""
    code = main()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


if __name__ == "__main__":
    run()
