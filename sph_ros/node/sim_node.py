"""sph_sim: steps the SPH liquid on a timer and publishes it.

    ros2 run sph_ros sph_node            (or: sph_node, python -m sph_ros.node)
        sub  container_size  geometry_msgs/Vector3        x = width, y = height [m], z ignored
        sub  container_motion geometry_msgs/TwistStamped  the container's velocity twist
                                                          (linear.x, linear.z, angular.y)
        sub  poke            geometry_msgs/PointStamped   push the liquid at a point (x, z)
        pub  particles       sensor_msgs/PointCloud2      x, y(=0), z, vx, vz, density, pressure
        pub  container       geometry_msgs/PolygonStamped the walls in frame_id, latched
        pub  container_pose  geometry_msgs/PoseStamped    the container frame in frame_id
        pub  wall_wrench     geometry_msgs/WrenchStamped  the liquid's load on the container
        sub  body/NAME/cmd   geometry_msgs/TwistStamped   a driven body's twist (container frame)
        pub  body/NAME/pose  geometry_msgs/PoseStamped    each body in the container's frame
        pub  body/NAME/wrench geometry_msgs/WrenchStamped the liquid's load on each body
        pub  body_markers    visualization_msgs/MarkerArray the bodies' outlines (RViz)
        pub  clock           rosgraph_msgs/Clock          the simulated time (publish_clock)
        pub  /tf             tf2_msgs/TFMessage           frame_id -> container -> body/NAME
        pub  /diagnostics    diagnostic_msgs/DiagnosticArray, 1 Hz
        srv  ~/reset (Trigger), ~/pause (SetBool), ~/step (Trigger, one frame while paused)

Every message is stamped with the simulated time of the state it carries; the node's own timers
run on the steady clock, so use_sim_time:=true works on it and on its consumers.
`sph_node --help` lists all of this with every parameter; `sph_ctl` calls the services and sets
the parameters without the ros2 CLI.

The node only wires ROS to the simulation; messages, parameters, pacing and rerun logging live in
sph_ros.bridge. Callbacks run on one executor thread, so they never race the step; only the
preparation of a new scene runs on a worker thread, handed over through the frame loop.
"""
from __future__ import annotations

import functools

from rclpy.executors import ExternalShutdownException
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node

from sph_ros.bridge.clock import Timeline
from sph_ros.bridge.compat import steady_clock
from sph_ros.bridge.pacing import FramePacer, RealTimeWatch
from sph_ros.bridge.rerun_log import RerunLog
from sph_ros.bridge.transforms import frame_names
from sph_ros.core import Simulation, SimulationDiverged
from sph_ros.node.bodies import BodyTopics
from sph_ros.node.diagnostics import DIAGNOSTICS_PERIOD, DiagnosticsReporter
from sph_ros.node.inputs import Inputs, size_text
from sph_ros.node.outputs import Outputs
from sph_ros.node.parameters import NodeParameters, StartupError
from sph_ros.node.preparation import (CompileChild, CompileProgress, Preparation,
                                      build_simulation, kernels_loaded, kernels_of,
                                      wait_watched)
