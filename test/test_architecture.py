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


# ---- the import graph: no circle, no import from a higher layer ----------------------------
# Layers from the bottom: what a module may import is in its own layer or below.
LAYERS = {"core": 0, "options": 0, "bridge": 1, "node": 2, "bench": 3, "cli": 4}


def _module_name(path) -> str:
    import pathlib
    rel = pathlib.Path(path).relative_to(ROOT).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _imports(path) -> set[str]:
    """The sph_ros modules a module imports (anywhere in it, TYPE_CHECKING and function-level
    imports included), with the packages Python runs to reach them."""
    import ast
    import pathlib
    name = _module_name(path)
    package = name if pathlib.Path(path).name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(pathlib.Path(path).read_text())):
        if isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[:len(package.split(".")) - node.level + 1]
                base = ".".join(up + ([base] if base else []))
            targets = [base] + [f"{base}.{a.name}" for a in node.names]
        elif isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        else:
            continue
        for target in targets:
            if not target.startswith("sph_ros"):
                continue
            parts = target.split(".")
            # the module itself and every package on the way, less those the importer is in
            for k in range(2, len(parts) + 1):
                found.add(".".join(parts[:k]))
    known = {_module_name(p) for p in _modules("sph_ros")}
    ancestors = {".".join(name.split(".")[:k]) for k in range(1, len(name.split(".")) + 1)}
    return (found & known) - ancestors


def _import_graph() -> dict[str, set[str]]:
    return {_module_name(p): _imports(p) for p in _modules("sph_ros")}


def _cycle(graph):
    """One import circle as a list of modules, or None."""
    state, stack = {}, []

    def visit(m):
        state[m] = "open"
        stack.append(m)
        for n in sorted(graph.get(m, ())):
            if state.get(n) == "open":
                return stack[stack.index(n):] + [n]
            if n not in state:
                found = visit(n)
                if found:
                    return found
        stack.pop()
        state[m] = "done"
        return None

    for m in sorted(graph):
        if m not in state:
            found = visit(m)
            if found:
                return found
    return None


def test_the_cycle_finder_finds_a_circle():
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": set()}) is None


def test_no_import_circle_in_sph_ros():
    assert _cycle(_import_graph()) is None


def _layer(module: str) -> int:
    parts = module.split(".")
    return LAYERS[parts[1]] if len(parts) > 1 else max(LAYERS.values())


def test_no_module_imports_from_a_higher_layer():
    graph = _import_graph()
    assert all(len(m.split(".")) == 1 or m.split(".")[1] in LAYERS for m in graph), \
        "a new top-level part of sph_ros needs its layer in LAYERS"
    climbs = sorted(f"{m} -> {n}" for m, targets in graph.items() for n in targets
                    if _layer(n) > _layer(m))
    assert climbs == []


def test_options_import_nothing_of_the_package():
    # shared by the tools and the benchmarks, so it sits below both and leans on neither
    assert _import_graph()["sph_ros.options"] == set()


def test_the_solver_registry_lists_the_configs_solver_names():
    from sph_ros.core.config import SOLVERS
    from sph_ros.core.solver_names import SOLVER_NAMES
    from sph_ros.core.solvers import SOLVERS as REGISTRY
    assert tuple(REGISTRY) == SOLVER_NAMES == SOLVERS


# ---- size: one idea per class ---------------------------------------------------------------
MAX_CLASS_LINES = 400


def test_no_class_in_sph_ros_is_over_400_lines():
    import ast
    long = []
    for path in _modules("sph_ros"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ClassDef):
                lines = node.end_lineno - min([node.lineno] + [d.lineno for d in
                                                               node.decorator_list]) + 1
                if lines > MAX_CLASS_LINES:
                    long.append(f"{path.relative_to(ROOT)}:{node.name} ({lines} lines)")
    assert long == []


# ---- one source for every ROS distro -------------------------------------------------------
def test_the_rclpy_api_that_differs_between_distros_is_used_only_through_compat():
    # Jazzy's rclpy has no `with rclpy.init()`, `with node` or `with executor`; the event
    # callbacks moved from rclpy.qos_event to rclpy.event_handler after Humble
    import ast
    bad = []
    for path in _modules("sph_ros"):
        if path.name == "compat.py":
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and \
                    node.func.attr == "init" and getattr(node.func.value, "id", "") == "rclpy":
                bad.append(f"{path.name}:{node.lineno} rclpy.init")
            if isinstance(node, ast.ImportFrom) and node.module in ("rclpy.event_handler",
                                                                    "rclpy.qos_event"):
                bad.append(f"{path.name}:{node.lineno} {node.module}")
            if isinstance(node, ast.With):
                for item in node.items:
                    call = item.context_expr
                    name = getattr(getattr(call, "func", None), "id", None) or getattr(
                        getattr(call, "func", None), "attr", None)
                    if name in ("SphSim", "SingleThreadedExecutor", "MultiThreadedExecutor",
                                "create_node", "init"):
                        bad.append(f"{path.name}:{node.lineno} with {name}(...)")
    assert bad == []
