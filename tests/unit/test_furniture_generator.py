"""Furniture randomisation of the generator (issue 21): each option adds its parts, stays deterministic,
and drawers/doors move to their limits without entering the fixed body's parts."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from perception.assets import load_partnet_mobility
from perception.assets.furniture_parts import body_parts, moving_parts
from perception.assets.generator import generate_object
from perception.assets.layout import GeneratorConfig, sample_layout

REPO = Path(__file__).resolve().parents[2]


def _files(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def _part_names(folder: Path) -> dict[str, list[str]]:
    """Link semantic name -> part names (mobility_v2.json)."""
    out: dict[str, list[str]] = {}
    for link in json.loads((folder / "mobility_v2.json").read_text()):
        out.setdefault(link["name"], []).extend(p["name"] for p in link["parts"])
    return out


FEATURES = {
    "plinth": (dict(base_probabilities=(1.0, 0.0)), "furniture_body", "plinth", 1),
    "legs": (dict(base_probabilities=(0.0, 1.0)), "furniture_body", "leg", 4),
    "top": (dict(top_probability=1.0), "furniture_body", "countertop", 1),
    "frame": (dict(frame_probability=1.0), "furniture_body", "frame_stile", 2),
    "panels": (dict(panel_probability=1.0, family="drawers"), "drawer", "panel", 1),
    "long_bar": (dict(handles=("long_bar",), family="drawers"), "drawer", "handle", 3),
    "edge_pull": (dict(handles=("edge_pull",), family="drawers"), "drawer", "handle", 3),
    "cup": (dict(handles=("cup",), family="drawers"), "drawer", "handle", 1),
    "tbar": (dict(handles=("tbar",), family="drawers", panel_probability=1.0), "drawer", "handle", 2),
    "table": (dict(family="table"), "furniture_body", "leg", 4),
    "dresser": (dict(family="dresser"), "drawer", "drawer_front", 1),
}


@pytest.mark.parametrize("feature", sorted(FEATURES))
def test_each_feature_adds_its_parts_and_is_deterministic(tmp_path, feature):
    options, link, part, least = FEATURES[feature]
    config = GeneratorConfig(**options)
    for seed in range(3):
        a = generate_object(config, seed, tmp_path / "a")
        names = _part_names(a)
        assert names[link].count(part) >= least, (feature, seed, names[link])
        assert _files(a) == _files(generate_object(config, seed, tmp_path / "b"))
        load_partnet_mobility(a)  # a valid PartNet-Mobility folder


def test_table_is_a_top_on_legs_with_side_by_side_drawers(tmp_path):
    for seed in range(4):
        folder = generate_object(GeneratorConfig(family="table"), seed, tmp_path)
        desc = load_partnet_mobility(folder)
        assert desc.movable_joints and all(j.type == "prismatic" for j in desc.movable_joints)
        lay = json.loads((folder / "meta.json").read_text())["layout"]
        assert len({c["row"] for c in lay["compartments"]}) == 1 and 1 <= len(lay["compartments"]) <= 4
        assert "countertop" in _part_names(folder)["furniture_body"]


def test_dresser_has_a_drawer_row_on_top():
    for seed in range(6):
        lay = sample_layout(GeneratorConfig(family="dresser"), np.random.default_rng(seed))
        top = max(c.row for c in lay.compartments)
        assert top >= 1 and all(c.kind == "drawer" for c in lay.compartments if c.row == top)


def test_textures_are_png_files_referenced_with_uvs(tmp_path):
    folder = generate_object(GeneratorConfig(texture_probability=1.0, family="drawers"), 2, tmp_path)
    pngs = list((folder / "textured_objs").glob("*.png"))
    assert pngs and all(p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in pngs)
    mtls = [p.read_text() for p in (folder / "textured_objs").glob("*.mtl")]
    assert any("map_Kd texture_" in m for m in mtls)
    objs = [p.read_text() for p in (folder / "textured_objs").glob("*.obj")]
    assert any("\nvt " in o for o in objs)


def test_furniture_group_turns_everything_on():
    import yaml

    raw = yaml.safe_load((REPO / "conf" / "object" / "furniture.yaml").read_text())["generator"]
    config = GeneratorConfig(**{k: tuple(v) if isinstance(v, list) else v for k, v in raw.items()})
    assert config.furnished and {"table", "dresser"} <= set(config.families)
    assert config.texture_probability > 0 and config.frame_probability > 0 and sum(config.base_probabilities) > 0


# --- free motion: separating-axis test of oriented boxes ------------------------------------------------

def _axes_of(vertices: np.ndarray) -> np.ndarray:
    """The 3 edge directions of a (transformed) box mesh's 8 corners (trimesh's cube vertex order)."""
    v = vertices
    return np.stack([v[4] - v[0], v[2] - v[0], v[1] - v[0]])


def _overlap(a: np.ndarray, b: np.ndarray, tol: float = 1e-6) -> bool:
    """Whether two boxes given by their 8 corners overlap by more than ``tol`` (metres)."""
    ea, eb = _axes_of(a), _axes_of(b)
    axes = list(ea) + list(eb) + [np.cross(x, y) for x in ea for y in eb]
    for axis in axes:
        n = np.linalg.norm(axis)
        if n < 1e-9:
            continue
        pa, pb = a @ (axis / n), b @ (axis / n)
        if pa.max() < pb.min() + tol or pb.max() < pa.min() + tol:
            return False
    return True


def _rotate(points: np.ndarray, origin: np.ndarray, axis, angle: float) -> np.ndarray:
    k = np.asarray(axis, float)
    k /= np.linalg.norm(k)
    p = points - origin
    rotated = p * np.cos(angle) + np.cross(k, p) * np.sin(angle) + np.outer(p @ k, k) * (1 - np.cos(angle))
    return rotated + origin


FRAMED = {
    "inset": dict(frame_probability=1.0, overlay_probability=0.0, top_probability=1.0, panel_probability=1.0),
    "overlay": dict(frame_probability=1.0, overlay_probability=1.0, top_probability=1.0,
                    base_probabilities=(0.5, 0.5)),
    "table": dict(family="table", frame_probability=0.5),
    "dresser": dict(family="dresser", frame_probability=0.5, overlay_probability=0.5),
}


@pytest.mark.parametrize("kind", sorted(FRAMED))
def test_fronts_move_to_their_limits_without_entering_the_body(kind):
    config = GeneratorConfig(handles=("bar", "long_bar", "edge_pull", "tbar"), hinges=("left", "right"),
                             **FRAMED[kind])
    checked = 0
    for seed in range(8):
        lay = sample_layout(config, np.random.default_rng(np.random.SeedSequence(seed)))
        body = [m.vertices for _, m, _ in body_parts(lay) if len(m.vertices) == 8]  # boxes (round legs: none near fronts)
        for i, comp in enumerate(lay.compartments):
            if comp.kind == "open":
                continue
            parts, origin, axis = moving_parts(lay, comp, i)
            boxes = [m.vertices for name, m, _ in parts if name != "handle" and len(m.vertices) == 8]
            for value in np.linspace(0.0, comp.limit, 7):
                for v in boxes:
                    moved = v + value * np.asarray(axis) if comp.kind == "drawer" else _rotate(v, origin, axis, value)
                    hits = [j for j, b in enumerate(body) if _overlap(moved, b)]
                    assert not hits, (kind, seed, comp.kind, comp.hinge, float(value), hits)
                    checked += 1
    assert checked > 100
