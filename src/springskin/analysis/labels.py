"""Names in words for what a person reads: metrics and controller parameters.

The keys of ``metrics.json`` carry their unit in their name (``min_clearance_m``) and stay as
they are; a person reads ``min clearance [m]``. :data:`METRIC_LABELS` is the one table from a
metric's key to its label, and :func:`metric_label` gives the label of any key (for a key the
table does not hold, one made from the key: its words, and the unit its name carries).

The controllers' own parameters (the ``extra`` of
:class:`~springskin.control.params.ControllerParams`, recorded as a run's ``options``) are
named the same way: :data:`PARAMETER_LABELS` gives each key its symbol or words and its unit,
and :data:`UNSET_PARAMETERS` says what a parameter that a controller leaves unset stands for.
"""

from __future__ import annotations

__all__ = [
    "METRIC_LABELS",
    "PARAMETER_LABELS",
    "UNSET_PARAMETERS",
    "metric_label",
    "parameter_label",
]

#: metrics.json key -> what the report's tables call it (words, then the unit in brackets).
METRIC_LABELS: dict[str, str] = {
    "scenario": "scenario",
    "name": "robot",
    "controller": "controller",
    "duration_s": "duration [s]",
    "steps": "control ticks",
    "goal_tolerance_m": "goal tolerance [m]",
    "collisions": "collisions [events]",
    "self_collisions": "self-collisions [events]",
    "collision_events_total": "contact events in all",
    "min_clearance_m": "min clearance [m]",
    "min_self_clearance_m": "min self-clearance [m]",
    "min_sensor_distance_m": "min sensor distance [m]",
    "path_rms_error_m": "path RMS error [m]",
    "path_max_error_m": "path max error [m]",
    "final_error_m": "final error [m]",
    "path_end_s": "path ends at [s]",
    "reach_gap_m": "goal outside reach by [m]",
    "final_lambda": "final λ",
    "final_compressed": "springs compressed at the end",
    "sensor_health": "sensors not ok (skin health)",
    "goal_robot": "robot farthest from its goal",
    "return_time_s": "return time [s]",
    "chattering": "chattering [m/s², rad/s²]",
    "max_joint_speed": "max joint speed [m/s, rad/s]",
    "joint_limit_violations": "joint-limit violations [ticks]",
    "joint_limit_depth": "deepest past a joint limit [m or rad]",
    "joint_limit_joint": "joint deepest past its limit",
    "joint_limit_unit": "unit of that depth",
    "control_step_us_median": "step median [µs]",
    "control_step_us_p99": "step p99 [µs]",
    "realtime_factor": "realtime factor [×]",
}

#: The units a metric key may carry as one of its words, and how a label writes them.
_UNITS = {"m": "m", "s": "s", "us": "µs", "ms": "ms", "rad": "rad", "deg": "°", "hz": "Hz"}


def metric_label(key: str) -> str:
    """A metric's label: :data:`METRIC_LABELS`' entry, else words and unit from the key.

    Examples: ``min_clearance_m`` -> ``min clearance [m]``; a key the table does not hold,
    ``settle_time_s`` -> ``settle time [s]``, ``loop_us_p50`` -> ``loop p50 [µs]``.
    """
    if key in METRIC_LABELS:
        return METRIC_LABELS[key]
    words = key.split("_")
    units = [w for w in words[1:] if w in _UNITS]
    if not units:
        return " ".join(words)
    words = [w for i, w in enumerate(words) if i == 0 or w not in _UNITS]
    return " ".join(words) + f" [{_UNITS[units[-1]]}]"


#: A controller's own parameter -> (its symbol or name, its unit; "" when it has none).
PARAMETER_LABELS: dict[str, tuple[str, str]] = {
    # apf (:class:`springskin.control.apf.APFController`)
    "eta": ("η", "m⁴/s"),
    "rho_0": ("ρ₀", "m"),
    "k_p": ("k_p", "1/s"),
    "damping": ("damping b", ""),
    "rho_min": ("ρ_min", "m"),
    "feedforward": ("feed-forward J⁺ẋ_d", ""),
    # qp-damper (:class:`springskin.peers.qp_damper.QPDamperController`)
    "d_i": ("influence distance d_i", "m"),
    "d_s": ("stopping distance d_s", "m"),
    "d_s_fraction": ("d_s / f_k", ""),
    "xi": ("ξ", "m/s"),
    "mu": ("μ", ""),
    "solver": ("solver", ""),
    "via_qpsolvers": ("via qpsolvers", ""),
    "primal_tol": ("primal tolerance", "m/s, rad/s"),
    # the NSB controllers (:class:`springskin.control.nsb.NSBController`)
    "escape_gain": ("escape gain k_e", ""),
    "closing_gain": ("closing gain k_c", "s"),
    "closing_bandwidth": ("closing bandwidth ω", "rad/s"),
    "sidestep_gain": ("sidestep gain k_s", ""),
    "sidestep_speed": ("sidestep retreat speed v_r", "m/s"),
    "sidestep_bandwidth": ("sidestep bandwidth ω", "rad/s"),
    # every built-in controller's path task
    "dls_damping": ("DLS damping μ_max", ""),
    "dls_threshold": ("DLS threshold ε_s", ""),
    "joint_weights": ("joint weights w", ""),
}

#: Controller name -> (parameter, what it is when the controller leaves it unset).
UNSET_PARAMETERS: dict[str, tuple[tuple[str, str], ...]] = {
    "apf": (("rho_0", "r_k of each sensor"),),
    "qp-damper": (
        ("d_i", "r_k of each sensor"),
        ("d_s", "the fraction d_s / f_k of each sensor's f_k"),
    ),
}


def parameter_label(key: str) -> tuple[str, str]:
    """A controller parameter's ``(symbol or name, unit)``; the key's words for an unknown one."""
    return PARAMETER_LABELS.get(key, (key.replace("_", " "), ""))
