"""The belief stage's parts on a ray-cast box scene (``box_scene``, tests/unit/conftest.py): fused cloud without
floor and table, pixel -> point map, face proposals that contain the true hinge, association across views, particles
with every field, seeded determinism, and the bad-input cases (no depth, empty cloud, no detection)."""
from __future__ import annotations

import dataclasses
import logging

import numpy as np
import pytest

from perception.belief.build import build_belief, detect_links
from perception.belief.cloud import fuse_views
from perception.belief.config import BeliefConfig, BeliefError
from perception.belief.coverage import axis_angle_deg, joint_matches, link_coverage, point_line_distance
from perception.belief.particles import PRISMATIC, REVOLUTE, KinematicBelief
from perception.belief.proposals import geometric_proposals

CONFIG = BeliefConfig(num_particles=40, n_samples=2)


@pytest.fixture(scope="module")
def frames(box_scene):
    return box_scene.two_views()


def fuse(frames, config=CONFIG):
    return fuse_views(np.stack([f.depth for f in frames]), np.stack([f.intrinsics for f in frames]),
                      np.stack([f.extrinsics for f in frames]), config, np.stack([f.entity_ids for f in frames]))


def test_fused_cloud_drops_floor_and_table_and_keeps_the_object(frames, box_scene):
    cloud = fuse(frames)
    assert set(np.unique(cloud.entity)) == {3, box_scene.door}
    assert cloud.support_heights == pytest.approx((0.0, 0.5), abs=2e-3)
    # One point per occupied 1 cm voxel: no two points share a voxel.
    keys = np.floor(cloud.points / CONFIG.voxel).astype(int)
    assert len(np.unique(keys, axis=0)) == cloud.num_points
    assert np.allclose(np.linalg.norm(cloud.normals, axis=1), 1.0)


def test_pixel_index_maps_object_pixels_to_their_points(frames, box_scene):
    cloud = fuse(frames)
    for v, frame in enumerate(frames):
        idx = cloud.pixel_index[v]
        on_object = np.isin(frame.entity_ids, [3, box_scene.door])
        assert not (idx >= 0)[~on_object].any()  # no floor or table pixel maps to a point
        pts, pix = frame.points_world()
        sel = idx[pix[:, 0], pix[:, 1]]
        on = sel >= 0
        # Object pixels are lost only in the support margin above the table top (and its voxel).
        lost = on_object[pix[:, 0], pix[:, 1]] & ~on
        assert pts[lost, 2].max() <= 0.5 + CONFIG.support_margin + CONFIG.voxel
        assert np.abs(cloud.points[sel[on]] - pts[on]).max() <= CONFIG.voxel * np.sqrt(3) + 1e-6
        assert cloud.visible[v, sel[on]].all()
    assert cloud.visible.any(axis=0).all()


def test_a_view_without_depth_points_is_a_clear_error(frames, box_scene):
    sky = box_scene.render((-1.6, 0.0, 1.3), target=(-1.5, 0.0, 5.0), boxes={})  # nothing in view
    with pytest.raises(BeliefError, match="view 1 has no depth points"):
        fuse([frames[0], sky])


def test_a_cloud_of_a_bare_floor_is_a_clear_error(box_scene):
    # A horizontal surface is only a support with something above it, so a bare floor stays in the cloud,
    # and is refused as a cloud with no object in it. (An empty table would become the "object": its sides
    # stand on the floor.)
    bare = {1: box_scene.boxes[1]}
    views = [box_scene.render((-1.6, 0.4, 1.3), boxes=bare), box_scene.render((-1.5, -0.5, 1.1), boxes=bare)]
    with pytest.raises(BeliefError, match="only a horizontal surface"):
        fuse(views)


def test_face_proposals_contain_the_true_hinge_and_open_toward_the_viewer(frames, box_scene):
    cloud = fuse(frames)
    door = cloud.entity == box_scene.door
    viewer = cloud.camera_centers.mean(axis=0)
    types, axes, origins, across = geometric_proposals(cloud.points[door], cloud.normals[door], viewer)
    assert types.tolist() == [PRISMATIC] + [REVOLUTE] * 4
    # Prismatic: along the door's normal (-x), toward the cameras.
    assert axes[0] @ [-1.0, 0.0, 0.0] > 0.99
    hinge = box_scene.door_hinge
    matches = joint_matches(types, axes, origins, hinge)
    assert matches.sum() == 1, (axis_angle_deg(axes, hinge.axis), point_line_distance(hinge.origin, origins, axes))
    # A small positive rotation about every revolute proposal moves the face centre toward the viewer.
    centre = cloud.points[door].mean(axis=0)
    for a, o in zip(axes[1:], origins[1:]):
        assert np.cross(a, centre - o) @ (viewer - centre) > 0
    assert np.allclose(np.abs(across[1:] @ axes[1:].T).diagonal(), 0.0)  # jitter runs across the edge


def test_detections_from_both_views_associate_into_one_link(frames, box_scene):
    obs = detect_links(frames, box_scene.predictor(frames), CONFIG, np.random.default_rng(0))
    assert obs.links.num_links == 1 and obs.links.stats["detections"] == 2 * CONFIG.n_samples
    door = obs.cloud.entity == box_scene.door
    assert (obs.links.segments[0] == door).mean() > 0.98
    assert obs.links.labels.tolist() == [1]  # door


