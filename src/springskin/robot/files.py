r"""Robot files as roboticists have them: ROS package paths, foreign meshes, placeholder inertias.

A URDF from a ROS description package rarely compiles in MuJoCo as shipped. Before MuJoCo
reads it, :func:`read_robot_file` rewrites a copy in memory:

- ``package://NAME/rest`` mesh URIs are resolved (:func:`find_package`): the ``packages``
  table given by the user first, then ``ROS_PACKAGE_PATH`` (a folder NAME, or a folder whose
  ``package.xml`` names NAME, under each entry), ``AMENT_PREFIX_PATH`` (``share/NAME``), and
  last the folders above the robot file (a folder named NAME, or holding ``package.xml`` with
  that name); ``file://`` URIs become paths;
- meshes MuJoCo cannot read (it reads STL, OBJ and MSH; ``.dae`` and the others trimesh knows)
  are converted to STL with trimesh, once: the converted file is cached under
  :func:`cache_dir`, keyed by the SHA-256 of the source file (a COLLADA file's
  ``<unit meter>`` is applied, as RViz does);
- ``<visual>`` elements are dropped (MuJoCo discards URDF visuals anyway, and their meshes
  then need not exist);
- an ``<inertial>`` MuJoCo would refuse (mass not positive, a principal moment not positive or
  the triangle inequality :math:`I_1 + I_2 \ge I_3` violated) is repaired for simulation:
  mass :math:`\max(m, m_{min})` with :data:`MIN_MASS`, the inertia replaced by the isotropic
  :math:`\max(\operatorname{tr} I / 3,\ \tfrac{2}{5} m r_{min}^2)\,\mathbb{1}` of a ball of
  radius :data:`MIN_RADIUS`; each repair is reported, naming the link;
- ``base = "planar"`` puts the robot on an omnidirectional base: three joints ``base_x``,
  ``base_y`` (prismatic) and ``base_yaw`` (continuous) above its root link, with the speed
  limits of :data:`PLANAR_BASE_SPEED`.

MJCF files (MuJoCo Menagerie's layout: ``meshdir``, default classes, ``<include>``,
keyframes, actuators) are read by MuJoCo itself; only their meshes in foreign formats are
converted, and bodies with invalid explicit inertias repaired the same way.
"""

from __future__ import annotations

import hashlib
import os
import re
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from springskin.errors import InvalidFile, PeerUnavailable

__all__ = [
    "MIN_MASS",
    "MIN_RADIUS",
    "NATIVE_MESH",
    "PLANAR_BASE_SPEED",
    "RobotFile",
    "cache_dir",
    "convert_mesh",
    "find_package",
    "read_robot_file",
]

#: Mesh formats MuJoCo reads itself (others are converted to STL).
NATIVE_MESH = (".stl", ".obj", ".msh")
#: Smallest mass given to a link whose mass is not positive [kg].
MIN_MASS = 1e-3
#: Radius of the ball whose inertia replaces an invalid one at the least [m].
MIN_RADIUS = 0.01
#: Speed limits of the joints of a planar base: base_x, base_y [m/s], base_yaw [rad/s].
PLANAR_BASE_SPEED = {"base_x": 0.8, "base_y": 0.8, "base_yaw": 1.0}


@dataclass
class RobotFile:
    """A robot file read and rewritten for MuJoCo (see the module's description).

    Attributes:
        path: the file.
        kind: ``urdf`` or ``mjcf``.
        text: the rewritten URDF (None for MJCF, which MuJoCo reads from ``path``).
        velocity: the URDF's ``<limit velocity>`` per joint [m/s, rad/s].
        packages: package name -> the folder it was resolved to.
        repairs: what was changed, one line each (names the link or mesh).
        planar: whether a planar base was added.
    """

    path: Path
    kind: str
    text: str | None = None
    velocity: dict[str, float] = field(default_factory=dict)
    packages: dict[str, Path] = field(default_factory=dict)
    repairs: list[str] = field(default_factory=list)
    planar: bool = False

    def spec(self) -> mujoco.MjSpec:
        """A fresh spec of the file (URDF fixed links kept as bodies).

        Raises:
            InvalidFile: MuJoCo cannot read it (its whole message, which names the element).
        """
        try:
            if self.text is not None:
                spec = mujoco.MjSpec.from_string(self.text)
                spec.compiler.fusestatic = False
            else:
                spec = mujoco.MjSpec.from_file(str(self.path))
                _mjcf_meshes(spec, self)
                _mjcf_inertias(spec, self)
                if self.planar:
                    spec = _planar_mjcf(spec, self)
        except ValueError as err:
            raise InvalidFile(self.path, "(model)", _mujoco_message(err)) from None
        return spec


