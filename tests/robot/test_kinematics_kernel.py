"""The compiled kinematics kernel against the numpy reference, MuJoCo and finite differences.

``MujocoKinematics(jit=True)`` evaluates sensor points and the controlled site in one numba
kernel; ``jit=False`` keeps the numpy reference (and mj_jacSite for frames). Both must give the
same numbers to rounding, ``tick`` must give what the two separate calls give, and every call
must hand out new arrays.
"""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Callable

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from springskin.errors import InvalidName
from springskin.robot.kinematics import FramePose, MujocoKinematics, SensorPoints
from springskin.robot.model import load_model, robot_info
from springskin.robot.skin import PRESET_NAMES, Skin, auto_layout, preset

pytest.importorskip("numba")

_INFO = robot_info("youbot")
_SITES = ("ee", "base_center", *(f"dh{i}" for i in range(9)))
_TOL = 1e-12  # kernel against the numpy reference: rounding only
_H = 1e-6
_FD_TOL = 2e-7  # central differences: O(h^2) truncation plus eps/h round-off
_SETTINGS = settings(max_examples=40, deadline=None)
#: Sensors of the large layout, spread over every link of the robot.
_LAYOUT_N = 1000


def _bounded(lo: float, hi: float) -> st.SearchStrategy[float]:
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False)


@st.composite
def configurations(draw: st.DrawFn) -> np.ndarray:
    q = [draw(_bounded(-5.0, 5.0)), draw(_bounded(-5.0, 5.0)), draw(_bounded(-20.0, 20.0))]
    q += [draw(_bounded(lo, hi)) for lo, hi in zip(_INFO.q_min[3:], _INFO.q_max[3:], strict=True)]
    return np.array(q)


@pytest.fixture(scope="module")
def kernel() -> MujocoKinematics:
    kin = MujocoKinematics("youbot", jit=True)
    assert kin.jit
    return kin


@pytest.fixture(scope="module")
def reference() -> MujocoKinematics:
    kin = MujocoKinematics("youbot", jit=False)
    assert not kin.jit
    return kin


@pytest.fixture(scope="module")
def layout1000() -> Skin:
    return auto_layout(load_model("youbot"), _INFO.link_names, _LAYOUT_N, seed=11)


@pytest.fixture(scope="module", params=[*PRESET_NAMES, "auto1000"])
def skin(request: pytest.FixtureRequest) -> Skin:
    if request.param == "auto1000":
        return request.getfixturevalue("layout1000")
    return preset(request.param, _INFO.link_names)


def _assert_points_close(a: SensorPoints, b: SensorPoints, atol: float) -> None:
    assert a.pos.shape == b.pos.shape and a.jac.shape == b.jac.shape
    np.testing.assert_allclose(a.pos, b.pos, rtol=0, atol=atol, err_msg="positions")
    np.testing.assert_allclose(a.normal, b.normal, rtol=0, atol=atol, err_msg="normals")
    np.testing.assert_allclose(a.jac, b.jac, rtol=0, atol=atol, err_msg="Jacobians")


def _assert_frames_close(a: FramePose, b: FramePose, atol: float) -> None:
    np.testing.assert_allclose(a.pos, b.pos, rtol=0, atol=atol, err_msg="position")
    np.testing.assert_allclose(a.R, b.R, rtol=0, atol=atol, err_msg="rotation")
    np.testing.assert_allclose(a.jac, b.jac, rtol=0, atol=atol, err_msg="Jacobian")


def _arrays(out: tuple[SensorPoints, FramePose]) -> list[np.ndarray]:
    pts, fp = out
    return [pts.pos, pts.normal, pts.jac, fp.pos, fp.R, fp.jac]


# -- the kernel against the numpy reference ----------------------------------------------------
@_SETTINGS
@given(q=configurations())
def test_sensor_points_match_the_numpy_reference(kernel, reference, skin, q) -> None:
    a, b = kernel.sensor_points(q, skin), reference.sensor_points(q, skin)
    assert a.jac.shape == (len(skin), 3, 8)
    _assert_points_close(a, b, _TOL)


@pytest.mark.parametrize("frame", _SITES)
@_SETTINGS
@given(q=configurations())
def test_frames_match_the_numpy_reference(kernel, reference, frame, q) -> None:
    _assert_frames_close(kernel.frame_pose(q, frame), reference.frame_pose(q, frame), _TOL)


@_SETTINGS
@given(q=configurations())
def test_tick_matches_the_numpy_reference(kernel, reference, skin, q) -> None:
    (pa, fa), (pb, fb) = kernel.tick(q, skin, "ee"), reference.tick(q, skin, "ee")
    _assert_points_close(pa, pb, _TOL)
    _assert_frames_close(fa, fb, _TOL)


