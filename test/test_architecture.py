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
                          "--duration", "0.05", "--json", str(out_json), "--quiet"], cwd=ROOT,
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