from sph_ros.node.recording import choose_sink, close_recorder, open_recorder
from sph_ros.node.services import BUILD_WAIT, SimServices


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
    """The running simulation, its timeline and its frames. The parts each live in their own
    module: settings (parameters), inputs, outputs, services, diagnostics, the recording.

    `build(values)` makes a Simulation from the parameter values (preparation.build_simulation
    by default); another can be passed in, as the tests do."""
    recorder: RerunLog | None = None   # until the constructor opens one (it may fail first)
    rebuild: Preparation | None = None  # a new simulation being prepared

    def __init__(self, node_name: str = "sph_sim", *, build=build_simulation, **node_kwargs):
        super().__init__(node_name, **node_kwargs)
        self.build = build
        self.settings = NodeParameters(self)
        sink = choose_sink(self.settings.value("rerun"), self.get_logger())
        self.frames = self._frame_names()
        self.counts = {"resizes": 0, "rejected_sizes": 0, "divergences": 0, "clouds": 0,
                       "rejected_body_cmds": 0}
        self.outputs = Outputs(self, self.settings.value("publish_clock"))
        self.settings.check_overrides(list(self._parameter_overrides))

        values = self.settings.values()
        self._kernels_run = kernels_loaded(kernels_of(values))   # whose passes are loaded
        prep = Preparation(functools.partial(self.build, values),
                           values["real_time_factor"] / values["frame_rate"])
        wait_watched(prep.done, self.context, CompileProgress(self.get_logger()))
        try:
            self.sim = prep.result()
        except ValueError as e:
            raise StartupError(f"the parameters do not build a scene: {e} (container_width "
                               "and container_height 0.0 take the scene's own)") from None
        if prep.diverged:
            self.get_logger().warning(f"warm-up frame diverged ({prep.diverged}); continuing")
        self.warm_up_s = prep.seconds
        self.get_logger().info(f"solver ready in {self.warm_up_s:.1f} s (scene built, numba "
                               "kernels loaded or compiled, one frame run)")

        self.pacer = FramePacer(self.settings.value("frame_rate"),
                                self.settings.value("real_time_factor"))
        self.watch = RealTimeWatch()
        self.timeline = Timeline()
        self.recorder = open_recorder(sink, self.settings.value("rerun_rate"), self.context)
        if not self.context.ok():   # a signal while the recorder opened (a viewer: seconds)
            close_recorder(self.recorder, self.get_logger())
            raise ExternalShutdownException()
        self.paused = False
        self.halted = False          # paused by a rebuild that failed: ~/reset runs it again
        self._rebuild_cause = None
        self._frozen = False         # diverged: no step until its rebuild is swapped in
        self.inputs = Inputs(self)
        self.body_topics = BodyTopics(self)
        self.sim_services = SimServices(self)
        self.diagnostics = DiagnosticsReporter(self)
        steady = steady_clock()
        self.frame_timer = self.create_timer(self.pacer.period, self._on_frame_timer,
                                             clock=steady)
        self.diagnostics_timer = self.create_timer(DIAGNOSTICS_PERIOD,
                                                   self._on_diagnostics_timer, clock=steady)
        self.settings.watch()
        if self.outputs.tf_pub is None:
            self.get_logger().info("tf2_msgs is not installed (it comes with a ROS 2 install, "
                                   "not as a wheel): no /tf; container_pose carries the "
                                   "container's frame")
        self.get_logger().info(
            f"{self.sim.scene}: {self.sim.n} particles, dx = {self.sim.dx:g} m, "
            f"{self.sim.config.solver}, container {size_text(self.sim.container)}, "
            f"{1.0 / self.pacer.period:g} Hz x {self.pacer.real_time_factor:g} real time, "
            f"rerun {self.recorder.describe()}")

    # ---- time and frames --------------------------------------------------------------------
    def now(self) -> float:
        """Simulated seconds on the node's timeline: the time in the stamps and on /clock."""
        return self.timeline.now(self.sim)

    @property
    def motion(self):
        """The container's motion commands (inputs.MotionCommands)."""
        return self.inputs.motion

    def _frame_names(self):
        return frame_names(self.settings.value("frame_id"),
                           self.settings.value("container_frame_id"),
                           self.settings.value("frame_prefix"), self.get_namespace())

    def rename_frames(self) -> None:
        self.frames = self._frame_names()

    def retime(self, frame_rate: float, real_time_factor: float) -> None:
        self.pacer.configure(frame_rate, real_time_factor)
        self.frame_timer.timer_period_ns = int(round(1e9 * self.pacer.period))

    @_tolerates_shutdown
    def _on_frame_timer(self) -> None:
        self.pacer.frame_started()
        swapped = self._swap_in_rebuild()   # that frame shows the new scene as it starts
        self.inputs.apply(self.sim, self.now())
        self.body_topics.apply(self.sim, self.now())
        simulated = 0.0 if self.paused or self._frozen or swapped else self._advance()
        self.publish_frame()
        self.pacer.frame_done(simulated)

    def _advance(self) -> float:
        """One frame of simulated time; returns the seconds advanced (0 if it diverged: the
        last good state then stands until its rebuild is swapped in)."""
        try:
            self.sim.advance(self.pacer.sim_step)
        except SimulationDiverged as e:
            self.counts["divergences"] += 1
            self.diagnostics.diverged_recently = True
            self.get_logger().error(f"{e}; rebuilding the scene")
            self.recorder.note(f"diverged: {e}; scene rebuilt", self.sim.time, level="ERROR")
            prep = self.prepare()
            if prep.compile_first is None:
                prep.built.wait(BUILD_WAIT)   # parameters that build nothing: said at once
            if prep.built.is_set() and prep.error is not None:
                self._rebuild_failed("divergence", prep.error)
            else:
                self.rebuild_with(prep, "divergence")
                self._frozen = True
            return 0.0
        return self.pacer.sim_step

    def publish_frame(self) -> None:
        self.outputs.publish_frame(self.sim, self.now(), self.frames)
        self.body_topics.publish(self.sim, self.now(), self.frames)
        if self.recorder.due(self.sim.time):
            values = self.sim.diagnostics()
            values["real_time_factor"] = self.diagnostics.achieved_factor
            self.recorder.log(self.sim, values)

    def step_frame(self) -> None:
        """One frame while paused (~/step)."""
        self.inputs.apply(self.sim, self.now())
        self.body_topics.apply(self.sim, self.now())
        if not self._frozen:
            self._advance()
        self.publish_frame()

    def set_paused(self, paused: bool) -> None:
        if paused != self.paused:
            self.pacer.restart_window()   # paused frames simulate nothing: measure apart
        self.paused, self.halted = paused, False

    # ---- rebuilding -------------------------------------------------------------------------
    def prepare(self) -> Preparation:
        """A new simulation from the current parameters, prepared on a worker thread; its
        kernels compiled in a child process first if this process has not run them yet."""
        values = self.settings.values()
        child = None
        if kernels_of(values) not in self._kernels_run:
            try:
                child = CompileChild(values, self.pacer.sim_step)
            except ValueError:   # builds no scene: the worker says why at once
                pass
        return Preparation(functools.partial(self.build, values), self.pacer.sim_step,
                           compile_first=child)

    def rebuild_with(self, prep: Preparation, cause: str) -> None:
        """Swap `prep` in once it is ready (a newer one supersedes one still being prepared)."""
        self.rebuild, self._rebuild_cause = prep, cause

    def _swap_in_rebuild(self) -> bool:
        """The prepared simulation in place of the running one, once it is ready; whether it
        was swapped in."""
        prep = self.rebuild
        if prep is None or not prep.done():
            return False
        cause, self.rebuild = self._rebuild_cause, None
        self._frozen = False
        if prep.error is not None:
            self._rebuild_failed(cause, prep.error)
            return False
        if prep.diverged:
            self.get_logger().warning(f"warm-up frame diverged ({prep.diverged}); continuing")
        self._replace_simulation(prep.sim)
        sim = self.sim
        self._kernels_run |= kernels_loaded((sim.config.solver, sim.config.kernel,
                                             bool(sim.bodies)))
        self.recorder.note(f"{cause}: {sim.scene}, {sim.n} particles, dx = {sim.dx:g} m", 0.0)
        if self.halted:
            self.paused = self.halted = False
        self.get_logger().info(f"{cause}: {sim.scene} runs from t = {self.now():.4f} s "
                               f"({sim.n} particles, {sim.config.solver}, "
                               f"{sim.config.kernel}; prepared in {prep.seconds:.1f} s)")
        return True

    def _rebuild_failed(self, cause: str, why: BaseException) -> None:
        if cause == "divergence":   # parameters changed since start no longer build
            self.paused = self.halted = True
            self.get_logger().error(f"cannot rebuild ({why}); paused at the last good state: "
                                    "fix the parameters and call ~/reset, which runs it again")
        else:
            self.get_logger().error(f"{cause} failed, nothing changed: {why}")

    def _replace_simulation(self, sim: Simulation) -> None:
        self.recorder.restart(self.timeline.rebuilt(self.sim, self.pacer.sim_step))
        self.sim = sim
        self.inputs.forget()
        self.body_topics.sync(sim)

    # ---- diagnostics and shutdown -----------------------------------------------------------
    @_tolerates_shutdown
    def _on_diagnostics_timer(self) -> None:
        self.diagnostics.on_timer()

    def destroy_node(self) -> None:
        if self.rebuild is not None:
            self.rebuild.cancel()
        close_recorder(self.recorder, self.get_logger())   # finalised, even after ROS shut down
        super().destroy_node()
