from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import springskin.peers as peers
from springskin.control import (
    CONTROLLERS,
    InvalidParameter,
    Limits,
    controller_names,
    make_controller,
)
from springskin.errors import SpringskinError

LIM = Limits.unbounded(np.full(3, 1.0))
SRC = Path(__file__).resolve().parents[2] / "src"
needs_daqp = pytest.mark.skipif(
    not peers.qp_damper_available(), reason="qpsolvers[daqp] is not installed"
)


def run_python(code: str) -> str:
    env = {"PYTHONPATH": str(SRC), "PATH": ""}
    out = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)], env=env, capture_output=True, text=True
    )
    assert out.returncode == 0, out.stderr
    return out.stdout.strip()


@needs_daqp
def test_qp_damper_is_a_name_of_the_one_table_without_registering():
    names = controller_names()
    assert names == ("nsb-arctan", "nsb-linear", "nsb-crisp", "apf", "qp-damper")
    assert CONTROLLERS["qp-damper"] == "springskin.peers:QPDamper.from_params"
    ctrl = make_controller("qp-damper", n=3, limits=LIM, dt=0.01, task="planar", gamma_g=3.0)
    assert isinstance(ctrl, peers.QPDamperController)
    assert (ctrl.name, ctrl.task.name, ctrl.gamma_g, ctrl.dt) == ("qp-damper", "planar", 3.0, 0.01)


@needs_daqp
def test_factory_passes_damper_parameters_and_ignores_the_nsb_ones():
    ctrl = make_controller(
        "qp-damper",
        n=3,
        limits=LIM,
        dt=0.01,
        gamma_o=4.0,
        K=10.0,
        eps=0.1,
        d_i=0.7,
        d_s=0.05,
        xi=0.3,
        mu=1e-4,
        primal_tol=1e-8,
        dls_damping=0.1,
        via_qpsolvers=0.0,  # scenario files give numbers only
    )
    assert (ctrl.d_i, ctrl.d_s, ctrl.xi, ctrl.mu, ctrl.primal_tol) == (0.7, 0.05, 0.3, 1e-4, 1e-8)
    assert ctrl.via_qpsolvers is False
    with pytest.raises(InvalidParameter, match="horizon.*valid: .*d_i"):
        make_controller("qp-damper", n=3, limits=LIM, dt=0.01, horizon=5)
    with pytest.raises(InvalidParameter, match="via_qpsolvers"):
        make_controller("qp-damper", n=3, limits=LIM, dt=0.01, via_qpsolvers=0.5)
    with pytest.raises(SpringskinError, match="xi"):
        make_controller("qp-damper", n=3, limits=LIM, dt=0.01, xi=-1.0)


def test_importing_control_loads_no_solver_and_no_peer_until_its_name_is_used():
    loaded = run_python(
        """
        import sys
        import springskin.control
        from springskin.control import spec_for
        before = [m for m in ("qpsolvers", "daqp", "scipy", "mujoco") if m in sys.modules]
        spec_for("nsb-linear")
        peers_before = "springskin.peers" in sys.modules  # the table imports it on use
        spec_for("qp-damper")
        after = [m for m in ("qpsolvers", "daqp", "scipy", "mujoco", "mink") if m in sys.modules]
        print(before, after, peers_before, "springskin.peers" in sys.modules)
        """
    )
    assert loaded == "[] [] False True"


def test_a_missing_solver_is_a_one_line_springskin_error():
    msg = run_python(
        """
        import sys
        sys.modules["daqp"] = None  # as if not installed
        import numpy as np
        import springskin.peers
        from springskin.control import Limits, make_controller
        from springskin.errors import SpringskinError
        try:
            make_controller("qp-damper", n=2, limits=Limits.unbounded(np.ones(2)), dt=0.01)
        except SpringskinError as err:
            print(type(err).__name__, "|", err)
        """
    )
    assert msg.startswith("PeerUnavailable | controller 'qp-damper' needs daqp")
    assert "pip install" in msg
