"""The node's services: ~/reset, ~/pause, ~/step.

~/reset answers at once: the new scene is built and its first frame run on a worker thread
(sph_ros.node.preparation), and the frame loop swaps it in on the first frame after it is
ready; until then the current scene runs on. When its kernels are loaded in this process the
reply waits at most BUILD_WAIT for the build itself, so it carries the outcome (the new scene,
or why the parameters build none); when they must be compiled first it says so, and the
outcome goes to the log.
"""
from __future__ import annotations

from std_srvs.srv import SetBool, Trigger

from sph_ros.node.inputs import size_text

# Longest the reply (and so the executor) waits for the build: a build whose kernels are loaded
# takes milliseconds; one that compiles takes seconds, and the reply says it is being prepared.
BUILD_WAIT = 0.25   # s


class SimServices:
    def __init__(self, node):
        self.node = node
        self.reset_srv = node.create_service(Trigger, "~/reset", self._on_reset)
        self.pause_srv = node.create_service(SetBool, "~/pause", self._on_pause)
        self.step_srv = node.create_service(Trigger, "~/step", self._on_step)

    def _on_reset(self, request, response):
        node = self.node
        prep = node.prepare()
        if prep.compile_first is None:   # kernels compiling elsewhere take seconds: no wait
            prep.built.wait(BUILD_WAIT)
        if prep.built.is_set() and prep.error is not None:
            response.success = False
            response.message = f"reset refused, nothing changed: {prep.error}"
            return response
        node.rebuild_with(prep, "reset")
        resumes = node.halted
        after = (f"{', running again' if resumes else ''}"
                 f"{', paused (~/pause false runs it)' if node.paused and not resumes else ''}")
        response.success = True
        if prep.built.is_set():
            sim = prep.sim
            response.message = (f"{sim.scene} rebuilt: {sim.n} particles, dx = {sim.dx:g} m, "
                                f"{sim.config.solver}, container {size_text(sim.container)}"
                                f"{after}")
        else:
            doing = "numba compiles its kernels" if prep.compile_first else "building"
            response.message = (f"{node.settings.value('scene')}: being prepared ({doing}); "
                                "the current scene runs until the new one is ready, and a "
                                f"failure is logged{after}")
        node.get_logger().info(response.message)
        return response

    def _on_pause(self, request, response):
        node = self.node
        node.set_paused(bool(request.data))
        response.success = True
        response.message = f"{'paused' if node.paused else 'running'} at t = {node.now():.4f} s"
        return response

    def _on_step(self, request, response):
        node = self.node
        if not node.paused:
            response.success = False
            response.message = "~/step runs one frame only while paused; call ~/pause true first"
            return response
        node.step_frame()
        response.success = True
        response.message = f"t = {node.now():.4f} s"
        return response
