r"""Time-of-flight sensor models: the parameter sets of ST's VL53L1X, VL53L5CX and VL53L7CX.

A time-of-flight (ToF) sensor does not return the nearest obstacle point in a cone. It splits
its field of view into a grid of *zones* (1 for the single-zone VL53L1X, 4x4 or 8x8 for the
multizone parts) and reports, per zone, the distance to the first surface along that zone's
rays, a few tens of times a second, some milliseconds after the light left. springskin
simulates each zone by casting ``rays_per_zone`` rays (an s x s grid over the zone) against
the world's geometry (:mod:`._raycast`); the zone's distance is the minimum over its rays, and
the reading the controller gets from a sensor is its nearest valid zone, with that zone's axis
as the direction (:mod:`.system`).

Each model is a :class:`ToFSpec`. Figures and where they come from (checked against ST's own
pages where one was found; the rest is marked *not checked* and is a modelling choice):

============== ======= ========== ======= ======= ======== ======= ========= ================
kind           zones   FoV        range   rate    budget   read    min range noise σ(d)
============== ======= ========== ======= ======= ======== ======= ========= ================
vl53l1x        1       27° cone   1.3 m   50 Hz   20 ms    0.5 ms  40 mm     8 mm + 0.5 % d
vl53l5cx-4x4   4x4     45° x 45°  4.0 m   60 Hz   16.7 ms  5 ms    20 mm     5 mm + 1 % d
vl53l5cx-8x8   8x8     45° x 45°  4.0 m   15 Hz   66.7 ms  19 ms   20 mm     5 mm + 1 % d
vl53l7cx-8x8   8x8     60° x 60°  3.5 m   15 Hz   66.7 ms  19 ms   20 mm     5 mm + 1 % d
============== ======= ========== ======= ======= ======== ======= ========= ================

Every model: clocks ±0.67 % (+0.2 % wander per frame), one sensor per bus, dropout 2 %, bias
1 % of the distance on white targets (+2 % towards black ones), targets of 50 % reflectance.

Sources:

- VL53L1X: ST datasheet DocID031281 (rev 2/3): "up to 400 cm", "up to 50 Hz ranging
  frequency", "typical full field-of-view 27°", I²C up to 400 kHz (rev 3) or 1 MHz (rev 2);
  ST's VL53L1X user manual: timing budget 20 ms to 1000 ms, 20 ms only in short distance mode,
  33 ms the minimum for every mode. The model is the short distance mode (the mode that reaches
  50 Hz): its range, about 1.3 m in the dark and little less in bright light, is the figure of
  the seed notes, *not checked* against the datasheet's table here. Minimum range 40 mm and the
  ranging error of about ±20-25 mm: seed notes, *not checked*; σ is chosen so that ±2.5 σ spans
  about ±25 mm at short range.
- VL53L5CX: ST's product description: "accurate ranging up to 400 cm", "fast speeds (60 Hz)",
  "up to 8x8 zones with a wide 63° diagonal FoV" (a 45° x 45° square). 4x4 at up to 60 Hz and
  8x8 at up to 15 Hz: driver documentation (SparkFun, ESP-IDF ``espp/vl53l``), *not checked*
  against ST's datasheet. The range in bright light is much shorter (not modelled: the dark
  figure is used). Minimum range 20 mm and the noise: *not checked* (a modelling choice).
- VL53L7CX: ST's STSW-IMG036 page: "90° diagonal FoV", "60° x 60° square FoV", "8x8 zones",
  "fast speeds (60 Hz) up to 350 cm". That page does not say whether 60 Hz holds for 8x8; the
  model uses the L5CX's 15 Hz for 8x8, as the seed notes do (*not checked*).

Time (:mod:`.schedule`). Each sensor ranges on its own clock: a new frame every period from
its own phase, its mean rate off the nominal by up to ``clock_spread`` and every period
wandering by up to ``clock_drift`` more, so the sensors are not synchronised and their
phases wrap. A frame samples the scene when it starts; its result is ready ``budget_s``
later (the timing budget of the L1X, the whole frame period in the multizone parts'
continuous mode) and reaches the controller when the bus has read it: ``bus_size`` sensors
share a bus (in skin order), one read at a time, ``read_s`` each; a frame the bus has not
read before the sensor's next one is ready is lost. Readings older than ``timeout_s`` (by
default the latency plus a turn of the bus, ``bus_size`` reads, plus two frame periods) count
as failed.

- Clocks: VL53L5CX sensors in 8x8 mode measure 14.9-15.1 Hz each, unsynchronised, their
  clocks drifting apart by up to about 8.7 ms per second (phases wrapping every 8-14 s):
  figures from a skin's bench measurements, *not checked* against a publication. The model:
  ``clock_spread`` 0.0067 (mean rates 14.9-15.1 Hz at 15 Hz) and ``clock_drift`` 0.002 per
  frame, so that no period is off by more than 0.87 %. The L1X's clock: the same figures,
  *not checked* (a modelling choice).
- Bus: reading one VL53L5CX 8x8 result over I²C at 1 MHz takes 19-20 ms with every output
  on (3.3 ms with the unused outputs off), and boards reading 4-5 sensors over one bus reach
  10.5-12.3 Hz per sensor: skin measurements, *not checked* against ST's documents. The model
  reads an 8x8 result in 19 ms, the short end of 19-20 ms (the L7CX's the same, *not
  checked*); a 4x4 result, a quarter of the zones, in 5 ms (*estimated*); an L1X result,
  about 20 bytes at 400 kHz, in 0.5 ms (*estimated*). ``bus_size`` is 1 by default: how
  many sensors share a bus is the board's design, not the sensor's, and one per bus keeps
  the datasheet rate; set ``bus_size = 5`` for a board that reads five sensors over one bus
  (about 10.5 Hz each in 8x8 mode).

Readings. A zone with no surface within range reports nothing seen (valid, infinite); one
whose surface is nearer than ``min_range`` fails (the part cannot range it); otherwise it
fails with probability ``dropout`` per frame (any rate in [0, 1]; Caroleo, Albini and Maiolino,
"On the characterisation of the time-of-flight VL53L5CX sensor by STMicroelectronics for
indoor robotics applications", Sensors 2025, PMC12986679, report invalid rates below 10 %;
the models' default 2 % is *not checked*), and its distance :math:`d` reads

.. math::

    \tilde d = d + b(d) + \sigma(d)\,g, \qquad
    b(d) = b_0 + \Big(b_1 + b_\text{dark}\,\max\big(0, 1 - \rho/\rho_\text{white}\big)\Big) d,
    \qquad \sigma(d) = \sigma_0 + \sigma_1 d,

with :math:`g` standard normal, :math:`b_0` ``bias`` [m], :math:`b_1` ``bias_rel`` [m/m] the
bias's growth with distance on a white target (:math:`\rho_\text{white}` = 88 %, the
reflectance of ST's white reference target), :math:`b_\text{dark}` ``bias_dark`` its extra
growth towards a black one, :math:`\rho` ``target_reflectance`` (one figure for every
target), :math:`\sigma_0` ``noise`` and :math:`\sigma_1` ``noise_rel``. The paper above (and
Caroleo et al., "Tiny LiDARs for manipulator self-awareness", arXiv:2503.03449) report a
near-linear range-dependent bias and larger errors on dark targets; the models' figures
(:math:`b_0` = 0, :math:`b_1` = 1 %, :math:`b_\text{dark}` = 2 %, reading long, and
:math:`\rho` = 50 %) are *not checked* against its numbers (a modelling choice; reading long
is the unsafe side). Not modelled: the range lost on dark targets and in bright light, the
incidence angle, multiple targets per zone, interference between sensors.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from springskin.errors import SpringskinError

__all__ = ["TOF_KINDS", "SENSOR_KINDS", "WHITE_REFLECTANCE", "ToFSpec", "tof_spec"]

#: The reflectance of ST's white reference target, where ``bias_rel`` holds.
WHITE_REFLECTANCE = 0.88


@dataclass(frozen=True)
class ToFSpec:
    r"""One time-of-flight sensor model.

    Attributes:
        kind: the model's name.
        zones: (rows, columns) of the zone grid.
        fov_deg: full field of view [deg] of the square zone grid (or of the cone).
        circular: the field of view is a cone of full angle ``fov_deg`` (rays outside it are
            dropped), not a square.
        range: the longest distance ranged [m] (in the dark).
        min_range: nearer surfaces make the zone fail [m].
        rate_hz: frames per second.
        budget_s: measurement time of one frame [s].
        read_s: the bus's read of one result [s].
        noise: noise standard deviation at zero distance, :math:`\sigma_0` [m].
        noise_rel: growth of the standard deviation with distance, :math:`\sigma_1` [m/m].
        dropout: probability that a zone fails in a frame.
        rays_per_zone: rays cast per zone, a square number (an s x s grid).
        timeout_s: readings older than this fail [s]; None: the latency, a turn of the bus
            (``bus_size`` reads) and 2 frame periods.
        self_mask: discard zones whose return the robot's own geometry explains.
        mask_tol: tolerance of the self-mask [m].
        clock_spread: each sensor's mean rate is off the nominal by a fraction drawn
            uniformly in this bound [1].
        clock_drift: each frame period wanders by a fraction drawn uniformly in this bound [1].
        bus_size: sensors sharing one bus, assigned in skin order.
        bias: range bias at zero distance, :math:`b_0` [m] (positive: reads long).
        bias_rel: its growth with distance on a white target, :math:`b_1` [m/m].
        bias_dark: the growth's increase from a white target towards a black one [m/m].
        target_reflectance: the targets' reflectance :math:`\rho`, in (0, 1].
    """

    kind: str
    zones: tuple[int, int]
    fov_deg: float
    circular: bool
    range: float
    min_range: float
    rate_hz: float
    budget_s: float
    read_s: float
    noise: float
    noise_rel: float
    dropout: float
    rays_per_zone: int
    timeout_s: float | None = None
    self_mask: bool = True
    mask_tol: float = 0.01
    clock_spread: float = 0.0067
    clock_drift: float = 0.002
    bus_size: int = 1
    bias: float = 0.0
    bias_rel: float = 0.01
    bias_dark: float = 0.02
    target_reflectance: float = 0.5

    def __post_init__(self) -> None:
        def bad(name: str, expected: str, got: object) -> SpringskinError:
            return SpringskinError(f"sensor_model.{name}: expected {expected}, got {got}")

        def positive(name: str, v: float) -> None:
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise bad(name, "a finite value > 0", v)

        def non_negative(name: str, v: float) -> None:
            if not (isinstance(v, int | float) and math.isfinite(v) and v >= 0):
                raise bad(name, "a finite value >= 0", v)

        positive("rate_hz", self.rate_hz)
        positive("range", self.range)
        non_negative("min_range", self.min_range)
        non_negative("budget_s", self.budget_s)
        non_negative("read_s", self.read_s)
        for name in ("clock_spread", "clock_drift"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and 0.0 <= v <= 0.2):
                raise bad(name, "a fraction in [0, 0.2]", v)
        if not (isinstance(self.bus_size, int) and 1 <= self.bus_size <= 64):
            raise bad("bus_size", "an integer in [1, 64]", self.bus_size)
        for name in ("bias", "bias_rel", "bias_dark"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and abs(v) <= 1.0):
                raise bad(name, "a finite value in [-1, 1]", v)
        r = self.target_reflectance
        if not (isinstance(r, int | float) and 0.0 < r <= 1.0):
            raise bad("target_reflectance", "a reflectance in (0, 1]", r)
        non_negative("noise", self.noise)
        non_negative("noise_rel", self.noise_rel)
        non_negative("mask_tol", self.mask_tol)
        if not 0.0 < self.fov_deg < 180.0:
            raise bad("fov_deg", "a value in (0, 180) for a time-of-flight sensor", self.fov_deg)
        if not 0.0 <= self.dropout <= 1.0:
            raise bad("dropout", "a value in [0, 1]", self.dropout)
        s = math.isqrt(int(self.rays_per_zone)) if self.rays_per_zone >= 1 else 0
        if not (isinstance(self.rays_per_zone, int) and s * s == self.rays_per_zone and s >= 1):
            raise bad(
                "rays_per_zone", "a square number >= 1 (1, 4, 9, 16, ...)", self.rays_per_zone
            )
        if self.timeout_s is not None:
            positive("timeout_s", self.timeout_s)
        if self.min_range >= self.range:
            raise bad("min_range", f"less than the range {self.range}", self.min_range)

    @property
    def latency_s(self) -> float:
        """Measurement time plus one read of the bus [s] (a free bus, the nominal clock)."""
        return self.budget_s + self.read_s

    @property
    def bus_s(self) -> float:
        """The bus's read of one result [s] (``read_s``, under its earlier name)."""
        return self.read_s

    @property
    def period_s(self) -> float:
        """Time between frames [s]."""
        return 1.0 / self.rate_hz

    @property
    def timeout(self) -> float:
        """Age beyond which a held reading fails [s]."""
        if self.timeout_s is not None:
            return self.timeout_s
        return self.latency_s + self.bus_size * self.read_s + 2.0 * self.period_s

    @property
    def bias_slope(self) -> float:
        """The bias's growth with distance at ``target_reflectance`` [m/m]."""
        dark = max(0.0, 1.0 - self.target_reflectance / WHITE_REFLECTANCE)
        return self.bias_rel + self.bias_dark * dark

    @property
    def n_zones(self) -> int:
        """Zones per sensor."""
        return self.zones[0] * self.zones[1]


