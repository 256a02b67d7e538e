"""Controllers as objects: NSB(...), APF(...), QPDamper(...) and a law of one's own.

A name of a scenario file (``nsb-linear`` and its ``[robot.params]``) maps to an object in one
table; the object drives SkinController with the same commands to the bit, on both backends,
and a case study through the simulator records the same run with either (dynamic and
kinematic mode). Building a controller registers nothing.
"""

from __future__ import annotations

import numpy as np
import pytest

import springskin.sim.assembly as assembly
from springskin import (
    APF,
    DLS,
    NSB,
    Arctan,
    Closing,
    Crisp,
    Escape,
    Gains,
    Linear,
    QPDamper,
    SkinController,
    SpringskinError,
    Target,
    Tick,
)
from springskin.control import registry
from springskin.control.params import ControllerParams
from springskin.controller import controller_spec
from springskin.errors import InvalidName, InvalidParameter
from springskin.sim.runner import simulate
from springskin.sim.scenario import resolve_scenario

BALL, RADIUS = np.array([0.5, 0.06, 0.2]), 0.05
GOAL = Target(np.array([0.45, 0.1, 0.35]))

#: Each name with parameters, and the object it stands for.
EQUIVALENT = [
    ("nsb-linear", {}, NSB()),
    ("nsb-linear", {"eps": 0.05, "gamma_o": 1.5}, NSB(Linear(0.05), Gains(1.5, 2.0))),
    (
        "nsb-linear",
        {"escape_gain": 0.5, "closing_gain": 0.3, "closing_bandwidth": 8.0},
        NSB(escape=Escape(0.5), closing=Closing(0.3, 8.0)),
    ),
    ("nsb-arctan", {"K": 30.0, "gamma_g": 3.0}, NSB(Arctan(30.0), Gains(1.0, 3.0))),
    ("nsb-crisp", {"dls_damping": 0.05}, NSB(Crisp(), dls=DLS(damping=0.05))),
    ("apf", {"eta": 0.03, "rho_0": 0.4}, APF(eta=0.03, rho_0=0.4)),
    ("qp-damper", {"xi": 0.8}, QPDamper(xi=0.8)),
]


def _loop(ctl: SkinController, ticks: int = 600) -> tuple[np.ndarray, float]:
    """The commands of a closed loop past a ball (springs compressed), and the closest d."""
    q = np.zeros(ctl.n)
    out, closest = [], np.inf
    for _ in range(ticks):
        sp = ctl.prepare(q)
        off = BALL - sp.pos
        centre = np.linalg.norm(off, axis=1)
        d = centre - RADIUS
        closest = min(closest, float(d.min()))
        cmd = ctl.step(d, off / centre[:, None], np.ones(ctl.N, bool), GOAL)
        out.append(cmd.qdot.copy())
        q = q + cmd.qdot * ctl.dt
    return np.array(out), closest


@pytest.mark.parametrize("jit", [False, True], ids=["numpy", "jit"])
@pytest.mark.parametrize(("name", "flat", "obj"), EQUIVALENT, ids=[e[0] for e in EQUIVALENT])
def test_a_name_and_its_object_give_the_same_commands_to_the_bit(name, flat, obj, jit) -> None:
    by_name = SkinController("youbot", skin="auto:24", controller=name, params=flat, jit=jit)
    by_object = SkinController("youbot", skin="auto:24", controller=obj, jit=jit)
    assert by_object.name == by_name.name == name
    assert by_object.controller.jit == by_name.controller.jit
    a, closest = _loop(by_name)
    b, _ = _loop(by_object)
    assert closest < 0.3  # springs were compressed: the avoidance acted
    assert np.array_equal(a, b)


def test_the_table_maps_each_name_to_its_object() -> None:
    for name, flat, obj in EQUIVALENT:
        params = ControllerParams.from_flat(name, flat).for_controller(name)
        assert controller_spec(name, params) == obj, name


