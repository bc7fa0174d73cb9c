"""What a colcon user gets: package.xml names every ROS package and rosdep key the code and the
tests use, setup.py installs the launch file, the RViz2 view and the parameter file to share/,
the launch file starts the installed executable with the arguments it documents, and the view
shows the node's own topics in its world frame. launch and launch_ros have no wheels: the
launch file is checked as source everywhere, and run where launch is installed.

Also here: the ROS-facing test modules carry the `ros` marker, which .ci/run uses to run them
against the Jazzy wheels as well."""
import ast
import importlib.util
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parents[1]
LAUNCH = REPO / "launch" / "sph_sim.launch.py"
RVIZ = REPO / "rviz" / "sph_sim.rviz"
NO_LAUNCH = ("launch is not installed: no wheel of launch or launch_ros exists on the package "
             "registry (every ROS 2 install has them); the launch file is checked as source")
# rosdep keys of the Python packages that are not ROS packages
PYTHON_KEYS = {"numpy": "python3-numpy", "numba": "python3-numba",
               "matplotlib": "python3-matplotlib", "yaml": "python3-yaml",
               "pytest": "python3-pytest", "hypothesis": "python3-hypothesis"}
# pip-only: no rosdep key (the README says how to install them)
PIP_ONLY = {"rerun", "tbb", "pysplishsplash"}


def depends(kind: str) -> set[str]:
    return {e.text for e in ET.parse(REPO / "package.xml").getroot().iter(kind)}


def imported_top_levels(paths) -> set[str]:
    found = set()
    for path in paths:
        for node in ast.walk(ast.parse(Path(path).read_text())):
            if isinstance(node, ast.Import):
                found |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                found.add(node.module.split(".")[0])
    return found - set(sys.stdlib_module_names)


def is_ros_package(name: str) -> bool:
    return name in ("rclpy", "launch", "launch_ros") or name.endswith(
        ("_msgs", "_srvs", "_interfaces"))


LOCAL = {p.stem for p in (REPO / "test").glob("*.py")} | {"sph_ros"}


def rosdep_keys(names) -> set[str]:
    keys = set()
    for name in names - LOCAL:
        if is_ros_package(name):
            keys.add(name)
        elif name in PYTHON_KEYS:
            keys.add(PYTHON_KEYS[name])
        else:
            assert name in PIP_ONLY, \
                f"{name}: add its rosdep key to package.xml (or say why it has none)"
    return keys


def test_package_xml_names_every_package_the_code_imports():
    code = list((REPO / "sph_ros").rglob("*.py")) + [LAUNCH]
    missing = rosdep_keys(imported_top_levels(code)) - depends("exec_depend")
    assert missing == set()


def test_package_xml_names_what_the_launch_file_and_the_view_start():
    started = {keyword(c, "package") for c in launch_calls("Node")}
    others = {p.value for p in started if isinstance(p, ast.Constant)}   # not PACKAGE itself
    plugins = {d["Class"].split("/")[0] for d in view()["Visualization Manager"]["Displays"]}
    assert others == {"rviz2"}
    assert others | plugins <= depends("exec_depend")


def test_package_xml_names_what_the_tests_use():
    tests = list((REPO / "test").glob("*.py"))
    keys = rosdep_keys(imported_top_levels(tests))
    uses_timeout = any("pytest.mark.timeout" in p.read_text() for p in tests)
    need = {k for k in keys if not is_ros_package(k)} | (
        {"python3-pytest-timeout"} if uses_timeout else set())
    assert need - depends("test_depend") - depends("exec_depend") == set()