def _mujoco_message(err: Exception) -> str:
    lines = [ln.strip() for ln in str(err).strip().splitlines() if ln.strip()]
    return "MuJoCo cannot compile it: " + "; ".join(lines)


def cache_dir() -> Path:
    """Where converted meshes are kept: ``$SPRINGSKIN_CACHE_DIR``, else the user cache dir."""
    env = os.environ.get("SPRINGSKIN_CACHE_DIR")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "springskin"


def _package_name(folder: Path) -> str | None:
    xml = folder / "package.xml"
    if not xml.is_file():
        return None
    try:
        name = ET.parse(xml).getroot().findtext("name")
    except (OSError, ET.ParseError):
        return None
    return name.strip() if name else None


def find_package(
    name: str, robot_file: Path, packages: Mapping[str, str | Path] | None = None
) -> tuple[Path | None, list[str]]:
    """The folder of ROS package ``name``, and where it was looked for.

    Order: ``packages`` (relative to the robot file's folder), ``ROS_PACKAGE_PATH``,
    ``AMENT_PREFIX_PATH`` (``share/NAME``), then the folders above the robot file.
    """
    tried: list[str] = []
    if packages and name in packages:
        p = Path(packages[name]).expanduser()
        if not p.is_absolute():
            p = robot_file.parent / p
        if p.is_dir():
            return p, tried
        tried.append(f"packages.{name} = {p} (no such folder)")
    for entry in filter(None, os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep)):
        root = Path(entry)
        if (root / name).is_dir():
            return root / name, tried
        if _package_name(root) == name:
            return root, tried
        if root.is_dir():
            for sub in sorted(root.iterdir()):
                if sub.is_dir() and _package_name(sub) == name:
                    return sub, tried
    tried.append("ROS_PACKAGE_PATH")
    for entry in filter(None, os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep)):
        share = Path(entry) / "share" / name
        if share.is_dir():
            return share, tried
    tried.append("AMENT_PREFIX_PATH (share/NAME)")
    for up in robot_file.resolve().parents:
        if up.name == name or _package_name(up) == name:
            return up, tried
        if (up / name).is_dir() and _package_name(up / name) in (name, None):
            return up / name, tried
    tried.append(f"the folders above {robot_file}")
    return None, tried


def convert_mesh(src: Path) -> Path:
    """An STL copy of a mesh MuJoCo cannot read, converted once and cached by content hash.

    Raises:
        PeerUnavailable: trimesh (and pycollada for ``.dae``) is not installed.
        InvalidFile: the mesh cannot be read or holds no triangles.
    """
    digest = hashlib.sha256(src.read_bytes()).hexdigest()[:24]
    out = cache_dir() / "meshes" / f"{digest}.stl"
    if out.is_file():
        return out
    try:
        import trimesh
    except ImportError:
        raise PeerUnavailable(
            f"mesh {src}", "trimesh", "pip install 'springskin[robots]'"
        ) from None
    try:
        mesh = trimesh.load(str(src), force="mesh")
    except ImportError:
        raise PeerUnavailable(
            f"mesh {src}", "pycollada", "pip install 'springskin[robots]'"
        ) from None
    except Exception as err:  # trimesh raises many kinds
        raise InvalidFile(src, "(mesh)", f"cannot be read as a mesh: {err}") from None
    if not hasattr(mesh, "faces") or len(mesh.faces) == 0:
        raise InvalidFile(src, "(mesh)", "expected triangles, found none")
    if src.suffix.lower() == ".dae":
        unit = re.search(rb"<unit[^>]*meter=\"([0-9.eE+-]+)\"", src.read_bytes())
        if unit is not None and float(unit.group(1)) != 1.0:
            mesh.apply_scale(float(unit.group(1)))
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(f".{os.getpid()}.tmp")
    mesh.export(str(tmp), file_type="stl")
    tmp.replace(out)
    return out