def test_objects_are_frozen_and_checked_at_construction() -> None:
    nsb = NSB(combination=Linear(eps=0.08), gains=Gains(1, 2), escape=Escape(1.0),
              closing=Closing(1.0, 10.0))  # fmt: skip
    assert nsb.name == "nsb-linear" and NSB(Arctan()).name == "nsb-arctan"
    with pytest.raises(AttributeError):
        nsb.gains = Gains()  # type: ignore[misc]
    for bad, field in (
        (lambda: Linear(eps=0.0), "combination.eps"),
        (lambda: Arctan(K=-1.0), "combination.K"),
        (lambda: Escape(-1.0), "escape_gain"),
        (lambda: Closing(1.0, 0.0), "closing_bandwidth"),
        (lambda: NSB(combination="linear"), "NSB.combination"),
        (lambda: NSB(gains=Gains(None, 2.0)), "gamma_o"),
        (lambda: APF(eta=float("nan")), "eta"),
        (lambda: QPDamper(xi=0.0), "xi"),
    ):
        with pytest.raises(InvalidParameter, match=field):
            bad()


def test_an_object_carries_its_own_parameters() -> None:
    with pytest.raises(SpringskinError, match="params"):
        SkinController("youbot", skin="auto:8", controller=NSB(), params={"eps": 0.1})
    with pytest.raises(InvalidParameter, match="controller"):
        SkinController("youbot", skin="auto:8", controller=42)  # type: ignore[arg-type]
    with pytest.raises(InvalidName, match="nsb-linear"):
        SkinController("youbot", skin="auto:8", controller="nsb-lineer")


def test_jit_is_an_argument_not_a_parameter() -> None:
    for jit in (False, True):
        ctl = SkinController("youbot", skin="auto:8", controller=NSB(), jit=jit)
        assert ctl.controller.jit is jit and "jit" not in ctl.params.extra


def _module_state() -> dict[str, object]:
    """What the table of names and its modules hold (a copy, to compare before and after)."""
    import springskin.controller as controller_module
    import springskin.peers as peers

    state: dict[str, object] = {"table": dict(registry.CONTROLLERS)}
    for module in (registry, peers, controller_module):
        for key, value in vars(module).items():
            if isinstance(value, dict | list | set | np.ndarray):
                state[f"{module.__name__}.{key}"] = value.copy()
            elif not callable(value) and not key.startswith("__"):
                state[f"{module.__name__}.{key}"] = value
    return state


def _same(a: object, b: object) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return type(a) is type(b) and np.array_equal(a, b)  # type: ignore[arg-type]
    return a is b or a == b


@pytest.mark.parametrize("kinematic", [False, True], ids=["dynamic", "kinematic"])
def test_building_a_controller_or_loading_a_scenario_changes_no_module_state(kinematic) -> None:
    before = _module_state()
    names = registry.controller_names()
    SkinController("youbot", skin="auto:8", controller="qp-damper")
    SkinController("youbot", skin="auto:8", controller=QPDamper())
    SkinController("youbot", skin="auto:8", controller="apf", params={"eta": 0.2})
    rec = simulate(
        resolve_scenario("case1"), controller="qp-damper", kinematic=kinematic, duration=0.05
    )
    assert rec.controller_names == ("qp-damper",)
    after = _module_state()
    assert after.keys() == before.keys()
    changed = [k for k in before if not _same(before[k], after[k])]
    assert changed == []
    assert registry.controller_names() == names == tuple(registry.CONTROLLERS)


# -- a law of one's own ----------------------------------------------------------------------
class _Recording:
    """Records what it received; returns what it is told to."""

    def __init__(self, answer) -> None:
        self.answer = answer
        self.ticks: list[Tick] = []
        self.resets = 0

    def qdot(self, tick: Tick):
        self.ticks.append(tick)
        return self.answer(tick)

    def reset(self) -> None:
        self.resets += 1


