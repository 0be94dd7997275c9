"""Visibility-aware prediction against real SAPIEN renders (256 px) of generated drawer / door objects:
the true model predicts the after-view within 1 cm (p95), and a wrong joint type is down-weighted."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import cKDTree

pytestmark = [pytest.mark.render, pytest.mark.slow]


def _render_pull(folder: Path, joint_type: str, amount: float):
    from perception.assets import load_partnet_mobility
    from perception.assets.kinematics import joint_axes
    from perception.observation.prediction import JointHypothesis
    from perception.observation.visibility import PinholeCamera
    from perception.world.camera import CameraConfig, HeadCamera
    from perception.world.scene import CabinetWorld
    from perception.world.views import sample_view

    desc = load_partnet_mobility(folder)
    world = CabinetWorld(desc)
    camera = HeadCamera(world.scene, CameraConfig(width=256, height=256, azimuth_deg=(-20.0, -20.0),
                                                  elevation_deg=(25.0, 25.0), target_jitter=0.0))
    camera.set_pose(sample_view(world, camera.config, np.random.default_rng(0)))
    ids = world.segmentation_ids()
    j = next(i for i, joint in enumerate(desc.movable_joints) if joint.type == joint_type)
    joint = desc.movable_joints[j]

    def capture():
        frame = camera.capture()
        points, pixels = frame.points_world()
        entity = frame.entity_ids[pixels[:, 0], pixels[:, 1]]
        on_object = np.isin(entity, list(ids))
        labels = np.array([ids[int(e)] for e in entity[on_object]])
        return frame, points[on_object].astype(np.float64), labels

    q0 = world.lower.copy()
    world.set_joint_positions(q0)
    before_frame, before, labels = capture()
    q1 = q0.copy()
    q1[j] = min(q0[j] + amount, world.upper[j])
    world.set_joint_positions(q1)
    _, after, _ = capture()
    origin, axis = joint_axes(desc, q0, world.base_pose())[joint.name]
    truth = JointHypothesis(joint_type, axis, origin, joint.lower, joint.upper, float(q0[j]))
    return (before_frame, PinholeCamera.from_frame(before_frame), before, labels == joint.child, after,
            truth, float(q1[j] - q0[j]), -world.base_pose()[:3, 0])


@pytest.mark.parametrize("family,joint_type,amount", [("drawers", "prismatic", 0.15), ("doors", "revolute", 0.6)])
def test_true_model_predicts_the_rendered_after_cloud_and_wrong_joint_type_is_down_weighted(
        tmp_path, family, joint_type, amount, renderer, generated):
    from perception.observation.likelihood import ObservationModel, ObservationModelConfig
    from perception.observation.prediction import JointHypothesis, LinkHypothesis, predict_after_points, predicted_scene
    from perception.observation.visibility import seen_before_mask

    frame, camera, before, mask, after, truth, moved, front = _render_pull(generated(tmp_path, family, 0), joint_type, amount)
    observed = after[seen_before_mask(after, camera, frame.depth)]
    predicted, _ = predict_after_points(before, LinkHypothesis(mask, truth), moved, camera)
    to_obs = cKDTree(observed).query(predicted)[0]
    from_obs = cKDTree(predicted).query(observed)[0]
    assert np.percentile(to_obs, 95) < 0.01 and np.percentile(from_obs, 95) < 0.01, (
        np.percentile(to_obs, 95), np.percentile(from_obs, 95))

    if joint_type == "prismatic":  # the wrong type for a drawer: a hinge at its left edge, either way
        wrong = JointHypothesis("revolute", [0.0, 0.0, 1.0], before[mask].min(axis=0), -np.pi, np.pi)
        wrong_amount = 0.3
    else:  # the wrong type for a door: a slide out of the front
        wrong = JointHypothesis("prismatic", front, truth.origin, -1.0, 1.0)
        wrong_amount = 0.15
    links = [LinkHypothesis(mask, truth), LinkHypothesis(mask, wrong), LinkHypothesis(mask, wrong)]
    scene = predicted_scene(before, links, [moved, wrong_amount, -wrong_amount], camera)
    for distance in ("percentile", "changed"):  # changed: only the points the before cloud does not explain
        model = ObservationModel(ObservationModelConfig(distance=distance))
        loglik = model.log_likelihood(observed, scene, before=before)
        assert np.isfinite(loglik).all()
        assert loglik[0] > loglik[1:].max() + 100.0, (distance, loglik)