def _mesh_path(
    uri: str, rf: RobotFile, packages: Mapping[str, str | Path] | None, where: str
) -> Path:
    if uri.startswith("package://"):
        name, _, rest = uri[len("package://") :].partition("/")
        root = rf.packages.get(name)
        if root is None:
            root, tried = find_package(name, rf.path, packages)
            if root is None:
                raise InvalidFile(
                    rf.path,
                    where,
                    f"mesh {uri!r}: package {name!r} not found; looked in "
                    + ", ".join(tried)
                    + f'. Give it as packages = {{ {name} = "path/to/{name}" }} in the '
                    "robot's entry (package_dirs= of SkinController), or set ROS_PACKAGE_PATH",
                )
            rf.packages[name] = root
        p = root / rest
    elif uri.startswith("file://"):
        p = Path(uri[len("file://") :])
    else:
        p = Path(uri)
    if not p.is_absolute():
        p = rf.path.parent / p
    if not p.is_file():
        raise InvalidFile(rf.path, where, f"mesh {uri!r}: no such file {p}")
    if p.suffix.lower() not in NATIVE_MESH:
        out = convert_mesh(p)
        rf.repairs.append(f"mesh {p.name} ({p.suffix}) converted to STL for MuJoCo: {out}")
        return out
    return p.resolve()


def _floats(text: str | None, n: int, default: float = 0.0) -> list[float]:
    vals = [float(v) for v in (text or "").split()]
    return vals if len(vals) == n else [default] * n


def inertia_problem(mass: float, inertia: np.ndarray) -> str | None:
    """Why MuJoCo would refuse a body's mass and 3x3 inertia, None when it would not."""
    if not np.isfinite(mass) or mass <= 0:
        return f"mass {mass:g} kg is not positive"
    if not np.all(np.isfinite(inertia)):
        return "inertia is not finite"
    eig = np.linalg.eigvalsh(0.5 * (inertia + inertia.T))
    if eig[0] <= 0:
        return f"principal moments {np.round(eig, 9).tolist()} kg m^2 are not all positive"
    if eig[0] + eig[1] < eig[2] * (1 - 1e-9):
        return f"principal moments {np.round(eig, 9).tolist()} break I1 + I2 >= I3"
    return None


def repaired_inertia(mass: float, inertia: np.ndarray) -> tuple[float, float]:
    """The mass [kg] and isotropic moment [kg m^2] that replace an invalid inertial."""
    m = mass if np.isfinite(mass) and mass > 0 else MIN_MASS
    tr = float(np.trace(inertia)) if np.all(np.isfinite(inertia)) else 0.0
    return m, max(tr / 3.0, 0.4 * m * MIN_RADIUS**2)


def _urdf_inertial(link: ET.Element, rf: RobotFile, moving: set[str]) -> None:
    inertial = link.find("inertial")
    if inertial is None:
        if link.get("name") in moving and link.find("collision") is None:
            # a jointed link with neither mass nor geometry: MuJoCo refuses a massless body
            m, i = MIN_MASS, 0.4 * MIN_MASS * MIN_RADIUS**2
            ET.SubElement(link, "inertial").extend(
                [
                    ET.fromstring(f'<mass value="{m:.9g}"/>'),
                    ET.fromstring(
                        f'<inertia ixx="{i:.9g}" iyy="{i:.9g}" izz="{i:.9g}" ixy="0" ixz="0" '
                        'iyz="0"/>'
                    ),
                ]
            )
            rf.repairs.append(
                f"link {link.get('name')!r}: no inertial and no collision geometry on a joint; "
                f"inertial repaired for simulation (mass {m:g} kg)"
            )
        return
    mass_el = inertial.find("mass")
    try:
        mass = float(mass_el.get("value", "0")) if mass_el is not None else 0.0
    except ValueError:
        mass = float("nan")
    ine = inertial.find("inertia")
    keys = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
    try:
        v = {k: float(ine.get(k, "0")) if ine is not None else 0.0 for k in keys}
    except ValueError:
        v = dict.fromkeys(keys, float("nan"))
    inertia = np.array(
        [
            [v["ixx"], v["ixy"], v["ixz"]],
            [v["ixy"], v["iyy"], v["iyz"]],
            [v["ixz"], v["iyz"], v["izz"]],
        ]
    )
    problem = inertia_problem(mass, inertia)
    if problem is None:
        return
    m, i = repaired_inertia(mass, inertia)
    if mass_el is None:
        mass_el = ET.SubElement(inertial, "mass")
    mass_el.set("value", f"{m:.9g}")
    if ine is None:
        ine = ET.SubElement(inertial, "inertia")
    for k in keys:
        ine.set(k, f"{i:.9g}" if k in ("ixx", "iyy", "izz") else "0")
    rf.repairs.append(
        f"link {link.get('name')!r}: inertial repaired for simulation ({problem}); "
        f"now mass {m:g} kg, inertia {i:.3g} kg m^2 about each axis"
    )


