"""sph_ros.node: the rclpy node `sph_sim` (console script sph_node, python -m sph_ros.node).

One concern per module; the node class holds the running simulation and its frames and hands
the rest to its parts:
    sim_node     SphSim: the simulation, its timeline, the frame loop, rebuilds swapped in
    parameters   declaring the parameters, start-up errors, refusing and applying changes
    preparation  building a scene and compiling its kernels on a worker thread
    inputs       container_size, container_motion, poke: checked, then applied per frame
    bodies       each rigid body's topics: body/NAME/cmd, pose, wrench; body_markers
    outputs      the frame's messages: cloud, walls, pose, wrench, /clock, /tf
    services     ~/reset, ~/pause, ~/step
    diagnostics  the 1 Hz status on /diagnostics
    recording    the rerun recording's sink, opened and closed
    command      the command line: --help, --print-params, main() and run()
"""
from sph_ros.node.command import help_text, main, run
from sph_ros.node.parameters import StartupError
from sph_ros.node.sim_node import SphSim

__all__ = ["SphSim", "StartupError", "help_text", "main", "run"]
