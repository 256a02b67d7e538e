from __future__ import annotations

import numpy as np
import pytest

import springskin.control as control
from springskin.control import (
    CONTROLLER_NAMES,
    CONTROLLERS,
    Controller,
    Limits,
    NSBController,
    controller_names,
    make_controller,
    spec_for,
)
from springskin.control import registry as registry_module
from springskin.control.params import ControllerParams
from springskin.errors import InvalidName, InvalidParameter, SpringskinError

LIM = Limits.unbounded(1.0, 3)


def test_builtin_names_and_types():
    assert CONTROLLER_NAMES == ("nsb-arctan", "nsb-linear", "nsb-crisp", "apf", "qp-damper")
    assert controller_names() == CONTROLLER_NAMES == tuple(CONTROLLERS)
    for name in CONTROLLER_NAMES[:4]:  # qp-damper needs its solver (tests/peers)
        ctrl = make_controller(name, n=3, limits=LIM, dt=0.01)
        assert ctrl.name == name
        assert isinstance(ctrl, Controller)
        ctrl.reset()


def test_unknown_name_lists_valid_ones():
    with pytest.raises(InvalidName) as info:
        make_controller("nsb-fuzzy", n=3, limits=LIM, dt=0.01)
    for name in CONTROLLER_NAMES:  # qp-damper too: every name is in the one table
        assert name in str(info.value)
    with pytest.raises(InvalidName, match="qp-damper"):
        spec_for("qp_damper")
    with pytest.raises(InvalidName, match="planar"):
        make_controller("nsb-linear", n=3, limits=LIM, dt=0.01, task="joint")


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"gamma_o": -1.0}, "gamma_o"),
        ({"gamma_g": "2"}, "gamma_g"),
        ({"K": 0.0}, "K"),
        ({"eps": np.nan}, "eps"),
        ({"dt": 0}, "dt"),
        ({"n": 3.0}, "n"),
        ({"n": 4}, "limits"),
        ({"limits": [1, 2, 3]}, "limits"),
        ({"dls_damping": -1}, "dls_damping"),
        ({"wobble": 1}, "wobble"),
        ({"eta": 1.0}, "eta"),  # an apf parameter given to an NSB controller
    ],
)
def test_bad_parameters_are_named(kwargs, name):
    base = {"n": 3, "limits": LIM, "dt": 0.01}
    with pytest.raises(SpringskinError, match=name):
        make_controller("nsb-linear", **{**base, **kwargs})


def test_apf_extra_parameters():
    ctrl = make_controller(
        "apf",
        n=3,
        limits=LIM,
        dt=0.01,
        eta=0.3,
        rho_0=0.5,
        damping=2.0,
        dls_threshold=0.1,
        gamma_g=3.0,
    )
    assert (ctrl.eta, ctrl.rho_0, ctrl.damping, ctrl.k_p) == (0.3, 0.5, 2.0, 3.0)
    assert ctrl.dls.threshold == 0.1
    with pytest.raises(SpringskinError, match="k_p"):
        make_controller("apf", n=3, limits=LIM, dt=0.01, k_p="fast")
    with pytest.raises(SpringskinError, match="bogus"):
        make_controller("apf", n=3, limits=LIM, dt=0.01, bogus=1)


def test_parameters_reach_the_controller():
    ctrl = make_controller(
        "nsb-arctan",
        n=3,
        limits=LIM,
        dt=0.002,
        gamma_o=3.0,
        gamma_g=4.0,
        K=20.0,
        task="pose",
        dls_damping=0.2,
    )
    assert isinstance(ctrl, NSBController)
    assert (ctrl.gamma_o, ctrl.gamma_g, ctrl.combination.K, ctrl.task.name) == (
        3.0,
        4.0,
        20.0,
        "pose",
    )
    assert ctrl.dt == 0.002 and ctrl.dls.damping == 0.2
    assert make_controller("nsb-linear", n=3, limits=LIM, dt=0.01, eps=0.05).combination.eps == 0.05


def test_the_table_of_names_is_read_only_and_nothing_adds_to_it():
    assert not hasattr(registry_module, "register") and not hasattr(control, "register")
    with pytest.raises(TypeError):
        CONTROLLERS["test-peer"] = CONTROLLERS["nsb-crisp"]  # type: ignore[index]
    with pytest.raises(InvalidName, match="test-peer"):
        make_controller("test-peer", n=3, limits=LIM, dt=0.01)
    # every entry gives an object of that name, a peer's too (imported on use)
    for name in CONTROLLER_NAMES:
        assert spec_for(name).name == name


def test_jit_is_how_to_run_not_a_controller_parameter():
    for name in CONTROLLER_NAMES:
        with pytest.raises(InvalidParameter, match="jit: not a controller parameter") as info:
            spec_for(name, ControllerParams.from_flat(name, {"jit": 1.0}))
        assert "SkinController(..., jit=...)" in str(info.value) and info.value.name == "jit"
    with pytest.raises(InvalidParameter, match="jit: not a controller parameter"):
        make_controller("apf", n=3, limits=LIM, dt=0.01, params=ControllerParams(extra={"jit": 1}))
    # the keyword is the run option: it reaches the controller, both ways
    for jit in (False, True):
        assert make_controller("nsb-crisp", n=3, limits=LIM, dt=0.01, jit=jit).jit is jit
        assert make_controller("apf", n=3, limits=LIM, dt=0.01, eta=0.2, jit=jit).jit is jit


def test_public_names_exist():
    for name in control.__all__:
        assert hasattr(control, name), name


def test_typed_parameters_and_the_flat_table_agree():
    from springskin.control.params import Combination, Gains

    typed = ControllerParams(Gains(3.0, 4.0), Combination("arctan", K=20.0), {"dls_damping": 0.2})
    a = make_controller("nsb-arctan", n=3, limits=LIM, dt=0.01, params=typed)
    b = make_controller(
        "nsb-arctan", n=3, limits=LIM, dt=0.01, gamma_o=3.0, gamma_g=4.0, K=20.0, dls_damping=0.2
    )
    assert (a.gamma_o, a.gamma_g, a.combination.K, a.dls.damping) == (3.0, 4.0, 20.0, 0.2)
    assert (b.gamma_o, b.gamma_g, b.combination.K, b.dls.damping) == (3.0, 4.0, 20.0, 0.2)
    with pytest.raises(SpringskinError, match="got both"):
        make_controller("nsb-arctan", n=3, limits=LIM, dt=0.01, params=typed, K=3.0)
    with pytest.raises(SpringskinError, match="combination.kind"):
        make_controller("nsb-crisp", n=3, limits=LIM, dt=0.01, params=typed)
