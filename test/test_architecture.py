"""Data flows core -> bridge -> node: the core and the headless runner load no ROS and no rerun."""
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_core_and_sph_run_import_neither_rclpy_nor_rerun():
    code = ("import sys, sph_ros.core, sph_ros.cli.run; "
            "bad = [m for m in sys.modules if m.split('.')[0] in ('rclpy', 'rerun')]; "
            "print(bad); sys.exit(1 if bad else 0)")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                         env={**os.environ, "PYTHONPATH": ROOT})
    assert out.returncode == 0, out.stdout + out.stderr


def test_sph_run_runs_a_scene_and_writes_json(tmp_path):
    out_json = tmp_path / "run.json"
    out = subprocess.run([sys.executable, "-m", "sph_ros.cli.run", "--scene", "tank", "--dx", "0.1",
                          "--duration", "0.05", "--warm-up", "0.05", "--json", str(out_json),
                          "--quiet"], cwd=ROOT,
                         capture_output=True, text=True, env={**os.environ, "PYTHONPATH": ROOT},
                         timeout=300)
    assert out.returncode == 0, out.stderr
    import json
    data = json.loads(out_json.read_text())
    assert data["summary"]["time"] == 0.05 and data["summary"]["n"] == 200
    assert len(data["frames"]) == 3
    bad = subprocess.run([sys.executable, "-m", "sph_ros.cli.run", "--set", "dx=-1"], cwd=ROOT,
                         capture_output=True, text=True, env={**os.environ, "PYTHONPATH": ROOT})
    assert bad.returncode == 2 and "SimConfig.dx" in bad.stderr


# Runs both solvers' dam break for a few steps, then lists the package's compiled functions
# that compiled in this process (numba counts a compile from scratch as a cache miss).
_COMPILED_HERE = """
import sys
from numba.core.registry import CPUDispatcher
from sph_ros.core.kernels import specialise
from sph_ros.core.simulation import Simulation
for solver in ("dfsph", "wcsph"):
    Simulation.from_scene("dam_break", dx=0.05, solver=solver).advance(0.05)
compiled = []
for module in [m for name, m in sys.modules.items() if name.startswith("sph_ros")]:
    for name, obj in vars(module).items():
        variants = obj._variants.items() if isinstance(obj, specialise) else (
            [((), obj)] if isinstance(obj, CPUDispatcher) else [])
        compiled += [f"{module.__name__}.{name}{key}" for key, fn in variants
                     if sum(fn.stats.cache_misses.values())]
print(sorted(set(compiled)))
"""


def test_a_second_process_compiles_nothing():
    # cache=True must hold for every pass: a pass that misses numba's cache compiles again in
    # every process (a node's first step, every sph_run) and appends to the cache's index
    run = [sys.executable, "-c", _COMPILED_HERE]
    env = {**os.environ, "PYTHONPATH": ROOT}
    first = subprocess.run(run, cwd=ROOT, capture_output=True, text=True, env=env, timeout=600)
    assert first.returncode == 0, first.stderr
    second = subprocess.run(run, cwd=ROOT, capture_output=True, text=True, env=env, timeout=600)
    assert second.returncode == 0, second.stderr
    assert second.stdout.strip() == "[]"


# ---- the core's one-way data path, checked on the source -----------------------------------
def _modules(*parts):
    import pathlib
    return sorted(pathlib.Path(ROOT, *parts).rglob("*.py"))


def test_solvers_never_reach_back_into_the_simulation():
    # Simulation -> solver -> Fluid: a solver gets the Fluid and nothing else
    import ast
    for path in _modules("sph_ros", "core", "solvers"):
        tree = ast.parse(path.read_text())
        names = {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)}
        imports = {a.name for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)
                   for a in n.names}
        assert "sim" not in names and "Simulation" not in imports, path


def test_no_function_in_the_core_is_over_60_lines():
    import ast
    long = []
    for path in _modules("sph_ros", "core"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                if node.end_lineno - node.lineno + 1 > 60:
                    long.append(f"{path.name}:{node.name}")
    assert long == []


def test_no_module_touches_another_objects_private_members():
    # obj._x is only ever self._x or cls._x
    import ast
    bad = []
    for path in _modules("sph_ros"):
        for node in ast.walk(ast.parse(path.read_text())):
            if (isinstance(node, ast.Attribute) and node.attr.startswith("_")
                    and not node.attr.startswith("__")
                    and not (isinstance(node.value, ast.Name) and node.value.id in ("self", "cls"))
                    and not (isinstance(node.value, ast.Name) and node.value.id == "os"
                             and node.attr == "_exit")):   # a public function of os
                bad.append(f"{path.name}:{node.lineno} .{node.attr}")
    assert bad == []
