r"""The sensor skin: where the proximity sensors sit on the robot and their springs.

A skin is a list of sensor placements, read from TOML::

    [[sensor]]
    name = "base_front"
    link = "base_link"          # the body the sensor is fixed to
    position = [0.29, 0.0, 0.0] # in the link's frame [m]
    normal = [1.0, 0.0, 0.0]    # outward normal in the link's frame (normalised on load)
    rest_length = 0.9           # r_k [m], the spring's rest length
    threshold = 0.4             # f_k [m], where the task combination function is 1/2
    range = 1.0                 # f_s [m], the sensor's field-of-view radius
    enabled = true

Each placement must satisfy the thesis's constraint :math:`f_k \le r_k \le f_{s,k}` and all
numbers must be finite. Errors name the file, the sensor and the field.
"""

from __future__ import annotations

import builtins
import math
import tomllib
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, fields
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from springskin.errors import InvalidFile, InvalidName, InvalidParameter, did_you_mean

__all__ = [
    "COVER_RADIUS",
    "PRESET_NAMES",
    "SENSOR_FIELDS",
    "LinkCoverage",
    "Sensor",
    "Skin",
    "auto_layout",
    "load_skin",
    "parse_skin",
    "preset",
    "read_toml",
    "skin_coverage",
]

#: The file schema's names, kept here for the modules that import them from this one; they
#: live in :mod:`springskin.robot.skin_schema` (pydantic, the ``sim`` extra), imported on use.
_SCHEMA_NAMES = (
    "SensorSpec",
    "SkinFile",
    "fields_at",
    "schema_problems",
    "validation_error_to_invalid_file",
)