def _add_planar_base(root: ET.Element, rf: RobotFile) -> None:
    links = [lk.get("name") for lk in root.iter("link")]
    children = {
        j.find("child").get("link") for j in root.iter("joint") if j.find("child") is not None
    }
    roots = [lk for lk in links if lk not in children]
    if len(roots) != 1:
        raise InvalidFile(rf.path, "base", f"expected one root link for a planar base, got {roots}")
    clash = {"base_x", "base_y", "base_yaw"} & {j.get("name") for j in root.iter("joint")}
    if clash:
        raise InvalidFile(
            rf.path, "base", f"'planar' adds joints {sorted(clash)}, which the robot already has"
        )
    inertial = (
        '<inertial><mass value="1"/>'
        '<inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>'
    )
    chain = [("base_x", "prismatic", "1 0 0"), ("base_y", "prismatic", "0 1 0")]
    chain.append(("base_yaw", "continuous", "0 0 1"))
    parent = "springskin_world"
    parts = [f'<link name="{parent}"/>']
    for i, (jn, jt, axis) in enumerate(chain):
        child = roots[0] if i == len(chain) - 1 else f"{jn}_link"
        if child != roots[0]:
            parts.append(f'<link name="{child}">{inertial}</link>')
        parts.append(
            f'<joint name="{jn}" type="{jt}"><parent link="{parent}"/><child link="{child}"/>'
            f'<axis xyz="{axis}"/><limit effort="1000" velocity="{PLANAR_BASE_SPEED[jn]}"'
            + (' lower="-1e3" upper="1e3"' if jt == "prismatic" else "")
            + "/></joint>"
        )
        parent = child
    for text in parts:
        root.insert(0, ET.fromstring(text))
    rf.planar = True
    rf.repairs.append(
        "a planar base added under link "
        f"{roots[0]!r}: joints base_x, base_y, base_yaw ({PLANAR_BASE_SPEED} m/s, rad/s)"
    )


def read_robot_file(
    path: Path,
    packages: Mapping[str, str | Path] | None = None,
    base: str = "fixed",
) -> RobotFile:
    """Read an MJCF or URDF robot file and rewrite it for MuJoCo (see the module).

    Args:
        path: the ``.urdf`` or MJCF (``.xml``, ``.mjcf``) file.
        packages: ROS package name -> folder (relative to the robot file's folder).
        base: ``fixed`` (as the file says) or ``planar`` (an omnidirectional base added).

    Raises:
        InvalidFile: the XML is malformed, a package or mesh is not found (the message says
            where it was looked for), or a planar base cannot be added.
    """
    kind = "urdf" if path.suffix.lower() == ".urdf" else "mjcf"
    rf = RobotFile(path, kind)
    if base not in ("fixed", "planar"):
        raise InvalidFile(path, "base", f"expected 'fixed' or 'planar', got {base!r}")
    if kind == "mjcf":
        if base == "planar":
            rf.planar = True
            rf.velocity.update(PLANAR_BASE_SPEED)
            rf.repairs.append(
                "a planar base added under the bodies of the worldbody: joints base_x, base_y, "
                f"base_yaw ({PLANAR_BASE_SPEED} m/s, rad/s)"
            )
        return rf
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as err:
        raise InvalidFile(path, "(xml)", f"expected well-formed URDF XML: {err}") from None
    moving = {
        j.find("child").get("link")
        for j in root.iter("joint")
        if j.get("type") != "fixed" and j.find("child") is not None
    }
    for link in root.iter("link"):
        for vis in link.findall("visual"):
            link.remove(vis)
        for k, col in enumerate(link.findall("collision")):
            for mesh in col.iter("mesh"):
                uri = mesh.get("filename", "")
                where = f"link {link.get('name')!r} collision[{k}] mesh"
                mesh.set("filename", str(_mesh_path(uri, rf, packages, where)))
        _urdf_inertial(link, rf, moving)
    if base == "planar":
        _add_planar_base(root, rf)
    for joint in root.iter("joint"):
        lim = joint.find("limit")
        if lim is not None and lim.get("velocity") is not None:
            try:
                v = float(lim.get("velocity"))
            except ValueError:
                continue
            if v > 0 and np.isfinite(v):
                rf.velocity[joint.get("name", "")] = v
    rf.text = ET.tostring(root, encoding="unicode")
    return rf


