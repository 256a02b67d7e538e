"""``springskin robot check FILE [--write]`` and the allowed-collision matrix file it writes."""

from __future__ import annotations

import tomllib
import warnings
from pathlib import Path

import pytest
from typer.testing import CliRunner

from ros_robots import write_ros_package
from springskin.cli import app
from springskin.errors import InvalidFile
from springskin.robot.collision import acm_path, compute_acm, read_acm
from springskin.robot.resolve import RobotFileWarning, resolve_robot

runner = CliRunner()


@pytest.fixture(autouse=True)
def _cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("SPRINGSKIN_CACHE_DIR", str(tmp_path / "cache"))


def test_robot_check_prints_what_was_decided_and_writes_the_matrix(tmp_path: Path) -> None:
    urdf = write_ros_package(tmp_path / "ws")
    res = runner.invoke(app, ["robot", "check", str(urdf), "--write", "--samples", "300"])
    assert res.exit_code == 0, res.output
    out = " ".join(res.output.split())
    for word in (
        "finger_r", "mimic", "controlled", "default", "gripper_tcp", "candidates",
        "antenna_link", "converted", "upper_arm_link", "covered", "wrote",
    ):  # fmt: skip
        assert word in out, word  # (the tables wrap at the test console's 80 columns)
    acm = tomllib.loads(acm_path(urdf).read_text())
    pairs = {tuple(p["links"]): p["reason"] for p in acm["pair"]}
    assert pairs[("upper_arm_link", "forearm_link")] == "default"  # touches by construction
    assert pairs[("finger_left", "finger_right")] == "default"  # a closed gripper
    assert pairs[("elbow_link", "forearm_link")] == "adjacent"
    # every later load reads the file beside the robot
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RobotFileWarning)
        rm = resolve_robot(urdf)
    assert any("rosarm.urdf.acm.toml" in n for n in rm.notes)
    assert ("upper_arm_link", "forearm_link") in rm.excluded


def test_the_matrix_classifies_pairs_as_moveit_does(tmp_path: Path) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RobotFileWarning)
        rm = resolve_robot(write_ros_package(tmp_path / "ws"), acm=None)
    acm = compute_acm(rm.model, 400, 1, full_q=rm.full_q, q_min=rm.info.q_min, q_max=rm.info.q_max)
    why = acm.pairs
    # the torso and the upper arm meet in some poses only: neither allowed nor "never", so a
    # fold into the torso is counted; the base box on the floor is never reached
    assert ("torso_link", "upper_arm_link") not in why
    assert why[("base_link", "upper_arm_link")] == "never"
    assert acm.count("adjacent") >= 8 and acm.count("never") > 0
    assert set(acm.allowed) == {p for p, w in why.items() if w in ("adjacent", "default", "always")}


def test_a_bad_matrix_file_names_the_pair(tmp_path: Path) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RobotFileWarning)
        rm = resolve_robot(write_ros_package(tmp_path / "ws"), acm=None)
    bad = tmp_path / "bad.acm.toml"
    bad.write_text('[[pair]]\nlinks = ["upper_arm_link", "nope"]\nreason = "default"\n')
    with pytest.raises(InvalidFile, match=r"pair\[0\]\.links"):
        read_acm(bad, rm.model)
    bad.write_text('[[pair]]\nlinks = ["upper_arm_link", "forearm_link"]\nreason = "often"\n')
    with pytest.raises(InvalidFile, match=r"pair\[0\]\.reason"):
        read_acm(bad, rm.model)
