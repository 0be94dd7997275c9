"""Procedural storage furniture written as PartNet-Mobility folders.

``generate_object`` samples a ``CabinetLayout`` (``perception.assets.layout``) and writes
``mobility.urdf``, ``textured_objs/*.obj|.mtl`` (one convex box-like part per file, so SAPIEN's per-file
convex hulls are exact), ``semantics.txt``, ``meta.json`` and ``mobility_v2.json``, in the same frames and
naming as the real dataset: meshes in the object frame (x right, y up, z front), visuals offset by minus
the joint origin, an empty ``base`` link and the fixed ``rpy="pi/2 0 -pi/2"`` joint into the z-up world.
"""
from __future__ import annotations

import os
import shutil
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np
import trimesh

from perception.assets.layout import CabinetLayout, Compartment, GeneratorConfig, config_dict, layout_dict, sample_layout
from perception.assets.obj_writer import TriMesh, mtl_bytes, obj_text, textured_mtl_bytes, textured_obj_text
from perception.assets.primitives import arrays, box, cylinder
from perception.assets.textures import write_texture
from perception.config_checks import strict_dumps

BASE_RPY = "1.570796326794897 0 -1.570796326794897"
GAP = 0.003  # between a moving front and its opening, metres
CLEARANCE = 0.005  # between a drawer box and its compartment, metres
HINGE_AXES = {"left": (0, -1, 0), "right": (0, 1, 0), "top": (-1, 0, 0), "bottom": (1, 0, 0)}




def _cylinder(radius: float, p0: np.ndarray, p1: np.ndarray) -> trimesh.Trimesh:
    return cylinder(radius, p0, p1)


def handle_mesh(comp: Compartment, front: tuple[float, float, float, float], z: float) -> TriMesh | None:
    """Handle on a front ``(x0, x1, y0, y1)`` whose outer face is at ``z``; None for ``none``."""
    x0, x1, y0, y1 = front
    fw, fh = x1 - x0, y1 - y0
    vertical = comp.kind == "door" and comp.hinge in ("left", "right")
    half = 0.5 * min(0.12, 0.5 * (fh if vertical else fw))
    margin = half + 0.01
    cx = float(np.clip(x0 + comp.handle_uv[0] * fw, x0 + (0.02 if vertical else margin), x1 - (0.02 if vertical else margin)))
    cy = float(np.clip(y0 + comp.handle_uv[1] * fh, y0 + (margin if vertical else 0.02), y1 - (margin if vertical else 0.02)))
    along = np.array([0.0, half, 0.0]) if vertical else np.array([half, 0.0, 0.0])
    c = np.array([cx, cy, z])
    if comp.handle == "bar":
        out = np.array([0.0, 0.0, 0.035])
        parts = [_cylinder(0.006, c - along + out, c + along + out)]
        parts += [_cylinder(0.005, c + s * 0.8 * along, c + s * 0.8 * along + out) for s in (-1, 1)]
        return arrays(trimesh.util.concatenate(parts))
    if comp.handle == "knob":
        knob = trimesh.creation.icosphere(subdivisions=2, radius=0.015)
        knob.apply_translation(c + [0, 0, 0.03])
        return arrays(trimesh.util.concatenate([knob, _cylinder(0.006, c, c + [0, 0, 0.03])]))
    if comp.handle == "recessed":
        # A dark pull slot; carved recesses would need non-convex parts, so it stands 2 mm proud instead.
        ext = along * 0.8 + np.array([0.012, 0.0, 0.0] if vertical else [0.0, 0.012, 0.0])
        return box(c - ext, c + ext + [0, 0, 0.002])
    return None


class _FolderWriter:
    """Collects parts per link and writes the mesh files (and, for textured colours, their PNG images)."""

    def __init__(self, folder: Path, colors: dict[str, tuple[float, float, float]],
                 textures: tuple[tuple[str, str, int], ...] = ()):
        self.folder, self.colors, self.count = folder, colors, 0
        (folder / "textured_objs").mkdir(parents=True)
        self.textures = {}
        for key, pattern, seed in textures:
            self.textures[key] = f"texture_{key}.png"
            write_texture(folder / "textured_objs" / self.textures[key], pattern, colors[key], seed)

    def mesh(self, mesh: TriMesh, color: str) -> tuple[str, int]:
        part_id, self.count = self.count, self.count + 1
        name = f"original-{part_id}"
        material = f"material_{color}"
        objs = self.folder / "textured_objs"
        if color in self.textures:
            (objs / f"{name}.obj").write_text(textured_obj_text(mesh, f"{name}.mtl", material))
            (objs / f"{name}.mtl").write_bytes(textured_mtl_bytes(material, self.textures[color]))
        else:
            rgba = tuple(int(255 * v) for v in self.colors[color]) + (255,)
            (objs / f"{name}.obj").write_text(obj_text(mesh, f"{name}.mtl", material))
            (objs / f"{name}.mtl").write_bytes(mtl_bytes(material, rgba))
        return f"textured_objs/{name}.obj", part_id