def installed(tmp_path) -> Path:
    out = subprocess.run([sys.executable, "setup.py", "-q", "install_data", "-d",
                          str(tmp_path)], cwd=REPO, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    return tmp_path / "share" / "sph_ros"


def test_setup_installs_the_launch_file_the_view_and_the_parameters(tmp_path):
    share = installed(tmp_path)
    for rel, source in (("launch/sph_sim.launch.py", LAUNCH), ("rviz/sph_sim.rviz", RVIZ),
                        ("config/params.yaml", REPO / "sph_ros/config/params.yaml"),
                        ("package.xml", REPO / "package.xml")):
        assert (share / rel).read_bytes() == source.read_bytes(), rel


def launch_calls(name: str) -> list[ast.Call]:
    return [c for c in ast.walk(ast.parse(LAUNCH.read_text())) if isinstance(c, ast.Call)
            and getattr(c.func, "id", None) == name]


def keyword(call: ast.Call, name: str):
    (value,) = [k.value for k in call.keywords if k.arg == name]
    return value


def test_the_launch_file_defines_its_description_and_arguments():
    tree = ast.parse(LAUNCH.read_text())   # valid Python
    assert "generate_launch_description" in {f.name for f in tree.body
                                             if isinstance(f, ast.FunctionDef)}
    arguments = {c.args[0].value for c in launch_calls("DeclareLaunchArgument")}
    assert {"namespace", "use_sim_time", "params_file"} <= arguments
    for name in arguments:   # each documented in the file's docstring
        assert f"    {name}" in ast.get_docstring(tree), name
    nodes = {keyword(c, "executable").value: c for c in launch_calls("Node")}
    setup = (REPO / "setup.py").read_text()
    assert "sph_node = sph_ros.node:run" in setup and "sph_node" in nodes
    # the files it names are the ones setup.py installs
    installed_paths = {"config/params.yaml", "rviz/sph_sim.rviz"}
    named = {"/".join(e.value for e in c.args[0].elts[1:])
             for c in launch_calls("PathJoinSubstitution")}
    assert named == installed_paths


def _launch_installed() -> bool:
    # the repository's own launch/ folder would pass for a namespace package named launch
    try:
        from launch import LaunchDescription  # noqa: F401
    except ImportError:
        return False
    return True


@pytest.mark.ros
@pytest.mark.skipif(not _launch_installed(), reason=NO_LAUNCH)
def test_the_launch_file_builds_its_description():
    from launch import LaunchDescription
    spec = importlib.util.spec_from_file_location("sph_sim_launch", LAUNCH)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    description = module.generate_launch_description()
    assert isinstance(description, LaunchDescription)
    names = {a.name for a in description.get_launch_arguments()}
    assert {"namespace", "use_sim_time", "params_file"} <= names


def view() -> dict:
    return yaml.safe_load(RVIZ.read_text())


@pytest.mark.ros
def test_the_view_shows_the_nodes_topics_in_its_world_frame():
    from sph_ros.bridge.parameters import SPECS
    from sph_ros.bridge.pointcloud import FIELDS
    v = view()["Visualization Manager"]
    assert v["Global Options"]["Fixed Frame"] == SPECS["frame_id"].default
    displays = {d["Class"].split("/")[1]: d for d in v["Displays"]}
    cloud = displays["PointCloud2"]
    assert cloud["Topic"]["Value"] == "particles"          # relative: the launch namespace
    assert cloud["Color Transformer"] == "Intensity" and cloud["Channel Name"] == "pressure"
    assert cloud["Channel Name"] in FIELDS
    walls = displays["Polygon"]
    assert walls["Topic"]["Value"] == "container"
    assert walls["Topic"]["Durability Policy"] == "Transient Local"   # the node latches it
    assert displays["Wrench"]["Topic"]["Value"] == "wall_wrench"
    assert displays["MarkerArray"]["Topic"]["Value"] == "body_markers"   # the bodies
    from sph_ros.bridge.bodies import MARKER_NAMESPACE
    assert displays["MarkerArray"]["Namespaces"] == {MARKER_NAMESPACE: True}
    assert "TF" in displays


def _module_level(tree):
    """The statements that run on import (module level, within module-level if and try)."""
    todo = list(tree.body)
    while todo:
        n = todo.pop()
        yield n
        if isinstance(n, (ast.If, ast.Try)):
            todo += n.body + n.orelse + getattr(n, "finalbody", []) + [
                s for h in getattr(n, "handlers", []) for s in h.body]


def _imported_on_import(path: Path) -> set[str]:
    """Every module a module imports when it is imported (not in functions: lazy imports are
    optional there), relative imports resolved."""
    rel = path.relative_to(REPO).with_suffix("")
    parts = list(rel.parts)
    package = parts[:-1] if parts[-1] != "__init__" else parts[:-1]
    found = set()
    for n in _module_level(ast.parse(path.read_text())):
        if isinstance(n, ast.Import):
            found |= {a.name for a in n.names}
        elif isinstance(n, ast.ImportFrom):
            base = n.module or ""
            if n.level:
                base = ".".join(package[:len(package) - n.level + 1] + ([base] if base else []))
            found |= {base} | {f"{base}.{a.name}" for a in n.names}
    return found


def _ros_parts_of_sph_ros() -> set[str]:
    """The sph_ros modules that need the ROS wheels to import: those that import a ROS
    package on import, themselves or through another sph_ros module."""
    def name(p):
        parts = list(p.relative_to(REPO).with_suffix("").parts)
        return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
    imports = {name(p): _imported_on_import(p) for p in (REPO / "sph_ros").rglob("*.py")}
    ros = {m for m, targets in imports.items()
           if any(is_ros_package(t.split(".")[0]) for t in targets)}
    grown = True
    while grown:
        more = {m for m, targets in imports.items() if targets & ros} - ros
        grown, ros = bool(more), ros | more
    return ros


ROS_PARTS = _ros_parts_of_sph_ros()


def _is_ros_module(module: str) -> bool:
    return is_ros_package(module.split(".")[0]) or module in ROS_PARTS or \
        module in ("test_node", "test_node_process", "test_clock_and_frames")


def _imports_ros(node) -> bool:
    for n in ast.walk(node):
        if isinstance(n, ast.Import) and any(_is_ros_module(a.name) for a in n.names):
            return True
        if isinstance(n, ast.ImportFrom) and n.module and (
                _is_ros_module(n.module) or
                any(_is_ros_module(f"{n.module}.{a.name}") for a in n.names)):
            return True
    return False


def _ros_names(tree) -> set[str]:
    """Names bound at module level to ROS things (imports, pytest.importorskip("rclpy"))."""
    names = set()
    for n in tree.body:
        if isinstance(n, (ast.Import, ast.ImportFrom)) and _imports_ros(n):
            names |= {(a.asname or a.name).split(".")[0] for a in n.names}
        elif isinstance(n, ast.Assign) and isinstance(n.value, ast.Call) and any(
                isinstance(a, ast.Constant) and a.value == "rclpy" for a in n.value.args):
            names |= {t.id for t in n.targets if isinstance(t, ast.Name)}
    return names


def _uses_ros(node, names) -> bool:
    """Uses a ROS name, imports ROS, or runs the node or a ROS tool (a module name string)."""
    if _imports_ros(node):
        return True
    for n in ast.walk(node):
        if isinstance(n, ast.Name) and n.id in names:
            return True
        if isinstance(n, ast.Constant) and isinstance(n.value, str) and \
                n.value in ROS_PARTS and n.value.startswith(("sph_ros.node", "sph_ros.cli.")):
            return True
    return False


def _marked_ros(decorators) -> bool:
    return any(isinstance(a, ast.Attribute) and a.attr == "ros"
               for d in decorators for a in ast.walk(d))


def unmarked_ros_tests(tree) -> list[str]:
    """The tests of a module that talk to ROS without the `ros` marker: the module's
    pytestmark covers all of them, else each test needs @pytest.mark.ros."""
    for n in tree.body:
        if isinstance(n, ast.Assign) and any(getattr(t, "id", None) == "pytestmark"
                                             for t in n.targets) and _marked_ros([n.value]):
            return []
    names = _ros_names(tree)
    helpers = [n for n in tree.body if isinstance(n, (ast.FunctionDef, ast.ClassDef))
               and not n.name.startswith("test_")]
    names |= {h.name for h in helpers if _uses_ros(h, names)}   # helpers that use ROS
    return [n.name for n in tree.body if isinstance(n, ast.FunctionDef)
            and n.name.startswith("test_") and _uses_ros(n, names)
            and not _marked_ros(n.decorator_list)]


def test_the_marker_check_finds_an_unmarked_ros_test():
    code = ("import pytest\nfrom std_msgs.msg import Header\n"
            "def helper():\n    return Header()\n"
            "def test_a():\n    helper()\n"
            "@pytest.mark.ros\ndef test_b():\n    helper()\n"
            "def test_c():\n    assert 1\n")
    assert unmarked_ros_tests(ast.parse(code)) == ["test_a"]
    assert unmarked_ros_tests(ast.parse("import pytest\npytestmark = pytest.mark.ros\n" +
                                        code)) == []


def test_every_ros_facing_test_is_marked_ros():
    unmarked = {p.name: unmarked_ros_tests(ast.parse(p.read_text()))
                for p in sorted((REPO / "test").glob("test_*.py"))}
    assert {k: v for k, v in unmarked.items() if v} == {}
    cfg = (REPO / "setup.cfg").read_text()
    assert "markers =" in cfg and "ros:" in cfg                 # registered
    assert "-m ros" in (REPO / ".ci" / "run").read_text()       # and run against Jazzy too
