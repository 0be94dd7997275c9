"""The SAPIEN world: every family builds and moves, FK agrees with SAPIEN, rest is stable, real assets
render with segmentation ids that map to their link names."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from perception.assets import load_partnet_mobility
from perception.assets.kinematics import link_poses
from perception.assets.layout import FAMILY_KIND_WEIGHTS
from perception.world.scene import CabinetWorld, SceneConfig

PHYSICS_ONLY = SceneConfig(render=False)
REAL_IDS = ("40147", "41083", "24644")
"""The real PartNet-Mobility objects the tests use (found under STRUG_ASSETS)."""


@pytest.fixture(scope="module")
def world_objects(tmp_path_factory, generated) -> list[Path]:
    """Two generated objects of every family."""
    root = tmp_path_factory.getbasetemp() / "world_objects"
    return [generated(root, f, s) for f in FAMILY_KIND_WEIGHTS for s in (0, 1)]


def _rotation_error_deg(a: np.ndarray, b: np.ndarray) -> float:
    cos = (np.trace(a[:3, :3].T @ b[:3, :3]) - 1) / 2
    return float(np.degrees(np.arccos(np.clip(cos, -1, 1))))


def test_every_family_builds_and_every_joint_moves_through_its_limits(world_objects):
    for folder in world_objects:
        world = CabinetWorld(load_partnet_mobility(folder), PHYSICS_ONLY)
        for target in (world.lower, world.upper, (world.lower + world.upper) / 2, world.lower):
            world.set_joint_positions(target)
            world.step(24)
            assert np.allclose(world.get_joint_positions(), target, atol=2e-3), folder.name
        for i in range(len(world.joint_names)):  # one joint at a time to its upper limit and back
            q = world.lower.copy()
            q[i] = world.upper[i]
            world.set_joint_positions(q)
            assert np.isclose(world.get_joint_positions()[i], world.upper[i], atol=1e-5)


def _check_fk(folder: Path, rng: np.random.Generator) -> None:
    desc = load_partnet_mobility(folder)
    world = CabinetWorld(desc, PHYSICS_ONLY)
    for _ in range(5):
        q = rng.uniform(world.lower, world.upper)
        world.set_joint_positions(q)
        fk, sim = link_poses(desc, q, world.base_pose()), world.link_poses()
        assert fk.keys() == sim.keys()
        for name in fk:
            assert np.linalg.norm(fk[name][:3, 3] - sim[name][:3, 3]) < 1e-3, (folder.name, name)
            assert _rotation_error_deg(fk[name], sim[name]) < 0.5, (folder.name, name)


def test_loader_fk_agrees_with_sapien_generated(world_objects):
    rng = np.random.default_rng(0)
    for folder in world_objects:
        _check_fk(folder, rng)


@pytest.mark.parametrize("asset_id", REAL_IDS)
def test_loader_fk_agrees_with_sapien_real(asset_id, real_asset):
    _check_fk(real_asset(asset_id), np.random.default_rng(1))


@pytest.mark.parametrize("source", ["mixed", "doors", *REAL_IDS])
def test_object_at_rest_does_not_drift_over_two_seconds(tmp_path_factory, source, real_asset, generated):
    folder = real_asset(source) if source in REAL_IDS else generated(tmp_path_factory.getbasetemp() / "rest", source, 3)
    world = CabinetWorld(load_partnet_mobility(folder), PHYSICS_ONLY)
    q = world.sample_joint_positions(np.random.default_rng(2), open_probability=1.0)
    world.set_joint_positions(q)
    before, base = world.link_poses(), world.base_pose()
    world.step(int(round(2.0 / world.config.timestep)))
    assert world.base_displacement() < 1e-3
    assert np.linalg.norm(world.base_pose()[:3, 3] - base[:3, 3]) < 1e-3
    assert np.abs(world.get_joint_positions() - q).max() < 5e-3
    after = world.link_poses()
    assert max(np.linalg.norm(after[n][:3, 3] - before[n][:3, 3]) for n in before) < 2e-3


def test_base_is_free_and_has_mass(tmp_path_factory, generated):
    world = CabinetWorld(load_partnet_mobility(generated(tmp_path_factory.getbasetemp() / "free", "drawers", 0)),
                         PHYSICS_ONLY)
    assert sum(link.mass for link in world.articulation.get_links()) > 1.0
    assert world.articulation.get_root().joint.type == "undefined"  # a free root, not fixed to the world


@pytest.mark.render
@pytest.mark.parametrize("asset_id", REAL_IDS)
def test_real_asset_renders_and_segmentation_maps_to_links(asset_id, renderer, real_asset):
    from perception.world.camera import CameraConfig, HeadCamera
    from perception.world.views import object_bounds, sample_view

    desc = load_partnet_mobility(real_asset(asset_id))
    world = CabinetWorld(desc)
    camera = HeadCamera(world.scene, CameraConfig(azimuth_deg=(0.0, 0.0), target_jitter=0.0))
    world.set_joint_positions(world.upper)
    camera.set_pose(sample_view(world, camera.config, np.random.default_rng(0)))
    frame = camera.capture()
    ids = world.segmentation_ids()
    assert set(ids.values()) == {link.name for link in desc.links}
    seen = {ids[i] for i in np.unique(frame.entity_ids) if i in ids}
    assert desc.joints[-1].child in seen or any(j.child in seen for j in desc.movable_joints)
    assert {j.child for j in desc.movable_joints} & seen, "an opened part is visible"
    assert frame.rgb.dtype == np.uint8 and frame.rgb.shape == (128, 128, 3) and frame.depth.max() > 0
    points, pixels = frame.points_world()
    on_object = np.isin(frame.entity_ids[pixels[:, 0], pixels[:, 1]], list(ids))
    lo, hi = object_bounds(world)
    inside = np.all((points[on_object] > lo - 0.02) & (points[on_object] < hi + 0.02), axis=1)
    assert inside.mean() > 0.99