_SPECS: dict[str, ToFSpec] = {
    "vl53l1x": ToFSpec(
        kind="vl53l1x",
        zones=(1, 1),
        fov_deg=27.0,
        circular=True,
        range=1.3,
        min_range=0.04,
        rate_hz=50.0,
        budget_s=0.020,
        read_s=0.0005,
        noise=0.008,
        noise_rel=0.005,
        dropout=0.02,
        rays_per_zone=25,
    ),
    "vl53l5cx-4x4": ToFSpec(
        kind="vl53l5cx-4x4",
        zones=(4, 4),
        fov_deg=45.0,
        circular=False,
        range=4.0,
        min_range=0.02,
        rate_hz=60.0,
        budget_s=1.0 / 60.0,
        read_s=0.005,
        noise=0.005,
        noise_rel=0.01,
        dropout=0.02,
        rays_per_zone=4,
    ),
    "vl53l5cx-8x8": ToFSpec(
        kind="vl53l5cx-8x8",
        zones=(8, 8),
        fov_deg=45.0,
        circular=False,
        range=4.0,
        min_range=0.02,
        rate_hz=15.0,
        budget_s=1.0 / 15.0,
        read_s=0.019,
        noise=0.005,
        noise_rel=0.01,
        dropout=0.02,
        rays_per_zone=1,
    ),
    "vl53l7cx-8x8": ToFSpec(
        kind="vl53l7cx-8x8",
        zones=(8, 8),
        fov_deg=60.0,
        circular=False,
        range=3.5,
        min_range=0.02,
        rate_hz=15.0,
        budget_s=1.0 / 15.0,
        read_s=0.019,
        noise=0.005,
        noise_rel=0.01,
        dropout=0.02,
        rays_per_zone=1,
    ),
}