def test_belief_has_m_particles_with_every_field(frames, tmp_path, box_scene):
    predictor = box_scene.predictor(frames)
    belief, obs = build_belief(frames, predictor, CONFIG, np.random.default_rng(0), {"object": "boxes"})
    m, k = CONFIG.num_particles, 1
    assert belief.joint_type.shape == (m, k) and belief.axis.shape == (m, k, 3) and belief.origin.shape == (m, k, 3)
    assert belief.lower.shape == belief.upper.shape == belief.current.shape == (m, k)
    assert (belief.lower == 0).all() and (belief.current == 0).all()
    assert np.allclose(belief.upper[belief.joint_type == REVOLUTE], CONFIG.revolute_upper)
    prismatic = belief.joint_type == PRISMATIC
    assert (belief.upper[prismatic] > 0.1).all()  # 0.9 of the 0.42 m observed depth along -x
    assert np.allclose(belief.weights(), 1.0 / m)
    assert belief.meta["object"] == "boxes" and np.shape(belief.meta["joint_source"]) == (m, k)
    assert belief.extrinsics.shape == (2, 4, 4) and belief.image_size == (96, 96)
    assert link_coverage(belief, box_scene.door_hinge, obs.cloud.entity == box_scene.door)["covered"]
    loaded = KinematicBelief.load(belief.save(tmp_path / "belief.npz"))
    assert np.array_equal(loaded.axis, belief.axis) and loaded.meta["joint_source"] == belief.meta["joint_source"]


def test_detector_hypotheses_open_toward_the_viewer(frames, box_scene):
    config = dataclasses.replace(CONFIG, geometric_fraction=0.0)
    predictor = box_scene.predictor(frames, axis_error_deg=0.0)
    belief, obs = build_belief(frames, predictor, config, np.random.default_rng(0))
    assert set(np.ravel(belief.meta["joint_source"])) == {0}
    centre = obs.cloud.points[obs.links.segments[0]].mean(axis=0)
    viewer = obs.cloud.camera_centers.mean(axis=0)
    for p in np.nonzero(belief.joint_type[:, 0] == REVOLUTE)[0]:
        velocity = np.cross(belief.axis[p, 0], centre - belief.origin[p, 0])
        assert velocity @ (viewer - centre) > 0


def test_geometric_fraction_one_uses_geometry_only(frames, box_scene):
    config = dataclasses.replace(CONFIG, geometric_fraction=1.0)
    belief, _ = build_belief(frames, box_scene.predictor(frames), config, np.random.default_rng(0))
    assert set(np.ravel(belief.meta["joint_source"])) == {1}
    assert set(belief.joint_type.ravel()) <= {PRISMATIC, REVOLUTE}


def test_same_seed_same_belief_other_seed_other_belief(frames, box_scene):
    a, _ = build_belief(frames, box_scene.predictor(frames), CONFIG, np.random.default_rng(3))
    b, _ = build_belief(frames, box_scene.predictor(frames), CONFIG, np.random.default_rng(3))
    c, _ = build_belief(frames, box_scene.predictor(frames), CONFIG, np.random.default_rng(4))
    for name in ("joint_type", "axis", "origin", "upper", "segments"):
        assert np.array_equal(getattr(a, name), getattr(b, name))
    assert not np.array_equal(a.origin, c.origin)


def test_no_detection_in_any_view_is_a_clear_error(frames, box_scene):
    with pytest.raises(BeliefError, match="no detection in any of the 2 views"):
        detect_links(frames, box_scene.predictor(frames, empty_views=(0, 1)), CONFIG, np.random.default_rng(0))


def test_a_view_without_detections_falls_back_on_the_others_with_a_warning(frames, caplog, box_scene):
    with caplog.at_level(logging.WARNING, logger="perception.belief.build"):
        predictor = box_scene.predictor(frames, empty_views=(1,))
        belief, obs = build_belief(frames, predictor, CONFIG, np.random.default_rng(0))
    assert "views [1] have no detection" in caplog.text
    assert belief.num_links == 1 and belief.meta["views_without_detections"] == [1]
    assert obs.cloud.visible[1].any()  # its points are still in the cloud


def test_masks_off_the_object_are_a_clear_error(frames, box_scene):
    predictor = box_scene.predictor(frames)
    original = predictor.predict

    def on_background(images, n_samples, rng, depth=None):
        out = original(images, n_samples, rng, depth)
        for v, view in enumerate(out):
            for det in view:
                det["masks"] = (frames[v].entity_ids == 0)[None]  # sky only
        return out

    predictor.predict = on_background
    with pytest.raises(BeliefError, match="no detection covers min_detection_points"):
        detect_links(frames, predictor, CONFIG, np.random.default_rng(0))


def test_wrong_image_size_is_refused(frames, box_scene):
    predictor = box_scene.predictor(frames)
    predictor.model.config = dataclasses.replace(predictor.model.config, image_size=128)
    with pytest.raises(BeliefError, match="views are 96x96 px but the detector expects 128x128"):
        detect_links(frames, predictor, CONFIG, np.random.default_rng(0))


def test_bad_config_values_are_refused():
    with pytest.raises(ValueError, match="geometric_fraction=1.5 must be in"):
        BeliefConfig(geometric_fraction=1.5)
    with pytest.raises(ValueError, match="num_particles=0 must be >= 1"):
        BeliefConfig(num_particles=0)
