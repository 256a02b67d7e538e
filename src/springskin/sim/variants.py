"""Copies of a scenario with one thing changed, for the command line's options and the studies.

:func:`with_sensor_model` swaps the sensor model (``--sensor-model``, the sweeps, SkinBench);
``springskin.sim.assembly`` has the memory's and the skin's (``with_memory``, ``with_skin``).
"""

from __future__ import annotations

from typing import Any

from springskin.errors import SpringskinError
from springskin.sensing.tof import SENSOR_KINDS
from springskin.sim.scenario import Scenario

__all__ = ["with_sensor_model"]


def with_sensor_model(
    scn: Scenario, kind: str | None = None, latency_margin: bool | None = None, **overrides: Any
) -> Scenario:
    """A copy of a scenario with another sensor model (for ``--sensor-model`` and sweeps).

    The scenario's own ``[sensor_model]`` fields stay, except that a time-of-flight kind keeps
    its datasheet dropout (the file's ``dropout`` is the ideal model's).

    Args:
        scn: the scenario.
        kind: the sensor model; None keeps the scenario's.
        latency_margin: turn the latency-aware margin on or off; None keeps the scenario's.
        **overrides: other ``[sensor_model]`` fields (None values ignored).

    Raises:
        SpringskinError: an unknown kind or a bad value.
    """
    from pydantic import ValidationError

    sm = scn.sensor_model
    data = sm.model_dump(exclude_unset=True)
    if kind is not None:
        if kind not in SENSOR_KINDS:
            raise SpringskinError(
                f"--sensor-model: unknown sensor model {kind!r}; valid: {', '.join(SENSOR_KINDS)}"
            )
        data["kind"] = kind
        if kind != "ideal":
            data.pop("dropout", None)
    if latency_margin is not None:
        data["latency_margin"] = bool(latency_margin)
    data.update({k: v for k, v in overrides.items() if v is not None})
    try:
        new = type(sm)(**data)
    except ValidationError as err:
        first = err.errors()[0]
        where = ".".join(str(x) for x in first["loc"])
        raise SpringskinError(f"sensor_model.{where}: {first['msg']}") from None
    return scn.model_copy(update={"sensor_model": new})
