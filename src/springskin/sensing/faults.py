r"""Sensor faults put into the simulated readings: ``[[sensor_model.faults]]``.

A fault acts on what a sensor system hands the controller (:class:`~.system.SensorReading`
and the zone frames the memory takes), from ``start_s`` for ``duration_s`` (to the end of the
run when unset), on the sensors it picks by name or link. The sensor models themselves stay
as they are: :class:`FaultySensors` wraps one and rewrites its output.

A sensor's *frame* here is one sample of its scene: a new frame starts when its sample time
:math:`t - \mathrm{age}` changes (every tick for ideal sensors, every measurement for
time-of-flight ones). Random choices (ghosts, sunlight) are drawn once per frame from the
run's seed, so the same seed gives the same faults.

Kinds and their parameters:

- ``stuck``: the sensor repeats one reading while the robot moves: ``value_m`` [m] (a
  reading that sees something that far along the sensor's normal), or the reading it had at
  ``start_s`` when unset. Its frames keep coming (fresh stamps), their zones all the held
  value.
- ``dead``: no reading: every frame failed (``valid`` False, NaN; zones NaN).
- ``empty``: stuck at "nothing seen": every frame valid, fresh, and no target on every zone
  (inf), whatever is in front of it.
- ``ghost``: crosstalk: a frame now and then (``rate_hz`` per sensor [1/s]: each frame with
  the probability ``rate_hz`` times its period) reads ``value_m`` [m] (0.05 when unset) along
  the sensor's normal although nothing is there, for that frame and the next ``frames`` - 1
  (``frames`` 1 when unset: a single-frame ghost).
- ``sunlight``: a burst of ambient light: each frame fails with probability ``invalid``,
  else its finite distances get Gaussian noise ``noise_m`` [m], and with probability
  ``ghost`` it reads a near return uniform in [0.02, ``value_m``] (0.3 m when unset).
- ``clock``: the sensor's clock goes wrong: its stamps fall behind by
  ``drift`` :math:`\cdot (t - t_{start})` + ``jump_s`` [s] (the readings themselves are
  right; their age, as the host computes it from the stamps, grows).
- ``bias``: a range offset ``bias_m`` [m] on every finite distance (a dirty cover, a
  recalibration gone wrong).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from springskin.control.health import TIME_TOL
from springskin.control.memory import ZoneFrames
from springskin.errors import InvalidFile

__all__ = ["FAULT_KINDS", "Fault", "FaultySensors", "faults_of"]

#: The fault kinds of ``[[sensor_model.faults]]``.
FAULT_KINDS = ("stuck", "dead", "empty", "ghost", "sunlight", "clock", "bias")


@dataclass(frozen=True)
class Fault:
    """One fault on some sensors of one robot (indices into its skin)."""

    kind: str
    sensors: np.ndarray
    start_s: float
    end_s: float
    value_m: float | None = None
    rate_hz: float = 2.0
    frames: int = 1
    invalid: float = 0.5
    noise_m: float = 0.05
    ghost: float = 0.2
    drift: float = 0.0
    jump_s: float = 0.0
    bias_m: float = 0.0

    #: the parameters a fault's spec may set (unset: the defaults above)
    PARAMS = ("rate_hz", "frames", "invalid", "noise_m", "ghost", "drift", "jump_s", "bias_m")


def faults_of(
    specs: Sequence[Any],
    sensor_links: Sequence[str],
    sensor_names: Sequence[str],
    source: object = "<scenario>",
) -> list[Fault]:
    """The faults of a scenario's ``[[sensor_model.faults]]`` for one robot's skin.

    Raises:
        InvalidFile: a link or sensor the skin does not have (the field is the fault's
            ``links`` or ``sensors``; the message lists the skin's).
    """
    out = []
    for i, f in enumerate(specs):
        for what, given, have in (
            ("links", f.links, sorted(set(sensor_links))),
            ("sensors", f.sensors, list(sensor_names)),
        ):
            unknown = [x for x in given if x not in have]
            if unknown:
                raise InvalidFile(
                    source,
                    f"sensor_model.faults[{i}].{what}",
                    f"{unknown[0]!r} is not one of the skin's {what}; valid: {', '.join(have)}",
                )
        links, names = set(f.links), set(f.sensors)
        idx = np.array(
            [k for k in range(len(sensor_names)) if sensor_links[k] in links
             or sensor_names[k] in names],
            np.int64,
        )  # fmt: skip
        end = np.inf if f.duration_s is None else f.start_s + f.duration_s
        extra = {k: getattr(f, k) for k in Fault.PARAMS if getattr(f, k, None) is not None}
        out.append(Fault(f.kind, idx, float(f.start_s), float(end), f.value_m, **extra))
    return out


class FaultySensors:
    """A sensor system whose readings carry faults (see the module).

    Args:
        inner: the sensor system (ideal, time-of-flight or mixed).
        faults: the faults, sensors as indices into the skin.
        seed: the seed of the faults' random choices.
    """

    def __init__(self, inner: Any, faults: list[Fault], seed: int = 0) -> None:
        self.inner = inner
        self.faults = faults
        self.seed = int(seed)
        self.kind = inner.kind
        self.n_zones = inner.n_zones
        self.reset()

    def __repr__(self) -> str:
        kinds = ", ".join(f"{f.kind}:{len(f.sensors)}@{f.start_s:g}s" for f in self.faults)
        return f"FaultySensors({self.inner!r}, faults=[{kinds}])"

    def reset(self) -> None:
        """Reset the sensors and the faults' state (same seed, same faults)."""
        self.inner.reset()
        self._rng = np.random.default_rng(self.seed)
        self._held: dict[int, tuple[np.ndarray, ...]] = {}
        self._last_st: np.ndarray | None = None
        self._frames: ZoneFrames | None = None
        self._zones: np.ndarray | None = None
        self._draw: dict[int, np.ndarray] = {}
        #: per ghost fault: the frames each sensor's ghost has still to come, and whether
        #: its frame now is one
        self._left: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        self._t_last: float | None = None
        self._gap = np.zeros(0)

    def memory_geometry(self) -> Any:
        """The inner sensors' zone geometry."""
        return self.inner.memory_geometry()

    def zone_distances(self) -> np.ndarray | None:
        """(N, Z) zone distances of the held frames, faults included."""
        return self._zones

    def zone_frames(self) -> ZoneFrames | None:
        """The held frames, faults included."""
        return self._frames

    def read(self, data: Any, positions: np.ndarray, normals: np.ndarray, t: float) -> Any:
        """Read the inner sensors at ``t`` and put the active faults into the reading."""
        r = self.inner.read(data, positions, normals, t)
        d, v, ok, age = r.distance.copy(), r.direction.copy(), r.valid.copy(), r.age.copy()
        n = d.shape[0]
        with np.errstate(invalid="ignore"):  # no reading yet: age inf, st -inf
            st = t - age
            gap = st - self._last_st if self._last_st is not None else None
        # a new frame: its sample time moved (t - age rounds: within TIME_TOL is the same)
        new = np.ones(n, bool) if gap is None else ~(np.abs(gap) <= TIME_TOL)
        if self._last_st is None:
            self._last_st = st.copy()
            self._gap = np.full(n, t - self._t_last if self._t_last is not None else 1e-3)
        else:
            # a frame's period: from the last frame's sample time to its own
            self._gap[new] = gap[new]
            self._last_st[new] = st[new]
        fr = self.inner.zone_frames()
        zones = free = None
        if fr is not None:
            zones = fr.zones.copy()
            free = None if fr.free is None else fr.free.copy()
            fr = ZoneFrames(fr.frame.copy(), fr.sample_t.copy(), zones, free)
        nrm = np.asarray(normals, float)
        for i, f in enumerate(self.faults):
            if not f.start_s <= t < f.end_s or f.sensors.size == 0:
                self._held.pop(i, None)
                continue
            idx = f.sensors
            if free is not None:  # a faulty sensor's empty zones clear nothing it remembered
                free[idx] = 0.0
            if f.kind == "stuck":
                if i not in self._held:
                    if f.value_m is None:
                        held = (d[idx].copy(), v[idx].copy(), ok[idx].copy())
                        hz = None if zones is None else zones[idx].copy()
                    else:
                        held = (np.full(idx.size, f.value_m), nrm[idx].copy(),
                                np.ones(idx.size, bool))  # fmt: skip
                        hz = None if zones is None else np.full((idx.size, zones.shape[1]),
                                                                f.value_m)  # fmt: skip
                    self._held[i] = (*held, hz)
                hd, hv, hok, hz = self._held[i]
                d[idx], v[idx], ok[idx] = hd, hv, hok
                age[idx] = np.minimum(age[idx], 1e-3)  # fresh stamps on a repeated value
                if zones is not None and hz is not None:
                    zones[idx] = hz
            elif f.kind == "dead":
                d[idx], ok[idx], v[idx] = np.nan, False, 0.0
                if zones is not None:
                    zones[idx] = np.nan
            elif f.kind == "empty":
                d[idx], ok[idx], v[idx] = np.inf, True, nrm[idx]
                age[idx] = np.minimum(age[idx], 1e-3)  # fresh stamps on "nothing"
                if zones is not None:
                    zones[idx] = np.inf
            elif f.kind == "ghost":
                draw = self._frame_draw(i, idx, new, lambda m: self._rng.random(m))
                hit = draw < f.rate_hz * self._gap[idx]
                if f.frames > 1:  # a ghost lasts its frames: a hit starts one
                    left, on = self._left.setdefault(
                        i, (np.zeros(idx.size, np.int64), np.zeros(idx.size, bool))
                    )
                    nw = new[idx]
                    cont = nw & (left > 0)
                    start = nw & hit & ~cont
                    left[cont] -= 1
                    left[start] = f.frames - 1
                    on[nw] = (cont | start)[nw]  # between frames: as the frame was
                    hit = on.copy()
                near = 0.05 if f.value_m is None else f.value_m
                self._ghost(idx[hit], near, d, v, ok, nrm, zones)
            elif f.kind == "sunlight":
                draw = self._frame_draw(i, idx, new, lambda m: self._rng.random((m, 3)))
                bad = draw[:, 0] < f.invalid
                d[idx[bad]], ok[idx[bad]], v[idx[bad]] = np.nan, False, 0.0
                if zones is not None:
                    zones[idx[bad]] = np.nan
                rest = ~bad
                g = np.sqrt(-2.0 * np.log(np.maximum(draw[:, 1], 1e-300)))
                g *= np.cos(2.0 * np.pi * draw[:, 2])
                fin = rest & np.isfinite(d[idx])
                d[idx[fin]] = np.maximum(d[idx[fin]] + f.noise_m * g[fin], 0.0)
                if zones is not None:
                    z = zones[idx[fin]]
                    zones[idx[fin]] = np.maximum(z + f.noise_m * g[fin, None], 0.0)
                ghosts = rest & (draw[:, 1] < f.ghost)
                far = 0.3 if f.value_m is None else f.value_m
                for k, u in zip(idx[ghosts], draw[ghosts, 2], strict=True):
                    self._ghost(np.array([k]), 0.02 + u * (far - 0.02), d, v, ok, nrm, zones)
            elif f.kind == "clock":
                lag = f.drift * (t - f.start_s) + f.jump_s
                age[idx] += lag
                if fr is not None:
                    fr.sample_t[idx] -= lag
            elif f.kind == "bias":
                fin = np.isfinite(d[idx])
                d[idx[fin]] = np.maximum(d[idx[fin]] + f.bias_m, 0.0)
                if zones is not None:
                    zones[idx] = np.maximum(zones[idx] + f.bias_m, 0.0)
        self._frames, self._zones = fr, zones
        self._t_last = t
        return type(r)(d, v, ok, age, r.geom, r.point)

    def _frame_draw(self, i: int, idx: np.ndarray, new: np.ndarray, draw: Any) -> np.ndarray:
        """This frame's random numbers of fault i, drawn again only where a frame is new."""
        old = self._draw.get(i)
        fresh = draw(idx.size)
        if old is None:
            self._draw[i] = fresh
            return fresh
        pick = new[idx]  # a frame keeps its draw until the next frame
        old[pick] = fresh[pick]
        return old

    @staticmethod
    def _ghost(idx, near, d, v, ok, nrm, zones) -> None:
        """A near return that is not there, along each sensor's normal (its nearest zone)."""
        if idx.size == 0:
            return
        closer = ~(d[idx] <= near)
        k = idx[closer]
        d[k], ok[k] = near, True
        v[k] = nrm[k] / np.linalg.norm(nrm[k], axis=1, keepdims=True)
        if zones is not None:
            zones[k, zones.shape[1] // 2] = near