#: The time-of-flight models by name.
TOF_KINDS: tuple[str, ...] = tuple(_SPECS)
#: Every sensor model: the ideal nearest-point sensor and the time-of-flight models.
SENSOR_KINDS: tuple[str, ...] = ("ideal", *TOF_KINDS)


def tof_spec(kind: str, **overrides: object) -> ToFSpec:
    """The parameter set of a time-of-flight model, with overrides.

    Args:
        kind: one of :data:`TOF_KINDS`.
        **overrides: fields of :class:`ToFSpec` to change (e.g. ``rate_hz``, ``noise``,
            ``dropout``, ``rays_per_zone``, ``self_mask``, ``clock_spread``, ``bus_size``,
            ``read_s``, ``bias_rel``, ...); ``latency_s`` sets the read time so that budget +
            read equals it. None values are ignored.

    Raises:
        SpringskinError: an unknown kind, an unknown field or a value out of its domain.
    """
    if kind not in _SPECS:
        raise SpringskinError(
            f"sensor_model.kind: unknown sensor model {kind!r}; valid: {', '.join(SENSOR_KINDS)}"
        )
    spec = _SPECS[kind]
    fields = {k: v for k, v in overrides.items() if v is not None}
    latency = fields.pop("latency_s", None)
    rate = fields.get("rate_hz")
    multizone = spec.n_zones > 1
    if multizone and isinstance(rate, int | float) and rate > 0 and "budget_s" not in fields:
        # continuous multizone ranging: the measurement fills the frame
        fields["budget_s"] = 1.0 / float(rate)
    known = set(ToFSpec.__dataclass_fields__) - {"kind"}
    unknown = sorted(set(fields) - known)
    if unknown:
        raise SpringskinError(
            f"sensor_model: unknown override {unknown[0]!r}; valid: "
            f"{', '.join(sorted(known | {'latency_s'}))}"
        )
    spec = replace(spec, **fields)  # type: ignore[arg-type]
    if latency is not None:
        lat = float(latency)  # type: ignore[arg-type]
        if not (math.isfinite(lat) and lat >= 0):
            raise SpringskinError(f"sensor_model.latency_s: expected a value >= 0, got {lat}")
        budget = min(spec.budget_s, lat)
        spec = replace(spec, budget_s=budget, read_s=lat - budget)
    return spec
