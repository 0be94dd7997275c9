"""Read a PartNet-Mobility folder (``mobility.urdf`` + ``semantics.txt`` + ``meta.json``) into an
``ObjectDescription``.

A hand-written ElementTree walker rather than yourdfpy or SAPIEN's loader: those either accept the bad
inputs silently (SAPIEN skips meshes it cannot cook) or fail with messages that do not say which file,
element and value is wrong. Real-format quirks that are accepted (see shared SOURCES.md): ``lower="-0.0"``,
flipped door axes (``0 -1 0`` with positive limits), ``<limit>`` without effort/velocity, an empty ``base``
link, no ``<inertial>``, repeated ``<visual name>`` within a link, extra keys in ``mobility_v2.json``.
"""
from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from perception.assets.description import (
    CONTINUOUS_RANGE,
    JOINT_TYPES,
    Placement,
    AssetError,
    Geometry,
    Joint,
    Link,
    ObjectDescription,
    Visual,
)
from perception.assets.kinematics import make_transform, rpy_matrix
from perception.assets.mesh_check import mesh_problem

URDF_NAME = "mobility.urdf"
PLACEMENT_NAME = "strug.json"
"""The project's own file in a real-size copy of a real object (``real_size``): its ``Placement``."""


def _numbers(text: str | None, count: int, where: str, attr: str, default: str | None = None) -> list[float]:
    raw = default if text is None else text
    if raw is None:
        raise AssetError(f"{where}: missing attribute {attr}")
    parts = raw.split()
    try:
        values = [float(p) + 0.0 for p in parts]  # + 0.0 turns the real files' "-0.0" into 0.0
    except ValueError:
        raise AssetError(f"{where} {attr}={raw!r} is not a number") from None
    if len(values) != count or not all(math.isfinite(v) for v in values):
        raise AssetError(f"{where} {attr}={raw!r}: expected {count} finite number(s)")
    return values


def _origin(elem: ET.Element | None, where: str) -> np.ndarray:
    if elem is None:
        return np.eye(4)
    xyz = _numbers(elem.get("xyz"), 3, f"{where} <origin>", "xyz", "0 0 0")
    rpy = _numbers(elem.get("rpy"), 3, f"{where} <origin>", "rpy", "0 0 0")
    return make_transform(xyz, rpy_matrix(rpy))


def _geometry(elem: ET.Element | None, folder: Path, where: str) -> Geometry:
    if elem is None or len(elem) == 0:
        raise AssetError(f"{where}: missing <geometry>")
    shape = elem[0]
    if shape.tag == "mesh":
        filename = shape.get("filename")
        if not filename:
            raise AssetError(f"{where} <mesh>: missing attribute filename")
        path = (folder / filename.removeprefix("package://")).resolve()
        if not path.is_file():
            raise AssetError(f"{where} <mesh filename={filename!r}>: mesh file not found ({path})")
        problem = mesh_problem(path)
        if problem:
            raise AssetError(f"{where} <mesh filename={filename!r}>: {problem} ({path})")
        scale = _numbers(shape.get("scale"), 3, f"{where} <mesh>", "scale", "1 1 1")
        return Geometry("mesh", mesh=path, scale=tuple(scale))
    if shape.tag == "box":
        return Geometry("box", size=tuple(_numbers(shape.get("size"), 3, f"{where} <box>", "size")))
    if shape.tag == "cylinder":
        r = _numbers(shape.get("radius"), 1, f"{where} <cylinder>", "radius")[0]
        length = _numbers(shape.get("length"), 1, f"{where} <cylinder>", "length")[0]
        return Geometry("cylinder", size=(r, length, 0.0))
    if shape.tag == "sphere":
        return Geometry("sphere", size=(_numbers(shape.get("radius"), 1, f"{where} <sphere>", "radius")[0], 0.0, 0.0))
    raise AssetError(f"{where}: unsupported geometry <{shape.tag}> (expected mesh, box, cylinder or sphere)")


def _shapes(link: ET.Element, tag: str, folder: Path, where: str) -> tuple[Visual, ...]:
    out = []
    for i, elem in enumerate(link.findall(tag)):
        name = elem.get("name") or f"{tag}_{i}"
        here = f"{where} <{tag} name={name!r}>"
        out.append(Visual(name, _geometry(elem.find("geometry"), folder, here), _origin(elem.find("origin"), here)))
    return tuple(out)


