"""Convex hulls cooked from parsed OBJ points (perception.world.articulation) equal SAPIEN's file-loaded ones."""
from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("sapien")

import perception.world.articulation as articulation  # noqa: E402
from perception.assets.generator import generate_object  # noqa: E402
from perception.assets.layout import GeneratorConfig  # noqa: E402
from perception.assets.loader import load_partnet_mobility  # noqa: E402
from perception.world.scene import CabinetWorld  # noqa: E402


def _physics_summary(world: CabinetWorld) -> np.ndarray:
    out = [world.hold_limits, [world.table_top], world.base_pose().ravel()]
    for link in world.articulation.get_links():
        shapes = link.get_collision_shapes()
        out += [[link.mass, len(shapes)], link.inertia, link.cmass_local_pose.p, link.cmass_local_pose.q]
        out += [np.ravel(link.compute_global_aabb_tight())] if shapes else []
    return np.concatenate([np.ravel(np.asarray(x, dtype=np.float64)) for x in out])


@pytest.mark.render
@pytest.mark.parametrize("family", ["mixed", "drawers", "doors"])
def test_point_hulls_match_file_hulls_bit_for_bit(family, tmp_path, monkeypatch):
    desc = load_partnet_mobility(generate_object(GeneratorConfig(family=family), 3, tmp_path))
    fast = _physics_summary(CabinetWorld(desc))
    monkeypatch.setattr(articulation, "_use_point_hulls", lambda link_builder, *meshes: None)
    slow = _physics_summary(CabinetWorld(desc))
    np.testing.assert_array_equal(fast, slow)


def test_obj_hull_points_refuses_multi_material_files(tmp_path):
    path = tmp_path / "two.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nusemtl a\nf 1 2 3\nusemtl b\nf 1 3 4\n")
    assert articulation.obj_hull_points(str(path)) is None
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl a\nf 3/1 2/1 1/1\n")
    np.testing.assert_array_equal(articulation.obj_hull_points(str(path)), [[0, 1, 0], [1, 0, 0], [0, 0, 0]])