def __getattr__(name: str) -> Any:
    if name in _SCHEMA_NAMES:
        from springskin.robot import skin_schema

        return getattr(skin_schema, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _finite_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


@dataclass(frozen=True)
class Sensor:
    r"""One sensor placement, validated at construction (numpy and the standard library only).

    The fields of a skin file's ``[[sensor]]`` table. A wrong field raises
    :class:`~springskin.errors.InvalidParameter` naming it (a skin file's errors name the
    file and the sensor too, see :func:`parse_skin`).

    Attributes:
        name: unique within the skin.
        link: the robot body the sensor is fixed to.
        position: where it sits, in the link's frame [m].
        normal: the outward direction it looks along, in the link's frame (normalised here).
        rest_length: :math:`r_k`, the spring's rest length [m], > 0.
        threshold: :math:`f_k`, where the task combination function gives 1/2 [m], >= 0.
        range: :math:`f_s`, how far the sensor sees [m], > 0.
        enabled: False: the sensor is ignored.
    """

    name: str
    link: str
    position: tuple[float, float, float]
    normal: tuple[float, float, float]
    rest_length: float
    threshold: float
    range: float
    enabled: bool = True

    def __post_init__(self) -> None:
        for key in ("name", "link"):
            if not isinstance(getattr(self, key), str) or not getattr(self, key):
                raise InvalidParameter(f"sensor.{key}", "a non-empty string")
        for key in ("position", "normal"):
            v = getattr(self, key)
            if not isinstance(v, Sequence) or len(v) != 3 or not all(map(_finite_number, v)):
                raise InvalidParameter(f"sensor.{key}", f"[x, y, z]: 3 finite numbers, got {v!r}")
            object.__setattr__(self, key, tuple(float(x) for x in v))
        v = self.normal
        n = math.sqrt(sum(x * x for x in v))  # as the file schema normalises it
        if n < 1e-9:
            raise InvalidParameter("sensor.normal", "a non-zero vector")
        object.__setattr__(self, "normal", (v[0] / n, v[1] / n, v[2] / n))
        for key, strict in (("rest_length", True), ("threshold", False), ("range", True)):
            x = getattr(self, key)
            if not _finite_number(x) or (x <= 0 if strict else x < 0):
                bound = "> 0" if strict else ">= 0"
                raise InvalidParameter(f"sensor.{key}", f"a finite number {bound} [m], got {x!r}")
            object.__setattr__(self, key, float(x))
        if not isinstance(self.enabled, bool):
            raise InvalidParameter("sensor.enabled", f"true or false, got {self.enabled!r}")
        if not self.threshold <= self.rest_length <= self.range:
            raise InvalidParameter(
                "sensor",
                f"threshold <= rest_length <= range (f <= r_k <= f_s), got "
                f"{self.threshold} <= {self.rest_length} <= {self.range}",
            )

    @classmethod
    def _checked(cls, values: Mapping[str, Any]) -> Sensor:
        """A placement the file schema validated already (its normal normalised once)."""
        out = object.__new__(cls)
        for f in fields(cls):
            object.__setattr__(out, f.name, values[f.name])
        return out

    def as_dict(self) -> dict[str, Any]:
        """The fields by name, as a skin file's ``[[sensor]]`` table holds them."""
        return {f.name: getattr(self, f.name) for f in fields(self)}


#: The fields of a sensor table (all but ``enabled`` required).
SENSOR_FIELDS = tuple(f.name for f in fields(Sensor))
_REQUIRED = SENSOR_FIELDS[:-1]


def _sensor_at(source: object, where: str, values: Mapping[str, Any]) -> Sensor:
    """A :class:`Sensor` from a table; an error is an :class:`InvalidFile` at ``where``."""
    unknown = sorted(set(values) - set(SENSOR_FIELDS))
    if unknown:
        hint = did_you_mean(unknown[0], SENSOR_FIELDS) or ";"
        raise InvalidFile(
            source,
            f"{where}.{unknown[0]}",
            f"unknown field{hint} valid: {', '.join(SENSOR_FIELDS)}",
        )
    missing = [k for k in _REQUIRED if k not in values]
    if missing:
        raise InvalidFile(source, f"{where}.{missing[0]}", "expected a value (missing)")
    try:
        return Sensor(**values)
    except InvalidParameter as err:
        field = err.name.removeprefix("sensor")
        raise InvalidFile(source, where + field, f"expected {err.expected}") from None


def _plain_file(data: dict[str, Any], source: str) -> tuple[str | None, list[Sensor]]:
    """A skin file checked without the file schema (pydantic absent): the same rules."""
    for key in data:
        if key not in ("name", "sensor"):
            raise InvalidFile(source, key, "unknown field; valid: name, sensor")
    name = data.get("name")
    if name is not None and not isinstance(name, str):
        raise InvalidFile(source, "name", f"expected a string, got {name!r}")
    tables = data.get("sensor")
    if not isinstance(tables, list) or not tables:
        raise InvalidFile(source, "sensor", "expected at least one [[sensor]] table")
    out = []
    for k, s in enumerate(tables):
        if not isinstance(s, dict):
            raise InvalidFile(source, f"sensor[{k}]", "expected a table")
        nm = s.get("name")
        where = f"sensor[{k}]" + (f" ({nm!r})" if isinstance(nm, str) and nm else "")
        out.append(_sensor_at(source, where, s))
    return name, out


def _file_sensors(data: dict[str, Any], source: str) -> tuple[str | None, list[Sensor]]:
    """The name and sensors of a skin file: by the file schema, or without it when absent."""
    try:
        from springskin.robot import skin_schema
    except ImportError:  # pydantic is not installed: the core's own check
        return _plain_file(data, source)
    try:
        doc = skin_schema.SkinFile(**data)
    except skin_schema.ValidationError as err:
        raise skin_schema.validation_error_to_invalid_file(
            source, err, data, skin_schema.SkinFile
        ) from None
    return doc.name, [Sensor._checked(s.model_dump()) for s in doc.sensor]


@dataclass(frozen=True)
class Skin:
    """A validated skin with its data as read-only arrays.

    Attributes:
        name: the preset's or file's name.
        sensors: the placements.
    """

    name: str
    sensors: tuple[Sensor, ...]

    def __post_init__(self) -> None:
        arrays = {
            "positions": np.array([s.position for s in self.sensors], float).reshape(-1, 3),
            "normals": np.array([s.normal for s in self.sensors], float).reshape(-1, 3),
            "rest_length": np.array([s.rest_length for s in self.sensors], float),
            "threshold": np.array([s.threshold for s in self.sensors], float),
            "range": np.array([s.range for s in self.sensors], float),
            "enabled": np.array([s.enabled for s in self.sensors], bool),
        }
        for key, arr in arrays.items():
            arr.setflags(write=False)
            object.__setattr__(self, key, arr)

    positions: np.ndarray = None  # type: ignore[assignment]
    normals: np.ndarray = None  # type: ignore[assignment]
    rest_length: np.ndarray = None  # type: ignore[assignment]
    threshold: np.ndarray = None  # type: ignore[assignment]
    range: np.ndarray = None  # type: ignore[assignment]
    enabled: np.ndarray = None  # type: ignore[assignment]

    def __len__(self) -> int:
        return len(self.sensors)

    def __repr__(self) -> str:
        return f"Skin({self.name!r}, N={len(self)}, links={sorted(set(self.links))})"

    @property
    def links(self) -> tuple[str, ...]:
        """The link of each sensor."""
        return tuple(s.link for s in self.sensors)

    @property
    def names(self) -> tuple[str, ...]:
        """The name of each sensor."""
        return tuple(s.name for s in self.sensors)

    def with_params(
        self,
        *,
        per_link: dict[str, dict[str, float | bool]] | None = None,
        **common: float | bool,
    ) -> Skin:
        """A copy with spring parameters replaced (validated again).

        Args:
            per_link: link name -> fields (rest_length, threshold, range, enabled) for the
                sensors on that link; applied after ``common``.
            **common: the same fields for every sensor.

        Raises:
            InvalidFile: a resulting sensor breaks f <= r_k <= f_s.
            InvalidName: a link in ``per_link`` carries no sensor.
        """
        per_link = per_link or {}
        unknown = set(per_link) - set(self.links)
        if unknown:
            raise InvalidName("link with sensors", sorted(unknown)[0], set(self.links))
        out = []
        for k, s in enumerate(self.sensors):
            values = s.as_dict()
            values.update(common)
            values.update(per_link.get(s.link, {}))
            out.append(_sensor_at(f"skin {self.name}", f"sensor[{k}] ({s.name!r})", values))
        return Skin(self.name, tuple(out))


def parse_skin(data: dict[str, Any], source: str, links: Iterable[str] | None = None) -> Skin:
    """Validate a skin given as a dict (the TOML's content).

    Args:
        data: the parsed document.
        source: where it came from, for messages.
        links: the robot's valid link names; None skips that check.
    """
    name, sensors = _file_sensors(data, source)
    names = [s.name for s in sensors]
    for k, nm in enumerate(names):
        if names.index(nm) != k:
            raise InvalidFile(source, f"sensor[{k}] ({nm!r}).name", "expected a unique name")
    if links is not None:
        valid = set(links)
        for k, s in enumerate(sensors):
            if s.link not in valid:
                raise InvalidFile(
                    source,
                    f"sensor[{k}] ({s.name!r}).link",
                    f"unknown link {s.link!r}; valid: {', '.join(sorted(valid))}",
                )
    return Skin(name or Path(source).stem, tuple(sensors))


def load_skin(path: str | Path, links: Iterable[str] | None = None) -> Skin:
    """Read and validate a skin TOML file.

    Raises:
        InvalidFile: unreadable, not TOML, or a field is wrong (the message names it).
    """
    p = Path(path)
    return parse_skin(read_toml(p), str(p), links)


def read_toml(path: Path) -> dict[str, Any]:
    """Read a TOML file; an unreadable file or bad syntax is an :class:`InvalidFile`."""
    try:
        return tomllib.loads(path.read_text())
    except OSError as err:
        raise InvalidFile(path, "(file)", f"cannot read: {err.strerror}") from None
    except tomllib.TOMLDecodeError as err:
        raise InvalidFile(path, "(syntax)", f"expected TOML: {err}") from None


def _preset_files() -> dict[str, Path]:
    root = resources.files("springskin.skins")
    return {Path(str(f)).stem: Path(str(f)) for f in root.iterdir() if str(f).endswith(".toml")}


PRESET_NAMES: tuple[str, ...] = ("base8", "base_arm16", "full17", "tof87")


def preset(name: str, links: Iterable[str] | None = None) -> Skin:
    """A shipped skin preset by name (``base8``, ``base_arm16``, ``full17``, ``tof87``).

    ``tof87`` is full17 with 70 more sensors laid out for the VL53L5CX's 4x4 zones, with the
    zones the robot's own links mask counted blind (:mod:`springskin.robot.coverage`; its
    file says how).

    Raises:
        InvalidName: not a preset; the message lists them.
    """
    files = _preset_files()
    if name not in files:
        raise InvalidName("skin preset", name, files)
    return load_skin(files[name], links)


def auto_layout(
    model: Any,
    links: Sequence[str],
    n: int,
    *,
    seed: int = 0,
    rest_length: float = 0.3,
    threshold: float = 0.2,
    range: float = 0.5,  # noqa: A002 - the field's name
    candidates_per_point: int = 40,
) -> Skin:
    """Spread N sensors evenly over the collision geometry of chosen links.

    Candidates are drawn uniformly over the surfaces of the links' collision geoms
    (area-weighted; boxes, spheres, capsules, cylinders, and meshes on their triangles), so
    each link gets sensors in proportion to its area; then N of them are kept by
    farthest-point sampling, which spreads them evenly. Each sensor sits on the surface with
    its outward normal. Geoms that collide with nothing (visual ones) are left bare.
    Deterministic for a given seed.

    Args:
        model: the robot's ``mujoco.MjModel``.
        links: bodies to cover.
        n: number of sensors.
        seed: random seed.
        rest_length: r_k for all [m].
        threshold: f_k for all [m].
        range: f_s for all [m].
        candidates_per_point: candidate density.

    Raises:
        InvalidName: a link is not a body of the model or has no supported geometry.
    """
    import mujoco

    from springskin.robot.surface import (
        geom_area,
        geom_signed_distance,
        mesh_triangles,
        sample_geom_surface,
        sample_triangles,
    )

    if n < 1:
        raise InvalidFile("auto_layout", "n", f"expected at least 1 sensor, got {n}")
    springs = {"rest_length": rest_length, "threshold": threshold, "range": range}
    probe = {"name": "auto", "link": "auto", "position": (0, 0, 0), "normal": (0, 0, 1)}
    _sensor_at("auto_layout", "springs", probe | springs)
    rng = np.random.default_rng(seed)
    valid_links = {model.body(i).name for i in builtins.range(model.nbody)}
    geoms: list[tuple[str, int]] = []
    for link in links:
        bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, link)
        if bid < 0:
            raise InvalidName("link", link, valid_links)
        geoms += [(link, int(g)) for g in np.flatnonzero(model.geom_bodyid == bid)]

    collidable = [lg for lg in geoms if model.geom_contype[lg[1]] or model.geom_conaffinity[lg[1]]]
    geoms = collidable or geoms  # visual-only geoms (contype = conaffinity = 0) carry no sensor
    mesh_type = int(mujoco.mjtGeom.mjGEOM_MESH)
    tris = {
        g: mesh_triangles(model, int(model.geom_dataid[g]))
        for _, g in geoms
        if int(model.geom_type[g]) == mesh_type
    }

    def shape(g: int) -> tuple[int, np.ndarray, np.ndarray]:
        return int(model.geom_type[g]), model.geom_size[g], np.zeros(3)

    def area_of(g: int) -> float:
        if g in tris:
            return sample_triangles(tris[g], 0, rng)[2]
        return geom_area(*shape(g)[:2])

    areas = np.array([area_of(g) for _, g in geoms])
    if len(geoms) == 0 or areas.sum() <= 0:
        raise InvalidName("link with supported geometry", ",".join(links), valid_links)
    # Spread the points in the world at the model's reference pose, store them per link.
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    counts = rng.multinomial(n * candidates_per_point, areas / areas.sum())
    local, normal, world, owner, source = [], [], [], [], []
    for (link, g), c in zip(geoms, counts, strict=True):
        if c == 0:
            continue
        if g in tris:
            p, nn, _ = sample_triangles(tris[g], c, rng)
        else:
            p, nn = sample_geom_surface(*shape(g)[:2], c, rng)
        Rg = np.empty(9)
        mujoco.mju_quat2Mat(Rg, model.geom_quat[g])
        Rg = Rg.reshape(3, 3)
        local.append(p @ Rg.T + model.geom_pos[g])
        normal.append(nn @ Rg.T)
        b = int(model.geom_bodyid[g])
        world.append(local[-1] @ data.xmat[b].reshape(3, 3).T + data.xpos[b])
        owner += [link] * c
        source += [g] * c
    P, Nn, W = np.vstack(local), np.vstack(normal), np.vstack(world)
    # Drop candidates buried inside another geom (a wheel's side inside the chassis): blind.
    src = np.array(source)
    keep = np.ones(len(W), dtype=bool)
    for g in builtins.range(model.ngeom):
        gtype, size, centre = shape(g)
        if geom_area(gtype, size) <= 0:  # primitives only: a mesh buries nothing here
            continue
        if not (model.geom_contype[g] or model.geom_conaffinity[g]):
            continue
        local_w = (W - data.geom_xpos[g]) @ data.geom_xmat[g].reshape(3, 3) - centre
        keep &= (geom_signed_distance(gtype, size, local_w) >= -1e-6) | (src == g)
    idx = np.flatnonzero(keep)
    P, Nn, W = P[idx], Nn[idx], W[idx]
    owner = [owner[i] for i in idx]
    chosen = [int(rng.integers(len(P)))]
    dist = np.full(len(P), np.inf)
    for _ in builtins.range(1, n):
        dist = np.minimum(dist, np.linalg.norm(W - W[chosen[-1]], axis=1))
        chosen.append(int(np.argmax(dist)))
    sensors = tuple(
        Sensor(
            name=f"auto_{i}",
            link=owner[c],
            position=(float(P[c, 0]), float(P[c, 1]), float(P[c, 2])),
            normal=(float(Nn[c, 0]), float(Nn[c, 1]), float(Nn[c, 2])),
            rest_length=rest_length,
            threshold=threshold,
            range=range,
        )
        for i, c in enumerate(chosen)
    )
    return Skin(f"auto{n}", sensors)