def _mjcf_meshes(spec: mujoco.MjSpec, rf: RobotFile) -> None:
    meshdir = Path(spec.compiler.meshdir or "")
    if not meshdir.is_absolute():
        meshdir = rf.path.parent / meshdir
    for mesh in spec.meshes:
        if not mesh.file or Path(mesh.file).suffix.lower() in NATIVE_MESH:
            continue
        p = Path(mesh.file)
        p = p if p.is_absolute() else meshdir / p
        if not p.is_file():
            raise InvalidFile(rf.path, f"mesh {mesh.name!r}", f"no such file {p}")
        out = convert_mesh(p)
        mesh.file = str(out)
        line = f"mesh {p.name} ({p.suffix}) converted to STL for MuJoCo: {out}"
        if line not in rf.repairs:
            rf.repairs.append(line)


def _mjcf_inertias(spec: mujoco.MjSpec, rf: RobotFile) -> None:
    for body in spec.bodies:
        if not body.explicitinertial:
            continue
        f = np.asarray(body.fullinertia, float)  # ixx iyy izz ixy ixz iyz, NaN when not given
        if np.isfinite(f[0]):
            inertia = np.array([[f[0], f[3], f[4]], [f[3], f[1], f[5]], [f[4], f[5], f[2]]])
        else:
            inertia = np.diag(np.asarray(body.inertia, float))
        problem = inertia_problem(float(body.mass), inertia)
        if problem is None:
            continue
        m, i = repaired_inertia(float(body.mass), inertia)
        body.mass = m
        body.inertia = [i, i, i]
        body.fullinertia = [np.nan] + [0.0] * 5
        line = f"body {body.name!r}: inertial repaired for simulation ({problem})"
        if line not in rf.repairs:
            rf.repairs.append(line)


def _absolute_assets(spec: mujoco.MjSpec, rf: RobotFile) -> None:
    """Give every mesh, texture and height field an absolute path.

    The spec is re-read from a string, which has no folder of its own.
    """
    for items, folder in (
        (spec.meshes, spec.compiler.meshdir),
        (spec.textures, spec.compiler.texturedir),
        (spec.hfields, spec.compiler.meshdir),
    ):
        base = Path(folder or "")
        base = base if base.is_absolute() else rf.path.parent / base
        for item in items:
            if item.file and not Path(item.file).is_absolute():
                item.file = str((base / item.file).resolve())
    spec.compiler.meshdir = ""
    spec.compiler.texturedir = ""


def _planar_mjcf(spec: mujoco.MjSpec, rf: RobotFile) -> mujoco.MjSpec:
    """The MJCF's bodies put on three base joints ``base_x``, ``base_y``, ``base_yaw``.

    The spec is written out as XML (its ``<include>`` files inlined), its worldbody's bodies
    moved under the base and read back; keyframes, which list every joint, are dropped.
    """
    _absolute_assets(spec, rf)
    spec.compile()
    root = ET.fromstring(spec.to_xml())
    names = {j.get("name") for j in root.iter("joint")}
    clash = {"base_x", "base_y", "base_yaw"} & names
    if clash:
        raise InvalidFile(
            rf.path, "base", f"'planar' adds joints {sorted(clash)}, which the robot already has"
        )
    wb = root.find("worldbody")
    bodies = [c for c in wb if c.tag == "body"]
    if not bodies:
        raise InvalidFile(rf.path, "base", "expected bodies in the worldbody for a planar base")
    parent = wb
    for jn, jt, axis in (("base_x", "slide", "1 0 0"), ("base_y", "slide", "0 1 0")) + (
        ("base_yaw", "hinge", "0 0 1"),
    ):
        body = ET.SubElement(parent, "body", name=f"{jn}_link")
        ET.SubElement(body, "inertial", pos="0 0 0", mass="1", diaginertia="0.01 0.01 0.01")
        ET.SubElement(body, "joint", name=jn, type=jt, axis=axis, limited="false")
        parent = body
    for b in bodies:
        wb.remove(b)
        parent.append(b)
    for key in root.findall("keyframe"):
        root.remove(key)
    for size in root.findall("size"):
        size.attrib.pop("nkey", None)
    return mujoco.MjSpec.from_string(ET.tostring(root, encoding="unicode"))