def carcass_parts(lay: CabinetLayout, row_col_edges) -> list[tuple[str, TriMesh]]:
    """The fixed body's panels: sides, bottom, top, back, a shelf between rows, and per row the dividers
    between the column edges ``row_col_edges[r]`` (x0, x1, x0', x1', ...; metres, object frame)."""
    w, h, d, t = lay.width / 2, lay.height / 2, lay.depth / 2, lay.wall
    parts = [
        ("vertical_side_panel", box((-w, -h, -d), (-w + t, h, d))),
        ("vertical_side_panel", box((w - t, -h, -d), (w, h, d))),
        ("bottom_panel", box((-w + t, -h, -d), (w - t, -h + t, d))),
        ("top_panel", box((-w + t, h - t, -d), (w - t, h, d))),
        ("back_panel", box((-w + t, -h + t, -d), (w - t, h - t, -d + t))),
    ]
    ys = lay.row_edges
    for r in range(len(ys) // 2 - 1):
        parts.append(("shelf", box((-w + t, ys[2 * r + 1], -d + t), (w - t, ys[2 * r + 2], d))))
    for r, xs in enumerate(row_col_edges):
        for c in range(len(xs) // 2 - 1):
            parts.append(("vertical_divider_panel", box((xs[2 * c + 1], ys[2 * r], -d + t), (xs[2 * c + 2], ys[2 * r + 1], d))))
    return parts


def _body_parts(lay: CabinetLayout) -> list[tuple[str, TriMesh]]:
    """A plain cabinet's body: the carcass with the same column edges in every row."""
    return carcass_parts(lay, [lay.col_edges] * (len(lay.row_edges) // 2))


def drawer_box(x0: float, x1: float, y0: float, y1: float, c: float, bt: float, zb: float,
               z_front: float) -> list[tuple[str, TriMesh, str]]:
    """A drawer's sides, bottom and back inside the opening ``(x0, x1, y0, y1)`` with clearance ``c``, boards
    ``bt`` thick, from depth ``zb`` to the front's back ``z_front`` (metres); its sides reach 3/4 up."""
    top = y0 + c + 0.75 * (y1 - y0 - 2 * c)
    return [
        ("drawer_side", box((x0 + c, y0 + c, zb), (x0 + c + bt, top, z_front)), "front"),
        ("drawer_side", box((x1 - c - bt, y0 + c, zb), (x1 - c, top, z_front)), "front"),
        ("drawer_bottom", box((x0 + c + bt, y0 + c, zb), (x1 - c - bt, y0 + c + bt, z_front)), "front"),
        ("drawer_back", box((x0 + c + bt, y0 + c + bt, zb), (x1 - c - bt, top, zb + bt)), "front"),
    ]


def hinge_origin(front: tuple[float, float, float, float], hinge: str, z: float) -> np.ndarray:
    """A point on the hinge axis of a door with front ``(x0, x1, y0, y1)`` hinged at side ``hinge``, depth ``z``."""
    fx0, fx1, fy0, fy1 = front
    return np.array({"left": (fx0, (fy0 + fy1) / 2, z), "right": (fx1, (fy0 + fy1) / 2, z),
                     "top": ((fx0 + fx1) / 2, fy1, z), "bottom": ((fx0 + fx1) / 2, fy0, z)}[hinge])


def _moving_parts(lay: CabinetLayout, comp: Compartment) -> tuple[list[tuple[str, TriMesh, str]], np.ndarray, tuple]:
    """(parts as (name, mesh, colour)), joint origin (3,), axis (3,) for one drawer or door."""
    x0, x1, y0, y1 = comp.box
    d, t = lay.depth / 2, lay.wall
    front = (x0 + GAP, x1 - GAP, y0 + GAP, y1 - GAP)
    slab = box((front[0], front[2], d - t), (front[1], front[3], d))
    parts: list[tuple[str, TriMesh, str]] = []
    if comp.kind == "drawer":
        parts.append(("drawer_front", slab, "front"))
        parts += drawer_box(x0, x1, y0, y1, CLEARANCE, min(t, 0.012), -d + t + CLEARANCE, d - t)
        origin, axis = np.array([(x0 + x1) / 2, (y0 + y1) / 2, d]), (0, 0, 1)
    else:
        parts.append(("cabinet_door_surface", slab, "front"))
        origin = hinge_origin(front, comp.hinge, d)
        axis = HINGE_AXES[comp.hinge]
    handle = handle_mesh(comp, front, d)
    if handle is not None:
        parts.append(("handle", handle, "handle"))
    return parts, origin, axis


def _fmt(v) -> str:
    return " ".join(f"{float(x):.10g}" for x in v)


def _add_visual(link: ET.Element, name: str, filename: str, offset: np.ndarray) -> None:
    for tag in ("visual", "collision"):
        e = ET.SubElement(link, tag, {"name": name} if tag == "visual" else {})
        ET.SubElement(e, "origin", xyz=_fmt(offset))
        ET.SubElement(ET.SubElement(e, "geometry"), "mesh", filename=filename)


def _parts_functions(lay: CabinetLayout):
    """(body parts -> [(name, mesh, colour)], moving parts of a compartment) of a plain or furnished layout."""
    if lay.style is None:
        return (lambda lay: [(name, mesh, "body") for name, mesh in _body_parts(lay)]), _moving_parts
    from perception.assets import furniture_parts  # it imports this module

    index = {id(c): i for i, c in enumerate(lay.compartments)}
    return furniture_parts.body_parts, lambda lay, comp: furniture_parts.moving_parts(lay, comp, index[id(comp)])


def write_layout(lay: CabinetLayout, folder: Path, name: str, meta: dict | None = None) -> None:
    """Write ``lay`` as a PartNet-Mobility folder at ``folder`` (which must not exist)."""
    writer = _FolderWriter(folder, lay.colors, lay.style.textures if lay.style else ())
    body_parts, moving_parts = _parts_functions(lay)
    robot = ET.Element("robot", name=name)
    ET.SubElement(robot, "link", name="base")
    moving = [c for c in lay.compartments if c.kind != "open"]
    body = f"link_{len(moving)}"
    semantics, mobility = [], []
    for i, comp in enumerate(moving):
        link = ET.SubElement(robot, "link", name=f"link_{i}")
        parts, origin, axis = moving_parts(lay, comp)
        ids = []
        for pname, mesh, color in parts:
            filename, pid = writer.mesh(mesh, color)
            _add_visual(link, f"{pname}-{pid}", filename, -origin)
            ids.append({"id": pid, "name": pname, "children": []})
        jtype = "prismatic" if comp.kind == "drawer" else "revolute"
        joint = ET.SubElement(robot, "joint", name=f"joint_{i}", type=jtype)
        ET.SubElement(joint, "origin", xyz=_fmt(origin))
        ET.SubElement(joint, "axis", xyz=_fmt(axis))
        ET.SubElement(joint, "child", link=f"link_{i}")
        ET.SubElement(joint, "parent", link=body)
        ET.SubElement(joint, "limit", lower="0", upper=f"{comp.limit:.10g}")
        label = ("slider", "drawer") if comp.kind == "drawer" else ("hinge", "rotation_door")
        semantics.append(f"link_{i} {label[0]} {label[1]}")
        b = comp.limit if comp.kind == "drawer" else float(np.rad2deg(comp.limit))
        mobility.append({"id": i, "parent": len(moving), "joint": label[0], "name": label[1], "parts": ids,
                         "jointData": {"axis": {"origin": origin.tolist(), "direction": list(axis)},
                                       "limit": {"a": 0, "b": b, "noLimit": False}}})
    link = ET.SubElement(robot, "link", name=body)
    ids = []
    for pname, mesh, color in body_parts(lay):
        filename, pid = writer.mesh(mesh, color)
        _add_visual(link, f"{pname}-{pid}", filename, np.zeros(3))
        ids.append({"id": pid, "name": pname, "children": []})
    joint = ET.SubElement(robot, "joint", name=f"joint_{len(moving)}", type="fixed")
    ET.SubElement(joint, "origin", rpy=BASE_RPY, xyz="0 0 0")
    ET.SubElement(joint, "child", link=body)
    ET.SubElement(joint, "parent", link="base")
    semantics.append(f"{body} heavy furniture_body")
    mobility.append({"id": len(moving), "parent": -1, "joint": "heavy", "name": "furniture_body", "parts": ids,
                     "jointData": {}})
    ET.indent(robot, "\t")
    ET.ElementTree(robot).write(folder / "mobility.urdf", encoding="unicode", xml_declaration=True)
    (folder / "semantics.txt").write_text("\n".join(semantics) + "\n")
    (folder / "mobility_v2.json").write_text(strict_dumps(mobility))
    meta = {"model_cat": "StorageFurniture", "anno_id": name, "layout": layout_dict(lay), **(meta or {})}
    (folder / "meta.json").write_text(strict_dumps(meta, indent=1))


def generate_object(config: GeneratorConfig, seed: int, out_dir: str | Path, name: str | None = None) -> Path:
    """Generate the object of ``seed`` under ``out_dir/name`` (default ``<family>_<seed>``) and return it.

    Deterministic: the same config and seed give byte-identical files. Atomic and resumable: the folder
    is written under a temporary name and renamed; an existing folder is returned as it is.
    """
    name = name or f"{config.family}_{seed}"
    final = Path(out_dir) / name
    if final.is_dir():
        return final
    rng = np.random.default_rng(np.random.SeedSequence(seed))
    layout = sample_layout(config, rng)
    tmp = Path(out_dir) / f".{name}.tmp-{os.getpid()}"
    shutil.rmtree(tmp, ignore_errors=True)
    try:
        write_layout(layout, tmp, name, {"generator": {"config": config_dict(config), "seed": seed}})
        os.replace(tmp, final)
    except OSError:
        shutil.rmtree(tmp, ignore_errors=True)
        if not final.is_dir():
            raise
        # Another process (a parallel sweep job) renamed its identical copy into place first: use that one.
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return final