#: Radius around a sensor within which a link's surface counts as covered [m].
COVER_RADIUS = 0.05


@dataclass(frozen=True)
class LinkCoverage:
    """How well a skin covers one link.

    Attributes:
        link: the body.
        area: its collision geometry's surface area [m^2].
        sensors: the sensors on it.
        covered: the fraction of its surface within :data:`COVER_RADIUS` of one of them.
    """

    link: str
    area: float
    sensors: int
    covered: float


def skin_coverage(
    model: Any, skin: Skin, links: Sequence[str], *, samples: int = 4000, seed: int = 0
) -> list[LinkCoverage]:
    """Per link, its area, its sensors and the share of its surface they cover.

    The surface is sampled uniformly (``samples`` points over all ``links``, by area, as
    :func:`auto_layout` draws them); a sample is covered when a sensor of the same link lies
    within :data:`COVER_RADIUS` of it, in the link's frame.
    """
    import mujoco

    from springskin.robot.surface import (
        geom_area,
        mesh_triangles,
        sample_geom_surface,
        sample_triangles,
    )

    rng = np.random.default_rng(seed)
    out = []
    per: dict[str, list[tuple[int, float]]] = {}
    for link in links:
        bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, link)
        gs = [int(g) for g in np.flatnonzero(model.geom_bodyid == bid)]
        col = [g for g in gs if model.geom_contype[g] or model.geom_conaffinity[g]] or gs
        items = []
        for g in col:
            if int(model.geom_type[g]) == int(mujoco.mjtGeom.mjGEOM_MESH):
                area = sample_triangles(mesh_triangles(model, int(model.geom_dataid[g])), 0, rng)[2]
            else:
                area = geom_area(int(model.geom_type[g]), model.geom_size[g])
            items.append((g, area))
        per[link] = items
    total = sum(a for items in per.values() for _, a in items) or 1.0
    for link, items in per.items():
        area = sum(a for _, a in items)
        pos = np.array([p for lk, p in zip(skin.links, skin.positions, strict=True) if lk == link])
        pts = []
        for g, a in items:
            c = max(1, int(round(samples * a / total))) if a > 0 else 0
            if c == 0:
                continue
            if int(model.geom_type[g]) == int(mujoco.mjtGeom.mjGEOM_MESH):
                p, _, _ = sample_triangles(mesh_triangles(model, int(model.geom_dataid[g])), c, rng)
            else:
                p, _ = sample_geom_surface(int(model.geom_type[g]), model.geom_size[g], c, rng)
            R = np.empty(9)
            mujoco.mju_quat2Mat(R, model.geom_quat[g])
            pts.append(p @ R.reshape(3, 3).T + model.geom_pos[g])
        if pts and len(pos):
            P = np.vstack(pts)
            d = np.linalg.norm(P[:, None, :] - pos[None, :, :], axis=2).min(axis=1)
            covered = float(np.mean(d <= COVER_RADIUS))
        else:
            covered = 0.0
        out.append(LinkCoverage(link, float(area), len(pos), covered))
    return out
