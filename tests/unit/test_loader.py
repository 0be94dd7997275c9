"""Loader: the real assets' quirks, named errors on malformed copies, analytic FK."""
from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from perception.assets import AssetError, load_partnet_mobility
from perception.assets.kinematics import joint_axes, link_poses

EXPECTED = {  # from SOURCES.md: links incl. base, movable joint types
    "40147": (4, ["revolute", "prismatic"], "StorageFurniture"),
    "41083": (6, ["revolute", "revolute", "prismatic", "prismatic"], "StorageFurniture"),
    "24644": (3, ["prismatic"], "Table"),
}


@pytest.mark.parametrize("asset_id", sorted(EXPECTED))
def test_real_asset_loads(asset_id, real_asset):
    desc = load_partnet_mobility(real_asset(asset_id))
    n_links, types, category = EXPECTED[asset_id]
    assert len(desc.links) == n_links and [j.type for j in desc.movable_joints] == types
    assert desc.category == category and desc.root == "base"
    assert desc.link("base").visuals == ()
    for joint in desc.movable_joints:
        assert desc.link(joint.child).semantic in ("drawer", "rotation_door")
        assert joint.lower <= joint.upper and np.isclose(np.linalg.norm(joint.axis), 1.0)
    for link in desc.links:
        for v in link.visuals:
            assert v.geometry.mesh.is_file()


def test_flipped_door_axis_and_negative_zero_lower(real_asset):
    desc = load_partnet_mobility(real_asset("41083"))
    j1 = desc.joint("joint_1")  # lower="-0.0", axis 0 -1 0, upper positive (SOURCES.md)
    assert j1.lower == 0.0 and np.copysign(1.0, j1.lower) == 1.0
    assert np.allclose(j1.axis, [0, -1, 0]) and np.isclose(j1.upper, np.pi / 2)


def _malformed(src: Path, tmp_path: Path, old: str, new: str) -> Path:
    dst = tmp_path / "40147"
    dst.mkdir()
    (dst / "textured_objs").symlink_to(src / "textured_objs")
    for name in ("semantics.txt", "meta.json"):
        shutil.copy(src / name, dst / name)
    text = (src / "mobility.urdf").read_text()
    assert old in text
    (dst / "mobility.urdf").write_text(text.replace(old, new, 1))
    return dst


@pytest.mark.parametrize(
    "old,new,pattern",
    [
        ('<limit lower="0" upper="0.6"/>', '<limit lower="0" upper="-z0.008"/>',
         r"mobility\.urdf: joint 'joint_1' <limit> upper='-z0.008' is not a number"),
        ("textured_objs/original-52.obj", "textured_objs/nope-52.obj",
         r"mobility\.urdf: link 'link_0' <visual name='handle-15'> <mesh filename='textured_objs/nope-52.obj'>: mesh file not found"),
        ('type="prismatic"', 'type="sliding"', r"mobility\.urdf: joint 'joint_1' type='sliding' is not a known joint type"),
        ('<parent link="link_2"/>', '<parent link="link_9"/>', r"mobility\.urdf: joint 'joint_0' <parent link='link_9'>: no link"),
        ('<axis xyz="0 0 1"/>', '<axis xyz="0 zero 1"/>', r"joint 'joint_1' <axis> xyz='0 zero 1' is not a number"),
    ],
    ids=["non_numeric_limit", "missing_mesh", "unknown_joint_type", "missing_parent_link", "bad_axis"],
)
def test_malformed_copy_fails_with_named_error(tmp_path, old, new, pattern, real_asset):
    folder = _malformed(real_asset("40147"), tmp_path, old, new)
    with pytest.raises(AssetError, match=pattern) as info:
        load_partnet_mobility(folder)
    assert str(folder) in str(info.value)


def test_missing_urdf_and_bad_semantics_are_named(tmp_path, real_asset):
    with pytest.raises(AssetError, match="no mobility.urdf"):
        load_partnet_mobility(tmp_path)
    folder = _malformed(real_asset("40147"), tmp_path, "<robot", "<robot")
    (folder / "semantics.txt").write_text("link_7 slider drawer\n")
    with pytest.raises(AssetError, match=r"semantics\.txt:1: link 'link_7'"):
        load_partnet_mobility(folder)


def test_fk_moves_drawer_along_its_axis_and_keeps_door_axis(tmp_path, generated):
    desc = load_partnet_mobility(generated(tmp_path, "drawers", 2))
    q = desc.limits()[:, 1]
    closed, opened = link_poses(desc), link_poses(desc, q)
    for joint, value in zip(desc.movable_joints, q):
        moved = opened[joint.child][:3, 3] - closed[joint.child][:3, 3]
        _, axis = joint_axes(desc)[joint.name]
        assert np.allclose(moved, axis * value, atol=1e-9)
        assert np.allclose(axis, [-1, 0, 0], atol=1e-9)  # drawers pull out towards world -x
    with pytest.raises(ValueError, match="expected"):
        link_poses(desc, [0.0] * (len(q) + 1))


@pytest.mark.parametrize("content,pattern", [
    (b"", "the file is empty"),
    (b"this is not a mesh\n", r"not a mesh: 0 vertex line\(s\)"),
    (bytes(range(256)) * 4, r"not a mesh: 0 vertex line\(s\)"),
    (b"v 0 0 0\nv 1 0 0\nv 0 1 0\n", "no face line"),
    (b"v 0 0 0\nv 1 0 zero\nv 0 1 0\nf 1 2 3\n", r"a vertex is not numbers \(line 2: 'v 1 0 zero'\)"),
], ids=["empty", "text", "binary", "no_faces", "bad_vertex"])
def test_broken_mesh_fails_up_front_naming_the_file(tmp_path, generated, content, pattern):
    """Regression: SAPIEN took a garbage OBJ with one ``cookConvexMesh`` log line (the part had no
    collision) and an empty one failed only at the first picture."""
    folder = shutil.copytree(generated(tmp_path / "gen", "drawers"), tmp_path / "broken")
    mesh = sorted((folder / "textured_objs").glob("*.obj"))[0]
    mesh.write_bytes(content)
    with pytest.raises(AssetError, match=pattern) as info:
        load_partnet_mobility(folder)
    assert f"<mesh filename='textured_objs/{mesh.name}'>" in str(info.value) and str(mesh) in str(info.value)
