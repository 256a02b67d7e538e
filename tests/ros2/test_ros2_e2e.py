"""Case 1 end to end over ROS 2: ``ros2-sim case1`` and the node as two processes.

The two processes run on a ROS_DOMAIN_ID of this test's own with discovery limited to this
machine; each is bounded in time and stopped at the end (:func:`springskin.ros2.demo.run_demo`).
The simulator runs case 1 for its whole duration (32 s of simulated time at t_s = 1 ms, the
node at 100 Hz on /clock), in lockstep, faster than real time (about 20 s of wall time here).

Tolerances, and why:

* against the same loop in one process (:mod:`springskin.ros2.reference`: the node's tick at
  100 Hz in the simulator): 1 cm on the path errors and 1 cm on the clearance. The transport
  rounds readings to float32 and, now and then, the node's timer fires before a tick's data
  have arrived, so it uses the previous period's (measured: at most 1.2 mm on the metrics,
  8 mm on the trajectory);
* against ``springskin run case1`` (the controller at 1 kHz, the ideal sensors' nearest-point
  directions): 5 cm on the path errors, 0.2 s on the return time. Over ROS 2 the command is
  held for 10 ms and each reading's direction is its sensor's axis, as a Range message has it
  (measured: 1.4 cm on the RMS and maximum errors, 0.02 s on the return time).
"""

from __future__ import annotations

import json
import os

import numpy as np
import pytest

pytest.importorskip("rclpy", reason="rclpy is not installed (extra 'ros2', Python 3.11)")

from springskin.analysis.metrics import run_metrics  # noqa: E402
from springskin.ros2.config import load_config  # noqa: E402
from springskin.ros2.reference import simulate_node_in_process  # noqa: E402
from springskin.sim.scenario import resolve_scenario  # noqa: E402

KEYS = ("path_rms_error_m", "path_max_error_m", "min_clearance_m")


@pytest.fixture(scope="module")
def over_ros(tmp_path_factory: pytest.TempPathFactory) -> tuple:
    """``springskin ros2-demo case1 --out DIR``, as a user runs it."""
    from typer.testing import CliRunner

    from springskin.cli import app

    scn = resolve_scenario("case1")
    out = tmp_path_factory.mktemp("ros2-demo")
    args = ["ros2-demo", "case1", "--out", str(out), "--domain-id", str(1 + os.getpid() % 100)]
    res = CliRunner().invoke(app, args)
    assert res.exit_code == 0, res.output
    return scn, out, json.loads((out / "metrics.json").read_text())


def test_case1_over_ros2_runs_its_whole_duration_without_collision(over_ros: tuple) -> None:
    scn, out, res = over_ros
    assert res["collisions"] == 0 and res["self_collisions"] == 0
    assert res["steps"] == scn.steps == 32000
    assert res["duration_s"] == pytest.approx(32.0)
    assert res["ros2"]["exchanges"] == 3199  # every period but tick 0 answered by the node
    assert res["final_error_m"] < 0.01
    assert (out / "node.toml").exists() and (out / "trajectory.npz").exists()


def test_case1_over_ros2_matches_the_same_loop_in_one_process(over_ros: tuple) -> None:
    scn, out, res = over_ros
    ref = simulate_node_in_process(scn, load_config(out / "node.toml"))
    m = run_metrics(ref)
    for key in KEYS:
        assert res[key] == pytest.approx(m[key], abs=0.01), key
    with np.load(out / "trajectory.npz") as rec:
        x = rec["youbot/x"]
    assert np.abs(x - ref.robots[0].rec["x"]).max() < 0.03


def test_case1_over_ros2_matches_the_in_process_run(over_ros: tuple) -> None:
    scn, out, res = over_ros
    m = json.loads((out / "in_process_metrics.json").read_text())  # `springskin run`'s
    assert m["collisions"] == res["collisions"] == 0
    for key in ("path_rms_error_m", "path_max_error_m"):
        assert res[key] == pytest.approx(m[key], abs=0.05), key
    assert res["return_time_s"] == pytest.approx(m["return_time_s"], abs=0.2)
    assert res["min_clearance_m"] > 0.1  # the sphere is passed at a distance


TOF_SCENE = """
name = "ros2-tof"
t_s = 0.002
duration = 4.0
mode = "kinematic"
seed = 3
[sensor_model]
kind = "vl53l5cx-8x8"
self_sensing = false
[[robot]]
name = "youbot"
skin = "base8"
skin_params = { rest_length = 0.9, threshold = 0.4, range = 1.0 }
initial_q = [0, 0, 0, 0, 1.4, 1.0, 0.5, 0]
controller = "nsb-arctan"
task = "planar"
params = { gamma_o = 1.0, gamma_g = 2.0, K = 20.0, eps = 0.08 }
[robot.path]
points = [[0, 0], [2.0, 0]]
speed = 0.5
[[obstacle]]
name = "sphere"
type = "sphere"
size = [0.15]
pos = [1.2, 0.1, 0.15]
"""


