"""Real PartNet-Mobility objects at real-world size: a scaled copy of ``mobility.urdf`` beside the originals.

PartNet-Mobility normalises every object (heights of 0.4-1.9 units in the shared set), so a real object is
rescaled to its category's typical height in metres (``CATEGORY_HEIGHTS``, or a given height or scale).
``prepare_real_object`` writes ``<objects_dir>/real/<name>-<hash>/``: the scaled ``mobility.urdf`` (origins,
mesh scales, primitive sizes and prismatic limits times the scale; meshes referenced in place by absolute
path, never copied), the original ``semantics.txt`` / ``meta.json``, and ``strug.json``, which says how the
object stands in the world (``Placement``: on the floor, its total mass) and where it came from.
"""
from __future__ import annotations

import hashlib
import json
import os
import shutil
import xml.etree.ElementTree as ET
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from perception.assets.description import AssetError
from perception.assets.kinematics import link_poses, transform_points
from perception.assets.loader import PLACEMENT_NAME, URDF_NAME, load_partnet_mobility
from perception.config_checks import strict_dumps

CATEGORY_HEIGHTS = {"StorageFurniture": 0.9, "Table": 0.75, "Dishwasher": 0.85, "Oven": 0.9,
                    "Refrigerator": 0.85, "Microwave": 0.35}
"""Typical outer height (m) per ``meta.json`` model_cat: kitchen base units and desks (0.75-0.9 m), an
under-counter fridge and dishwasher, a counter-top microwave."""
DEFAULT_HEIGHT = 0.9
"""Height (m) of a category not in ``CATEGORY_HEIGHTS``."""
FORMAT = 1
"""Version of the prepared folder's layout (part of its name's hash)."""


@dataclass(frozen=True)
class RealSizeConfig:
    """How a real object is sized and weighed in the world (the ``object`` group's real-object settings)."""

    height: float | None = None
    """Outer height (m) of the object at rest; None: its category's ``CATEGORY_HEIGHTS`` entry."""
    scale: float | None = None
    """Metres per PartNet-Mobility unit; overrides ``height`` when set."""
    mass: float = 6.5
    """Total mass (kg), split over the links in proportion to their collision volumes: the generated
    cabinets' median (``ManipulationConfig.base_mass``), so a pull that drags a generated cabinet drags a
    real one, and the judge's -10 (base moved > 0.1 m) means the same on both."""
    on_floor: bool = True
    """Stand on the floor (full-size furniture) rather than on the generated cabinets' table."""

    def __post_init__(self) -> None:
        for key in ("height", "scale"):
            value = getattr(self, key)
            if value is not None and not value > 0:
                raise ValueError(f"RealSizeConfig.{key}={value}: must be > 0 (metres) or None")
        if not self.mass > 0:
            raise ValueError(f"RealSizeConfig.mass={self.mass}: must be > 0 (kg)")


def _mesh_vertices(path: Path) -> np.ndarray:
    rows = [line.split()[1:4] for line in path.read_text(errors="replace").splitlines() if line.startswith("v ")]
    return np.array(rows, dtype=np.float64).reshape(-1, 3)


def rest_bounds(desc) -> np.ndarray:
    """(2, 3) z-up AABB (object units) of every visual of ``desc`` with its joints at their lower limits."""
    poses = link_poses(desc, [j.lower for j in desc.movable_joints])
    points = []
    for link in desc.links:
        for visual in link.visuals:
            g = visual.geometry
            if g.kind == "mesh":
                local = _mesh_vertices(g.mesh) * np.asarray(g.scale)
            else:  # primitives: their bounding box corners
                half = np.array(g.size) / 2 if g.kind == "box" else np.full(3, max(g.size[:2]))
                local = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
            points.append(transform_points(poses[link.name] @ visual.origin, local))
    if not points:
        raise AssetError(f"{desc.folder}: no visual geometry to size the object by")
    allp = np.concatenate(points)
    return np.stack([allp.min(0), allp.max(0)])


def object_scale(desc, config: RealSizeConfig) -> float:
    """Metres per unit of ``desc``: ``config.scale``, else the wanted height over the rest height."""
    if config.scale is not None:
        return float(config.scale)
    height = config.height if config.height is not None else CATEGORY_HEIGHTS.get(desc.category, DEFAULT_HEIGHT)
    lo, hi = rest_bounds(desc)
    return float(height / (hi[2] - lo[2]))


def _scaled(text: str | None, scale: float) -> str:
    return " ".join(f"{float(v) * scale:.10g}" for v in (text or "0 0 0").split())


def _scale_urdf(root: ET.Element, source: Path, scale: float) -> None:
    root.set("name", source.name)  # results name the object by its PartNet-Mobility id
    for origin in root.iter("origin"):
        origin.set("xyz", _scaled(origin.get("xyz"), scale))
    for mesh in root.iter("mesh"):
        mesh.set("filename", str((source / mesh.get("filename", "").removeprefix("package://")).resolve()))
        mesh.set("scale", _scaled(mesh.get("scale", "1 1 1"), scale))
    for box in root.iter("box"):
        box.set("size", _scaled(box.get("size"), scale))
    for shape in list(root.iter("cylinder")) + list(root.iter("sphere")):
        for key in ("radius", "length"):
            if shape.get(key) is not None:
                shape.set(key, _scaled(shape.get(key), scale))
    for joint in root.iter("joint"):
        limit = joint.find("limit")
        if joint.get("type") == "prismatic" and limit is not None:
            for key in ("lower", "upper"):
                if limit.get(key) is not None:
                    limit.set(key, _scaled(limit.get(key), scale))


def prepared_name(source: Path, config: RealSizeConfig) -> str:
    """``<folder name>-<hash of the source path, the config and FORMAT>``."""
    key = json.dumps([str(source), asdict(config), FORMAT], sort_keys=True)
    return f"{source.name}-{hashlib.sha256(key.encode()).hexdigest()[:10]}"


def prepare_real_object(folder: str | Path, objects_dir: str | Path, config: RealSizeConfig = RealSizeConfig()) -> Path:
    """The real-size copy of PartNet-Mobility ``folder`` under ``objects_dir/real`` (made once; atomic, and
    a parallel job's identical copy that lands first is kept). ``AssetError`` for a malformed source."""
    source = Path(folder).resolve()
    final = Path(objects_dir) / "real" / prepared_name(source, config)
    if (final / PLACEMENT_NAME).is_file():
        return final
    desc = load_partnet_mobility(source)
    scale = object_scale(desc, config)
    root = ET.parse(source / URDF_NAME).getroot()
    _scale_urdf(root, source, scale)
    tmp = final.parent / f".{final.name}.tmp-{os.getpid()}"
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    try:
        ET.ElementTree(root).write(tmp / URDF_NAME, encoding="unicode", xml_declaration=True)
        for name in ("semantics.txt", "meta.json"):
            if (source / name).is_file():
                shutil.copyfile(source / name, tmp / name)
        lo, hi = rest_bounds(desc) * scale
        placement = {"source": str(source), "scale": scale, "height": float(hi[2] - lo[2]), "mass": config.mass,
                     "on_floor": config.on_floor, "config": asdict(config)}
        (tmp / PLACEMENT_NAME).write_text(strict_dumps(placement, indent=1))
        os.replace(tmp, final)
    except OSError:
        shutil.rmtree(tmp, ignore_errors=True)
        if not (final / PLACEMENT_NAME).is_file():
            raise
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return final
