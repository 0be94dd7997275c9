"""Every shared real PartNet-Mobility object (each folder under STRUG_ASSETS with a mobility.urdf, the
appliances with continuous knob joints included) loads, its real-size copy builds a world on the floor, a
random joint configuration is set, and one small frame renders with segmentation ids that map to its links.

~40 s on 2 shared cores with lavapipe (about half of it the first frame's pipeline compilation).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from perception.assets.real import real_assets_dir

pytestmark = [pytest.mark.render, pytest.mark.slow]
KNOB_OBJECTS = ("101943", "7128")
"""Objects with continuous joints (limits [0, 2 pi] since the loader's fix; +-inf crashed the render stage)."""


def _real_ids() -> list[str]:
    root = real_assets_dir()
    return sorted(p.name for p in root.iterdir() if (p / "mobility.urdf").is_file()) if root.is_dir() else []


IDS = _real_ids()
NO_ASSETS = f"no real PartNet-Mobility assets under {real_assets_dir()} (set STRUG_ASSETS)"


@pytest.fixture(scope="module")
def objects_dir(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("real_objects")


def test_the_shared_set_holds_the_knob_objects():
    if not IDS:
        pytest.skip(NO_ASSETS)
    assert set(KNOB_OBJECTS) <= set(IDS)


@pytest.mark.parametrize("asset_id", IDS or [pytest.param("none", marks=pytest.mark.skip(reason=NO_ASSETS))])
def test_real_object_loads_builds_moves_and_renders(asset_id, objects_dir, renderer):
    from perception.assets.loader import load_partnet_mobility
    from perception.assets.real_size import prepare_real_object
    from perception.dataset.annotate import link_index_lut, link_mask
    from perception.world.camera import CameraConfig, HeadCamera
    from perception.world.scene import CabinetWorld, articulation_aabb
    from perception.world.views import sample_view

    source = real_assets_dir() / asset_id
    original = load_partnet_mobility(source)
    desc = load_partnet_mobility(prepare_real_object(source, objects_dir))
    assert desc.placement.on_floor and desc.placement.source == source.resolve() and desc.name == asset_id
    assert [link.name for link in desc.links] == [link.name for link in original.links]
    world = CabinetWorld(desc)
    assert world.table is None and world.table_top == 0.0
    assert np.isclose(sum(link.mass for link in world.articulation.get_links()), desc.placement.mass)
    assert abs(articulation_aabb(world.articulation)[0, 2]) < 1e-3, "it stands on the floor"
    assert np.all(np.isfinite(world.lower)) and np.all(np.isfinite(world.upper)) and np.all(world.lower < world.upper)

    rng = np.random.default_rng(int(asset_id))
    q = world.sample_joint_positions(rng, open_probability=1.0)
    world.set_joint_positions(q)
    assert np.allclose(world.get_joint_positions(), q, atol=1e-4)

    camera = HeadCamera(world.scene, CameraConfig(width=64, height=64))
    camera.set_pose(sample_view(world, camera.config, rng))
    frame = camera.capture()
    ids = world.segmentation_ids()
    assert set(ids.values()) == {link.name for link in desc.links}
    mask = link_mask(frame.entity_ids, link_index_lut(desc, ids))
    on_object = np.isin(frame.entity_ids, list(ids))
    assert np.array_equal(mask >= 0, on_object) and on_object.sum() > 64, "the object fills part of the frame"
    for li in np.unique(mask[mask >= 0]):  # each labelled pixel's link is the link of its entity
        assert {ids[e] for e in np.unique(frame.entity_ids[mask == li])} == {desc.links[li].name}
    assert frame.rgb.shape == (64, 64, 3) and frame.depth[on_object].min() > 0