@pytest.mark.parametrize("mode", ["dynamic", "kinematic"])
def test_a_time_of_flight_skin_over_ros2_sends_zone_images_and_matches_one_process(
    tmp_path, mode: str
) -> None:
    """``ros2-demo SCENE --sensor-model vl53l5cx-8x8`` (a short scene): zone images at 15 Hz.

    The node runs the skin's memory from the images (on by default with zone inputs), as the
    run in one process does from its frames.
    """
    from typer.testing import CliRunner

    from springskin.cli import app

    scene = tmp_path / "tof.toml"
    scene.write_text(TOF_SCENE.replace('mode = "kinematic"', f'mode = "{mode}"'))
    out = tmp_path / "demo"
    args = ["ros2-demo", str(scene), "--out", str(out), "--sensor-model", "vl53l5cx-8x8"]
    args += ["--domain-id", str(1 + (os.getpid() + 3) % 100)]
    res = CliRunner().invoke(app, args)
    assert res.exit_code == 0, res.output
    cfg = load_config(out / "node.toml")
    assert {cfg.inputs.of(s).kind for s in ("base_front", "base_left")} == {"zones-image"}
    assert cfg.robot.memory.enabled is True  # as in one process
    ros = json.loads((out / "metrics.json").read_text())
    one = json.loads((out / "in_process_metrics.json").read_text())
    assert ros["ros2"]["exchanges"] == 399
    # 8 sensors at 15 Hz for 4 s, each frame published once: about 8 * 60
    assert 8 * 55 <= ros["ros2"]["zone_frames"] <= 8 * 61
    assert ros["ros2"]["zero_answers"] == 0  # the node never had to stop the robot
    assert ros["ros2"]["memory_points_max"] >= 20  # the node remembered the sphere
    assert ros["collisions"] == one["collisions"] == 0
    assert one["min_clearance_m"] < 0.5  # the sphere is close enough to be avoided
    for key in KEYS:
        assert ros[key] == pytest.approx(one[key], abs=0.02), key
    # the node's loop in one process (100 Hz, its memory fed the same frames as millimetres):
    # only the transport differs (measured: 0.03 mm on these metrics)
    from springskin.sim.scenario import load_scenario
    from springskin.sim.variants import with_sensor_model

    ref = run_metrics(
        simulate_node_in_process(with_sensor_model(load_scenario(scene), "vl53l5cx-8x8"), cfg)
    )
    for key in KEYS:
        assert ros[key] == pytest.approx(ref[key], abs=0.005), key


def test_case1_with_8x8_zone_images_over_ros2_holds_as_in_one_process(tmp_path) -> None:
    """``ros2-demo case1 --sensor-model vl53l5cx-8x8``: the whole case, as issue #27 asks.

    Each base and arm sensor is a zone-image topic at its own unsynchronised 15 Hz, stamped at
    the frame's sample time; the node runs the skin's memory from the images. No contact, and
    within 2 cm of the same sensor model in one process (measured: 1 mm on the clearance,
    2.3 mm on the maximum path error; about 25 s of exchanges on an idle 2-core machine).
    """
    from typer.testing import CliRunner

    from springskin.cli import app

    out = tmp_path / "demo"
    args = ["ros2-demo", "case1", "--out", str(out), "--sensor-model", "vl53l5cx-8x8"]
    args += ["--domain-id", str(1 + (os.getpid() + 7) % 100)]
    res = CliRunner().invoke(app, args)
    assert res.exit_code == 0, res.output
    cfg = load_config(out / "node.toml")
    assert {cfg.inputs.of(s).kind for s in ("base_front", "base_left")} == {"zones-image"}
    assert cfg.robot.memory.enabled is True
    ros = json.loads((out / "metrics.json").read_text())
    one = json.loads((out / "in_process_metrics.json").read_text())
    assert ros["steps"] == 32000 and ros["ros2"]["exchanges"] == 3199
    assert ros["ros2"]["zero_answers"] == 0
    assert ros["ros2"]["memory_points_max"] >= 20  # the node remembered the sphere
    assert ros["collisions"] == one["collisions"] == 0
    assert ros["self_collisions"] == one["self_collisions"] == 0
    assert ros["final_error_m"] < 0.01
    for key in KEYS:
        assert ros[key] == pytest.approx(one[key], abs=0.02), key