# -- the kernel's frame Jacobian against MuJoCo and finite differences -------------------------
def _mj_jac_site(q: np.ndarray, frame: str) -> np.ndarray:
    model = load_model("youbot")
    data = mujoco.MjData(model)
    data.qpos[:] = q
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, frame)
    jacp, jacr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
    mujoco.mj_jacSite(model, data, jacp, jacr, sid)
    return np.vstack([jacp, jacr])


@pytest.mark.parametrize("frame", ["ee", "base_center", "dh5"])
@settings(max_examples=20, deadline=None)
@given(q=configurations())
def test_frame_jacobian_equals_mj_jac_site(kernel, layout1000, frame, q) -> None:
    expected = _mj_jac_site(q, frame)
    np.testing.assert_allclose(kernel.frame_pose(q, frame).jac, expected, rtol=0, atol=_TOL)
    np.testing.assert_allclose(kernel.tick(q, layout1000, frame)[1].jac, expected, atol=_TOL)


def _fd(f: Callable[[np.ndarray], np.ndarray], q: np.ndarray) -> np.ndarray:
    """Central-difference Jacobian of f: shape (..., n)."""
    cols = []
    for j in range(len(q)):
        dq = np.zeros_like(q)
        dq[j] = _H
        cols.append((f(q + dq) - f(q - dq)) / (2 * _H))
    return np.stack(cols, axis=-1)


def _vee_log(R: np.ndarray) -> np.ndarray:
    """The rotation vector of R (the log map), for angles below pi."""
    angle = np.arccos(np.clip((np.trace(R) - 1) / 2, -1.0, 1.0))
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]]) / 2
    return w if angle < 1e-12 else w * angle / np.sin(angle)


def _fd_angular(rot: Callable[[np.ndarray], np.ndarray], q: np.ndarray) -> np.ndarray:
    """(3, n) world angular-velocity Jacobian: R(q + h e_j) R(q - h e_j)^T = exp(2h [w_j]x)."""
    cols = []
    for j in range(len(q)):
        dq = np.zeros_like(q)
        dq[j] = _H
        cols.append(_vee_log(rot(q + dq) @ rot(q - dq).T) / (2 * _H))
    return np.stack(cols, axis=-1)


@pytest.mark.parametrize("frame", ["ee", "base_center", "dh3", "dh7"])
@settings(max_examples=20, deadline=None)
@given(q=configurations())
def test_frame_jacobian_matches_finite_differences(kernel, frame, q) -> None:
    J = kernel.frame_pose(q, frame).jac
    lin = _fd(lambda x: kernel.frame_pose(x, frame).pos, q)
    ang = _fd_angular(lambda x: kernel.frame_pose(x, frame).R, q)
    np.testing.assert_allclose(J[:3], lin, rtol=0, atol=_FD_TOL, err_msg="linear")
    np.testing.assert_allclose(J[3:], ang, rtol=0, atol=_FD_TOL, err_msg="angular")


@settings(max_examples=10, deadline=None)
@given(q=configurations())
def test_sensor_jacobians_match_finite_differences(kernel, layout1000, q) -> None:
    num = _fd(lambda x: kernel.tick(x, layout1000, "ee")[0].pos, q)
    np.testing.assert_allclose(kernel.tick(q, layout1000, "ee")[0].jac, num, atol=_FD_TOL)


# -- tick: one call, the same numbers, new arrays ----------------------------------------------
@pytest.mark.parametrize("jit", [True, False], ids=["kernel", "numpy"])
@_SETTINGS
@given(q=configurations())
def test_tick_equals_the_separate_calls(kernel, reference, jit, skin, q) -> None:
    kin = kernel if jit else reference
    for frame in ("ee", "base_center"):
        pts, fp = kin.tick(q, skin, frame)
        sep_pts, sep_fp = kin.sensor_points(q, skin), kin.frame_pose(q, frame)
        for got, want in zip(_arrays((pts, fp)), _arrays((sep_pts, sep_fp)), strict=True):
            np.testing.assert_array_equal(got, want)