def _joint(elem: ET.Element, links: set[str], urdf: Path) -> Joint:
    name = elem.get("name")
    if not name:
        raise AssetError(f"{urdf}: <joint> without a name")
    where = f"{urdf}: joint {name!r}"
    jtype = elem.get("type")
    if jtype not in JOINT_TYPES:
        raise AssetError(f"{where} type={jtype!r} is not a known joint type (expected one of {', '.join(JOINT_TYPES)})")
    ends = {}
    for tag in ("parent", "child"):
        e = elem.find(tag)
        link = None if e is None else e.get("link")
        if link is None:
            raise AssetError(f"{where}: missing <{tag} link=...>")
        if link not in links:
            raise AssetError(f"{where} <{tag} link={link!r}>: no link with that name")
        ends[tag] = link
    axis = np.array(_numbers(elem.find("axis").get("xyz") if elem.find("axis") is not None else None,
                             3, f"{where} <axis>", "xyz", "1 0 0"))
    norm = np.linalg.norm(axis)
    if jtype != "fixed" and norm < 1e-9:
        raise AssetError(f"{where} <axis xyz={elem.find('axis').get('xyz')!r}>: the axis has zero length")
    axis = axis / norm if norm > 0 else np.array([1.0, 0.0, 0.0])
    lower = upper = 0.0
    if jtype == "continuous":
        lower, upper = CONTINUOUS_RANGE
    elif jtype in ("revolute", "prismatic"):
        limit = elem.find("limit")
        if limit is None:
            raise AssetError(f"{where}: a {jtype} joint needs <limit lower=... upper=...>")
        # Real files give only lower/upper (no effort/velocity): nothing else is read.
        lower = _numbers(limit.get("lower"), 1, f"{where} <limit>", "lower", "0")[0]
        upper = _numbers(limit.get("upper"), 1, f"{where} <limit>", "upper", "0")[0]
        if lower > upper:
            raise AssetError(f"{where} <limit lower='{lower}' upper='{upper}'>: lower is above upper")
    return Joint(name, jtype, ends["parent"], ends["child"], _origin(elem.find("origin"), where), axis, lower, upper)


def _topological(joints: list[Joint], link_names: list[str], urdf: Path) -> tuple[str, list[Joint]]:
    children = [j.child for j in joints]
    for child in set(children):
        if children.count(child) > 1:
            raise AssetError(f"{urdf}: link {child!r} is the child of {children.count(child)} joints")
    roots = [n for n in link_names if n not in children]
    if len(roots) != 1:
        raise AssetError(f"{urdf}: expected one root link, found {roots or 'none (a cycle)'}")
    ordered, frontier = [], [roots[0]]
    while frontier:
        parent = frontier.pop(0)
        for j in joints:
            if j.parent == parent:
                ordered.append(j)
                frontier.append(j.child)
    if len(ordered) != len(joints):
        stray = sorted({j.name for j in joints} - {j.name for j in ordered})
        raise AssetError(f"{urdf}: joints {stray} are not connected to root link {roots[0]!r}")
    return roots[0], ordered


def _semantics(folder: Path, link_names: set[str]) -> dict[str, tuple[str, str]]:
    path = folder / "semantics.txt"
    if not path.is_file():
        return {}
    out = {}
    for lineno, line in enumerate(path.read_text().splitlines(), 1):
        parts = line.split()
        if not parts:
            continue
        if len(parts) != 3:
            raise AssetError(f"{path}:{lineno}: expected 'link joint_label semantic', got {line!r}")
        if parts[0] not in link_names:
            raise AssetError(f"{path}:{lineno}: link {parts[0]!r} is not in {URDF_NAME}")
        out[parts[0]] = (parts[1], parts[2])
    return out


def _category(folder: Path) -> str | None:
    path = folder / "meta.json"
    if not path.is_file():
        return None
    try:
        return json.loads(path.read_text()).get("model_cat")
    except json.JSONDecodeError as e:
        raise AssetError(f"{path}: not valid JSON ({e})") from None


def _placement(folder: Path) -> Placement:
    path = folder / PLACEMENT_NAME
    if not path.is_file():
        return Placement()
    try:
        raw = json.loads(path.read_text())
        return Placement(bool(raw["on_floor"]), None if raw.get("mass") is None else float(raw["mass"]),
                         float(raw["scale"]), Path(raw["source"]))
    except (json.JSONDecodeError, KeyError, TypeError, ValueError) as e:
        raise AssetError(f"{path}: not a placement file ({type(e).__name__}: {e})") from None


def load_partnet_mobility(folder: str | Path) -> ObjectDescription:
    """Load ``folder/mobility.urdf`` (+ ``semantics.txt``, ``meta.json`` when present).

    Raises ``AssetError`` naming the file, element and value for malformed input (non-numeric values,
    missing, empty or unparseable meshes, unknown joint types, joints whose links do not exist, lower > upper,
    cycles).
    """
    folder = Path(folder).resolve()
    urdf = folder / URDF_NAME
    if not urdf.is_file():
        raise AssetError(f"{folder}: no {URDF_NAME} in this folder")
    try:
        robot = ET.parse(urdf).getroot()
    except ET.ParseError as e:
        raise AssetError(f"{urdf}: not well-formed XML ({e})") from None
    link_elems = robot.findall("link")
    names = [e.get("name") for e in link_elems]
    for i, n in enumerate(names):
        if not n:
            raise AssetError(f"{urdf}: <link> number {i} has no name")
        if names.count(n) > 1:
            raise AssetError(f"{urdf}: link name {n!r} appears {names.count(n)} times")
    joints = [_joint(e, set(names), urdf) for e in robot.findall("joint")]
    root, joints = _topological(joints, names, urdf)
    semantics = _semantics(folder, set(names))
    links = []
    for elem in link_elems:
        name = elem.get("name")
        where = f"{urdf}: link {name!r}"
        label, semantic = semantics.get(name, (None, None))
        links.append(Link(name, _shapes(elem, "visual", folder, where), _shapes(elem, "collision", folder, where),
                          semantic, label))
    order = {root: 0} | {j.child: i + 1 for i, j in enumerate(joints)}
    links.sort(key=lambda link: order[link.name])
    return ObjectDescription(folder, robot.get("name") or folder.name, _category(folder), root, tuple(links), tuple(joints),
                             _placement(folder))