def test_a_law_receives_the_tick_and_its_command_is_limited() -> None:
    law = _Recording(lambda tick: np.full(tick.q.shape, 100.0))
    ctl = SkinController("youbot", skin="auto:24", controller=law)
    assert ctl.name == "_Recording"
    ctl.prepare(np.zeros(ctl.n))
    d = np.full(ctl.N, np.inf)
    cmd = ctl.step(d, np.tile([1.0, 0, 0], (ctl.N, 1)), np.ones(ctl.N, bool), GOAL)
    tick = law.ticks[0]
    assert tick.q.shape == (ctl.n,) and tick.sensor_jac.shape == (ctl.N, 3, ctl.n)
    assert tick.dt == ctl.dt and np.array_equal(tick.inp.x_d, GOAL.pos)
    # the path velocity it receives is the CLIK of the path behaviour: towards the goal
    v = ctl.frame_pose.jac[:3] @ tick.qdot_path
    assert v @ (GOAL.pos - ctl.frame_pose.pos) > 0
    # 100 per joint is limited (speeds, and positions within a tick), and says so
    assert np.all(np.abs(cmd.qdot) <= ctl.limits.qdot_max + 1e-12)
    assert cmd.diagnostics.limited is not None and "velocity" in cmd.diagnostics.limited
    assert np.array_equal(cmd.diagnostics.qdot_o, np.full(ctl.n, 100.0))
    ctl.reset()
    assert law.resets == 1


def test_a_law_sees_failed_and_disabled_readings_as_nothing_seen() -> None:
    law = _Recording(lambda tick: tick.qdot_path)
    ctl = SkinController("youbot", skin="auto:8", controller=law)
    ctl.prepare(np.zeros(ctl.n))
    d = np.full(ctl.N, 0.1)
    d[0] = np.nan
    valid = np.ones(ctl.N, bool)
    valid[1] = False
    enabled = np.ones(ctl.N, bool)
    enabled[2] = False
    cmd = ctl.step(d, np.tile([1.0, 0, 0], (ctl.N, 1)), valid, GOAL, enabled=enabled)
    seen = law.ticks[0].distance
    assert np.isinf(seen[:3]).all() and np.all(seen[3:] == 0.1)
    assert cmd.diagnostics.failed[:2].all() and cmd.diagnostics.lam == 1.0


def test_a_law_that_returns_nonsense_is_named_or_zeroed() -> None:
    ctl = SkinController("youbot", skin="auto:8", controller=_Recording(lambda t: np.zeros(3)))
    with pytest.raises(InvalidParameter, match=r"_Recording.qdot.*shape \(8,\)"):
        _loop(ctl, ticks=1)
    ctl = SkinController("youbot", skin="auto:8", controller=_Recording(lambda t: t.q * np.nan))
    ctl.prepare(np.zeros(ctl.n))
    cmd = ctl.step(np.full(ctl.N, np.inf), np.tile([1.0, 0, 0], (ctl.N, 1)),
                   np.ones(ctl.N, bool), GOAL)  # fmt: skip
    assert np.all(cmd.qdot == 0.0) and cmd.diagnostics.limited.startswith("zeroed")


# -- through the simulator -------------------------------------------------------------------
@pytest.mark.parametrize("mode", ["dynamic", "kinematic"])
def test_a_case_study_records_the_same_run_with_the_object(mode, monkeypatch) -> None:
    scn = resolve_scenario("case1")
    kinematic = mode == "kinematic"
    by_name = simulate(scn, duration=9.0, kinematic=kinematic)

    class ByObject(SkinController):
        def __init__(self, robot, skin, controller, *, params=None, **kw) -> None:
            typed = ControllerParams.from_flat(controller, params or {})
            obj = controller_spec(controller, typed.for_controller(controller))
            assert not isinstance(obj, str)
            super().__init__(robot, skin, obj, **kw)

    monkeypatch.setattr(assembly, "SkinController", ByObject)
    by_object = simulate(scn, duration=9.0, kinematic=kinematic)
    a, b = by_name.robots[0].rec, by_object.robots[0].rec
    compared = [k for k in a if k != "ctrl_us"]  # all but the tick's measured duration
    assert {"q", "qdot", "lam"} <= set(compared)
    assert float(np.max(a["lam"])) > 0.0  # the avoidance acts from 6.6 s on
    for key in compared:
        assert np.array_equal(a[key], b[key], equal_nan=True), key