@pytest.mark.parametrize("jit", [True, False], ids=["kernel", "numpy"])
def test_every_call_hands_out_new_arrays(jit: bool, layout1000: Skin) -> None:
    kin = MujocoKinematics("youbot", jit=jit)
    skin = preset("full17", _INFO.link_names)
    q1 = np.array([0.3, -0.2, 0.7, 0.4, 0.5, -0.9, 0.6, 1.1])
    q2 = np.array([-1.0, 2.0, -0.4, -0.3, 1.2, 0.8, -1.1, 0.2])
    for sk in (skin, layout1000):
        first = kin.tick(q1, sk, "ee")
        kept = [a.copy() for a in _arrays(first)]
        second = kin.tick(q2, sk, "ee")
        for a, b in zip(_arrays(first), kept, strict=True):
            np.testing.assert_array_equal(a, b, err_msg="the next tick overwrote an output")
        for a in _arrays(first):
            assert not any(np.shares_memory(a, b) for b in _arrays(second))
            a[...] = np.nan  # a caller scribbling on its outputs changes nothing later
        again = kin.tick(q1, sk, "ee")
        for a, b in zip(_arrays(again), kept, strict=True):
            np.testing.assert_array_equal(a, b)
        pts, fp = kin.sensor_points(q1, sk), kin.frame_pose(q1, "ee")
        pts.jac[...] = np.nan
        fp.jac[...] = np.nan
        np.testing.assert_array_equal(kin.sensor_points(q1, sk).jac, kept[2])
        np.testing.assert_array_equal(kin.frame_pose(q1, "ee").jac, kept[5])


def test_outputs_are_contiguous_float_arrays(kernel: MujocoKinematics, layout1000: Skin) -> None:
    pts, fp = kernel.tick(np.zeros(8), layout1000, "ee")
    shapes = [(_LAYOUT_N, 3), (_LAYOUT_N, 3), (_LAYOUT_N, 3, 8), (3,), (3, 3), (6, 8)]
    for a, shape in zip(_arrays((pts, fp)), shapes, strict=True):
        assert a.shape == shape and a.dtype == np.float64 and a.flags.c_contiguous
        assert a.flags.writeable


@pytest.mark.parametrize("jit", [True, False], ids=["kernel", "numpy"])
def test_a_skin_without_sensors(jit: bool) -> None:
    kin = MujocoKinematics("youbot", jit=jit)
    pts, fp = kin.tick(np.zeros(8), Skin("empty", ()), "ee")
    assert pts.pos.shape == (0, 3) and pts.normal.shape == (0, 3) and pts.jac.shape == (0, 3, 8)
    _assert_frames_close(fp, MujocoKinematics("youbot", jit=False).frame_pose(np.zeros(8), "ee"), 0)


@pytest.mark.parametrize("jit", [True, False], ids=["kernel", "numpy"])
def test_unknown_names_are_invalid_names(jit: bool) -> None:
    kin = MujocoKinematics("youbot", jit=jit)
    skin = preset("full17", _INFO.link_names)
    with pytest.raises(InvalidName, match="unknown frame 'hand'.*base_center.*ee"):
        kin.tick(np.zeros(8), skin, "hand")
    with pytest.raises(InvalidName, match="unknown frame 'hand'"):
        kin.tick(np.zeros(8), skin, "hand")  # a failed lookup is not cached

    class Renamed:
        links = ("no_such_link",)
        positions = np.zeros((1, 3))
        normals = np.array([[0.0, 0.0, 1.0]])

    with pytest.raises(InvalidName, match="unknown link 'no_such_link'.*arm_link_1"):
        kin.tick(np.zeros(8), Renamed(), "ee")
    kin.tick(np.zeros(8), skin, "ee")  # still works


# -- the switch ---------------------------------------------------------------------------------
def test_jit_none_follows_the_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("SPRINGSKIN_NO_JIT", "1")
    assert not MujocoKinematics("youbot").jit
    monkeypatch.setenv("SPRINGSKIN_NO_JIT", "0")
    assert MujocoKinematics("youbot").jit
    assert "jit=True" in repr(MujocoKinematics("youbot"))


def test_the_numpy_path_does_not_import_numba() -> None:
    code = (
        "import sys, numpy as np\n"
        "from springskin.robot.kinematics import MujocoKinematics\n"
        "from springskin.robot.skin import preset\n"
        "k = MujocoKinematics('youbot')\n"
        "assert not k.jit\n"
        "k.tick(np.zeros(8), preset('full17'), 'ee')\n"
        "assert 'numba' not in sys.modules, 'numba imported'\n"
        "assert 'springskin.robot._kernels' not in sys.modules\n"
    )
    env = {**os.environ, "SPRINGSKIN_NO_JIT": "1"}
    res = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert res.returncode == 0, res.stderr


def test_models_with_multi_dof_joints_are_refused():
    import mujoco
    import pytest

    from springskin.errors import SpringskinError
    from springskin.robot.kinematics import MujocoKinematics

    xml = """<mujoco><worldbody><body name="b"><joint name="swivel" type="ball"/>
      <geom type="sphere" size=".1"/></body></worldbody></mujoco>"""
    with pytest.raises(SpringskinError, match="slide or hinge expected"):
        MujocoKinematics(model=mujoco.MjModel.from_xml_string(xml))
