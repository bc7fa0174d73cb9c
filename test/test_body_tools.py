"""Bodies in the tools: a recording holds each body's outline (read back exactly as logged, by
rerun's own reader) and verifies; sph_render draws them; sph_run runs the body scenes and
reports their state."""
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from sph_ros.bridge.rerun_log import RerunLog
from sph_ros.cli import render
from sph_ros.core import Simulation

pytestmark = pytest.mark.timeout(180)

REPO = Path(__file__).resolve().parents[1]
RERUN = Path(sys.executable).with_name("rerun")


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    """The paddle scene recorded for three frames, and the paddle's outline at each."""
    path = tmp_path_factory.mktemp("rec") / "paddle.rrd"
    sim = Simulation.from_scene("paddle", dx=0.04, solver="dfsph")
    log = RerunLog(f"save:{path}", rate=1000.0)
    outlines = []
    for _ in range(3):
        sim.advance(0.05)
        log.log(sim, sim.diagnostics(), force=True)
        outlines.append(sim.to_world(sim.body_outline("paddle")))
    log.close()
    return path, outlines


def test_a_recording_holds_the_bodies_as_they_were(recording):
    path, outlines = recording
    snaps = render.read_recording(str(path))
    assert len(snaps) == 3
    for snap, outline in zip(snaps, outlines):
        assert list(snap.bodies) == ["paddle"]
        np.testing.assert_array_equal(snap.bodies["paddle"], outline.astype(np.float32))
    # the paddle moved between the frames
    assert snaps[2].bodies["paddle"][:, 0].min() > snaps[0].bodies["paddle"][:, 0].min()
    out = subprocess.run([str(RERUN), "rrd", "verify", str(path)], capture_output=True,
                         text=True, timeout=60)
    assert out.returncode == 0, out.stdout + out.stderr


def test_sph_render_draws_the_bodies(recording, tmp_path):
    import matplotlib.image as mpimg
    path, _ = recording
    snaps = render.read_recording(str(path))
    strip = tmp_path / "strip.png"
    render.render_strip(snaps[:1], str(strip), "speed", 0.04, None)
    plain = tmp_path / "plain.png"
    snaps[0].bodies = {}
    render.render_strip(snaps[:1], str(plain), "speed", 0.04, None)
    with_body, without = mpimg.imread(strip)[..., :3], mpimg.imread(plain)[..., :3]
    # the paddle is drawn over the liquid in grey: the pictures differ where it stands
    assert np.abs(with_body - without).max() > 0.3


def test_sph_run_runs_a_body_scene_and_reports_its_bodies(tmp_path):
    out_json = tmp_path / "run.json"
    out = subprocess.run([sys.executable, "-m", "sph_ros.cli.run", "--scene", "floating_box",
                          "--dx", "0.04", "--solver", "dfsph", "--duration", "0.1", "--json",
                          str(out_json), "--quiet"], cwd=REPO, capture_output=True, text=True,
                         env={**os.environ, "PYTHONPATH": str(REPO)}, timeout=300)
    assert out.returncode == 0, out.stderr
    summary = json.loads(out_json.read_text())["summary"]
    assert summary["body_box_x"] == pytest.approx(1.0, abs=0.01)
    weight = 0.5 * 1000.0 * 0.4 * 0.2 * 9.81
    # it floats: held up by about its weight (the last frame, 1/60 s, still heaves)
    assert summary["body_box_force_y"] == pytest.approx(weight, rel=0.3)
