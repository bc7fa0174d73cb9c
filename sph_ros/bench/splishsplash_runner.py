"""SPlisHSPlasH's DFSPH on sph_ros's default dam break, timed; run with a Python that has
pysplishsplash (this file imports nothing from sph_ros, so `sph_bench peers` can start it in
another environment):

    LD_PRELOAD=libGLdispatch.so.0 python splishsplash_runner.py RADIUS T_END [VISCOSITY]

The scene: a 1 m x 2 m column at the left of a 4 m x 4 m box (sph_ros's dam break; the box is
taller than sph_ros's 3 m, which the column never reaches before T_END), particle radius RADIUS
(spacing 2 RADIUS = sph_ros's dx), 2-D, DFSPH, volume-map walls, density and divergence
tolerances 0.1 %, CFL time step (factor 1) capped at 5 ms. Without VISCOSITY the material
keeps SPlisHSPlasH's own viscosity (its Standard model at 0.01 m^2/s): the peer as it ships;
with it, that kinematic viscosity [m^2/s] (fluid and boundary). Two timers: the wall time
between the first and the last time-step callback (initialisation and the first step
excluded) and SPlisHSPlasH's own "SimStep" timer (every step). Prints one JSON line. The
pysplishsplash import segfaults without the LD_PRELOAD on Debian 12.
"""
import json
import os
import re
import sys
import tempfile
import time


def scene(radius: float, t_end: float, box: str, viscosity: float | None) -> dict:
    d = 2.0 * radius
    dfsph = {"minIterations": 2, "maxIterations": 100, "maxError": 0.1,
             "maxIterationsV": 100, "maxErrorV": 0.1, "enableDivergenceSolver": True}
    walls = {"geometryFile": box, "translation": [2.0, 2.0, 0.0], "scale": [4.0, 4.0, 1.0],
             "rotationAxis": [1, 0, 0], "rotationAngle": 0, "isDynamic": False, "isWall": True,
             "mapInvert": True, "mapThickness": 0.0,
             "mapResolution": [int(0.6 / radius), int(0.6 / radius), 20]}
    material = {"id": "Fluid", "density0": 1000}
    if viscosity is not None:
        # SPlisHSPlasH 2.19 reads the viscosity from its model's own block; a top-level
        # "viscosity" key is ignored and leaves its default 0.01 m^2/s
        material.update(viscosityMethod=1, **{"Standard viscosity": {
            "viscosity": viscosity, "viscosityBoundary": viscosity}})
    column = {"denseMode": 0, "start": [0.0, 0.0, -1.0], "end": [1.0 - d, 2.0 - d, 1.0],
              "translation": [radius, radius, 0.0], "scale": [1, 1, 1]}
    return {"Configuration": {"sim2D": True, "particleRadius": radius, "simulationMethod": 4,
                              "gravitation": [0, -9.81, 0], "cflMethod": 1, "cflFactor": 1,
                              "cflMaxTimeStepSize": 0.005, "boundaryHandlingMethod": 2,
                              "stopAt": t_end, "pause": False, "enablePartioExport": False,
                              "enableVTKExport": False, "maxIterations": 100, "maxError": 0.1,
                              "DFSPH": dfsph},
            "Materials": [material], "RigidBodies": [walls], "FluidBlocks": [column]}


def main() -> int:
    radius, t_end = float(sys.argv[1]), float(sys.argv[2])
    viscosity = float(sys.argv[3]) if len(sys.argv) > 3 else None
    import pysplishsplash as sph

    work = tempfile.mkdtemp(prefix="splishsplash_")
    path = os.path.join(work, "dam_break.json")
    box = os.path.join(sys.prefix, "bin", "data", "models", "UnitBox.obj")
    with open(path, "w") as f:
        json.dump(scene(radius, t_end, box, viscosity), f)
    sim = sph.Exec.SimulatorBase()
    sim.init(["splishsplash", "--no-gui", "--stopAt", str(t_end), "--output-dir", work, path],
             "dam_break")
    marks = []          # (wall clock, simulated time) after each step

    def after_step():
        marks.append((time.perf_counter(), sph.TimeManager.getCurrent().getTime()))
        if len(marks) == 1:
            model = sph.Simulation.getCurrent().getFluidModel(0)
            after_step.n = model.numActiveParticles()
            after_step.nu = model.getViscosityBase().getValueFloat(
                sph.Viscosity_Standard.VISCOSITY_COEFFICIENT)

    sim.setTimeStepCB(after_step)
    # its C++ side prints its log and timing summary on descriptor 1: into a file, read back
    sys.stdout.flush()
    saved = os.dup(1)
    log_path = os.path.join(work, "log.txt")
    with open(log_path, "w") as log:
        os.dup2(log.fileno(), 1)
        try:
            sim.run()
        finally:
            sys.stdout.flush()
            os.dup2(saved, 1)
    with open(log_path) as log:
        sums = re.findall(r"Time sum: SimStep: ([0-9.eE+-]+) ms", log.read())
    simstep = float(sums[-1]) / 1000.0 if sums else float("nan")
    (w0, t0), (w1, t1) = marks[0], marks[-1]
    print(json.dumps({"code": "SPlisHSPlasH", "version": getattr(sph, "__version__", "2.19"),
                      "radius": radius, "particles": int(after_step.n), "steps": len(marks),
                      "viscosity": after_step.nu,
                      "sim_s": t1 - t0, "wall_s": w1 - w0,
                      "wall_s_per_sim_s": (w1 - w0) / (t1 - t0),
                      "simstep_s_per_sim_s": simstep / t1}), flush=True)
    return 0            # (its exit handlers may crash after a headless run: the line is out)


if __name__ == "__main__":
    sys.exit(main())
