"""SkinController: the tick in two phases, typed parameters, and errors that name the parameter."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import springskin
from springskin import Combination, ControllerParams, Gains, SkinController, Springs, Target
from springskin.control import Limits, TickInput, make_controller
from springskin.errors import InvalidName, InvalidParameter, SpringskinError, UnsupportedRobot
from springskin.robot.kinematics import MujocoKinematics
from springskin.robot.skin import preset

Q = np.array([0.1, -0.2, 0.3, 0.2, 0.9, 0.8, 0.4, 0.1])


def _readings(N: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    d = rng.uniform(0.05, 1.2, N)
    d[::5] = np.inf
    v = rng.normal(size=(N, 3))
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    valid = np.ones(N, bool)
    valid[3] = False
    return d, v, valid


@pytest.mark.parametrize("name", ["nsb-linear", "nsb-arctan", "apf"])
def test_step_equals_the_hand_written_tick(name: str) -> None:
    ctl = SkinController("youbot", "full17", name, params={"eps": 0.05, "K": 30.0})
    kin = MujocoKinematics("youbot")
    skin = preset("full17", kin.info.link_names)
    limits = Limits(ctl.robot.qdot_max, kin.info.q_min, kin.info.q_max)
    ref = make_controller(name, n=8, limits=limits, dt=0.001, eps=0.05, K=30.0)
    d, v, valid = _readings(17)
    for k in range(3):
        q = Q + 0.05 * k
        x_d = np.array([0.4, 0.1, 0.3]) + 0.01 * k
        twist = np.array([0.1, 0, 0, 0, 0, 0.0])
        sp = ctl.prepare(q)
        got = ctl.step(d, v, valid, Target(x_d, twist), 0.1 * k)
        sp_ref, fp = kin.tick(q, skin, "ee")
        assert np.array_equal(sp.pos, sp_ref.pos) and np.array_equal(sp.jac, sp_ref.jac)
        R_d = ctl._R_hold
        inp = TickInput(
            q, sp_ref.pos, sp_ref.jac, d, v, valid, skin.rest_length, skin.threshold,
            skin.enabled, fp.pos, fp.R, fp.jac, x_d, R_d, twist, 0.1 * k,
        )  # fmt: skip
        want = ref.step(inp)
        assert np.array_equal(got.qdot, want.qdot)
        assert got.diagnostics.lam == want.diagnostics.lam
    assert np.any(got.qdot != 0)


def test_repr_shows_springs_combination_and_gains() -> None:
    ctl = SkinController(
        "youbot",
        "base8",
        "nsb-arctan",
        params=ControllerParams(Gains(1.5, 2.5), Combination("arctan", K=40.0)),
        springs=Springs(rest_length=0.8, threshold=0.35, range=1.0),
        task="planar",
    )
    text = repr(ctl)
    for part in ("f=0.35", "r_k=0.8", "Combination('arctan', K=40)", "gamma_o=1.5", "gamma_g=2.5"):
        assert part in text, text
    assert "frame='base_center'" in text and "N=8" in text
    assert np.all(ctl.skin.threshold == 0.35)


def test_a_flat_table_and_typed_parameters_build_the_same_controller() -> None:
    flat = SkinController("youbot", "base8", "nsb-linear", params={"gamma_g": 3.0, "eps": 0.1})
    typed = SkinController(
        "youbot",
        "base8",
        "nsb-linear",
        params=ControllerParams(Gains(gamma_g=3.0), Combination("linear", eps=0.1)),
    )
    assert flat.params == typed.params
    assert flat.controller.gamma_g == 3.0 and flat.controller.combination.eps == 0.1


def test_a_position_target_is_a_target_with_zero_twist() -> None:
    ctl = SkinController("youbot", "full17")
    d, v, valid = _readings(17)
    ctl.prepare(Q)
    a = ctl.step(d, v, valid, np.array([0.5, 0.0, 0.3]))
    b = ctl.step(d, v, valid, Target(np.array([0.5, 0.0, 0.3]), np.zeros(6)))
    assert np.array_equal(a.qdot, b.qdot)
    # lists are accepted too (converted once)
    c = ctl.step(list(d), v.tolist(), valid.tolist(), [0.5, 0.0, 0.3])
    assert np.array_equal(a.qdot, c.qdot)


def test_the_pose_task_holds_the_first_orientation_unless_told() -> None:
    ctl = SkinController("youbot", "full17", task="pose")
    N = ctl.N
    far = (np.full(N, np.inf), np.tile([1.0, 0, 0], (N, 1)), np.ones(N, bool))
    fp = None
    ctl.prepare(Q)
    fp = ctl.frame_pose
    cmd = ctl.step(*far, Target(fp.pos.copy()))
    assert np.allclose(cmd.qdot, 0, atol=1e-9)  # a met task gives zero velocity
    ctl.hold_orientation(np.eye(3))
    ctl.reset()
    ctl.prepare(Q)
    assert np.linalg.norm(ctl.step(*far, Target(fp.pos.copy())).qdot) > 1e-3


def test_any_robot_file_drives(arm3_xml: Path) -> None:
    ctl = SkinController(arm3_xml, "auto:12", springs=Springs(0.25, 0.1, 0.5))
    assert ctl.n == 3 and ctl.N == 12 and ctl.frame == "tool"
    assert np.allclose(ctl.limits.qdot_max, [1.5, 1.5, 2.0])
    sp = ctl.prepare(np.array([0.0, 0.3, 0.5]))
    assert sp.pos.shape == (12, 3) and sp.jac.shape == (12, 3, 3)
    x = ctl.frame_pose.pos
    d, v, valid = np.full(12, np.inf), np.zeros((12, 3)), np.ones(12, bool)
    cmd = ctl.step(d, v, valid, Target(x + [0.0, 0.0, 0.02]))
    assert cmd.diagnostics.lam == 0.0
    # moving up: the Jacobian row of z times qdot is positive
    assert (ctl.frame_pose.jac[:3] @ cmd.qdot)[2] > 0


@pytest.mark.parametrize(
    ("kwargs", "error", "names"),
    [
        ({"controller": "nope"}, InvalidName, "unknown controller 'nope'"),
        ({"params": {"gamma_o": -1.0}}, InvalidParameter, "gains.gamma_o"),
        ({"params": {"eps": 0.0}}, InvalidParameter, "combination.eps"),
        ({"params": {"dls_dampin": 0.1}}, InvalidParameter, "dls_dampin"),
        ({"params": 3}, InvalidParameter, "params"),
        ({"skin": "auto:x"}, InvalidParameter, "skin"),
        ({"skin": "fur"}, InvalidName, "unknown skin"),
        ({"frame": "hand"}, InvalidName, "unknown frame 'hand'"),
        ({"task": "walk"}, InvalidName, "unknown task 'walk'"),
        ({"robot": "robots/none.xml"}, SpringskinError, "no such robot file"),
        ({"robot": 42}, InvalidName, "unknown robot model"),
        ({"springs": Springs(rest_length=0.2)}, InvalidParameter, "springs: expected threshold"),
        ({"limits": "fast"}, InvalidParameter, "limits"),
        ({"controller": "nsb-arctan", "params": ControllerParams(
            combination=Combination("linear", eps=0.1))}, InvalidParameter, "combination.kind"),
    ],
)  # fmt: skip
def test_errors_name_the_parameter(kwargs: dict, error: type, names: str) -> None:
    base = {"robot": "youbot", "skin": "base8"}
    with pytest.raises(error, match=names):
        SkinController(**(base | kwargs))


def test_parameter_groups_validate_themselves() -> None:
    with pytest.raises(InvalidParameter, match="springs.threshold: expected f <= r_k"):
        Springs(rest_length=0.2, threshold=0.3)
    with pytest.raises(InvalidParameter, match="combination.kind"):
        Combination("smooth")
    with pytest.raises(InvalidParameter, match="gains.gamma_g"):
        Gains(gamma_g=float("nan"))
    with pytest.raises(InvalidParameter, match="extra.K"):
        ControllerParams(extra={"K": 3.0})


def test_tick_errors() -> None:
    ctl = SkinController("youbot", "base8")
    d, v, valid = _readings(8)
    with pytest.raises(SpringskinError, match="call prepare"):
        ctl.step(d, v, valid, np.zeros(3))
    with pytest.raises(InvalidParameter, match=r"q: expected shape \(8,\)"):
        ctl.prepare(np.zeros(7))
    ctl.prepare(Q)
    with pytest.raises(InvalidParameter, match="target.pos"):
        ctl.step(d, v, valid, np.zeros(2))
    with pytest.raises(InvalidParameter, match="target.twist"):
        ctl.step(d, v, valid, Target(np.zeros(3), np.zeros(3)))
    with pytest.raises(InvalidParameter, match="distance"):
        ctl.step(d[:5], v, valid, np.zeros(3))


def test_the_package_root_exports_the_controller() -> None:
    assert springskin.SkinController is SkinController
    with pytest.raises(AttributeError):
        springskin.NoSuchThing  # noqa: B018
    assert issubclass(UnsupportedRobot, SpringskinError)


@pytest.mark.parametrize("name", ["nsb-linear", "apf"])
def test_jit_reaches_the_controller_and_the_kinematics(name: str) -> None:
    for jit in (False, True):
        ctl = SkinController("youbot", "base8", name, task="planar", jit=jit)
        assert ctl.controller.jit is jit and ctl.kin.jit is jit
