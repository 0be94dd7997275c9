"""A joint fitted to a pull's observed motion (``perception.belief.motion``) and its use in the cloud update."""
from __future__ import annotations

import numpy as np
import pytest

from perception.belief.motion import (PRISMATIC, REVOLUTE, FittedMotion, MotionFitConfig, displaced, fit_motion,
                                      refined_segment)
from perception.observation.visibility import PinholeCamera
from robot.cloud_update import CloudUpdater
from robot.config import ManipulationConfig
from robot.domain import ManipulationPOMDP
from robot.kinematics import REVOLUTE as ROBOT_REVOLUTE, Joint

VIEWER = np.array([-1.5, 0.3, 0.4])  # the conftest camera: at x = -1.5 looking along +x


def face(y0, y1, z0, z1, step=0.01):
    """Points of a face in the plane x = 0 (facing the viewer at -x)."""
    ys, zs = np.meshgrid(np.arange(y0, y1 + 1e-9, step), np.arange(z0, z1 + 1e-9, step), indexing="ij")
    return np.stack([np.zeros(ys.size), ys.ravel(), zs.ravel()], axis=1)


DOOR, FRAME = face(0.1, 0.5, 0.1, 0.45), face(0.0, 0.09, 0.0, 0.8)
HINGE = FittedMotion(REVOLUTE, np.array([0.0, 0.0, 1.0]), np.array([0.0, 0.1, 0.3]), 0.3)


def test_a_door_turned_by_a_pull_gives_its_hinge_from_the_two_front_planes():
    before = np.concatenate([DOOR, FRAME])
    after = np.concatenate([displaced(HINGE, DOOR), FRAME])
    fit = fit_motion(DOOR, before, after, VIEWER, MotionFitConfig(), np.random.default_rng(0))
    assert fit is not None and fit.joint_type == REVOLUTE
    assert abs(abs(fit.axis[2]) - 1.0) < 1e-9  # snapped to vertical
    rel = np.array([0.0, 0.1, 0.3]) - fit.origin
    assert np.linalg.norm(rel - (rel @ fit.axis) * fit.axis) < 0.005
    assert fit.amount == pytest.approx(0.3, abs=0.01)
    centre = DOOR.mean(axis=0)  # a positive motion of the fitted joint opens toward the viewer
    assert np.cross(fit.axis, centre - fit.origin) @ (VIEWER - centre) > 0
    np.testing.assert_allclose(displaced(fit, DOOR), displaced(HINGE, DOOR), atol=0.01)


def test_a_drawer_pulled_out_is_prismatic_along_its_normal_and_no_motion_is_no_fit():
    before = np.concatenate([DOOR, FRAME])
    out = DOOR + np.array([-0.05, 0.0, 0.0])
    fit = fit_motion(DOOR, before, np.concatenate([out, FRAME]), VIEWER, MotionFitConfig(), np.random.default_rng(0))
    assert fit is not None and fit.joint_type == PRISMATIC
    np.testing.assert_allclose(fit.axis, [-1.0, 0.0, 0.0], atol=1e-6)
    assert fit.amount == pytest.approx(0.05, abs=0.002)
    assert fit_motion(DOOR, before, before, VIEWER, MotionFitConfig(), np.random.default_rng(0)) is None


def test_the_pull_takes_static_body_points_out_of_the_segment_and_adds_moving_ones():
    strip = face(0.53, 0.62, 0.1, 0.45)  # frame beside the free edge, which the closed views' segment holds
    missed = DOOR[DOOR[:, 2] > 0.4]  # the door's top band, which it missed
    kept = DOOR[DOOR[:, 2] <= 0.4]
    points = np.concatenate([kept, strip, missed])
    segments = np.zeros((1, len(points)), bool)
    segments[0, :len(kept) + len(strip)] = True
    observed = np.concatenate([displaced(HINGE, DOOR), strip])
    mask = refined_segment(HINGE, points, segments, 0, observed, MotionFitConfig())
    far = np.linalg.norm(displaced(HINGE, points) - points, axis=1) > 0.03  # twice the change radius: telling
    truth = np.concatenate([np.ones(len(kept), bool), np.zeros(len(strip), bool), np.ones(len(missed), bool)])
    assert far.sum() > 0.6 * len(points) and (mask[far] == truth[far]).all()
    assert (mask[~far] == segments[0][~far]).all()  # too near the hinge to tell: as the closed views said


def _depth(points: np.ndarray, camera: PinholeCamera) -> np.ndarray:
    rows, cols, z = camera.project(points)
    depth = np.full((camera.height, camera.width), np.inf)
    ok = (rows >= 0) & (rows < camera.height) & (cols >= 0) & (cols < camera.width)
    np.minimum.at(depth, (rows[ok], cols[ok]), z[ok])
    return np.where(np.isfinite(depth), depth, 0.0)


@pytest.mark.parametrize("particles, action", [(0, "PullH:1"), (2, "PullH:1"), (2, "Push:1")])
def test_an_update_after_a_pull_that_no_hypothesis_explains_adds_the_fitted_hinge(cabinet_belief, particles, action):
    """A push is not fitted: the fit assumes the part came toward the camera."""
    belief = cabinet_belief()
    domain = ManipulationPOMDP(belief, ManipulationConfig(task="open_door", target_link=1))
    wrong = Joint(ROBOT_REVOLUTE, np.array([0.0, 0.0, -1.0]), np.array([0.0, 0.5, 0.3]), 0.0, np.pi / 2)
    for i in range(domain.model.num_particles):  # every hypothesis hinges the door on its far edge
        domain.set_joint(i, 1, wrong, 0.0)
    camera = PinholeCamera(belief.intrinsics[0], belief.extrinsics[0], 128, 128)
    points, seg = belief.points, belief.segments[1]
    truth = FittedMotion(REVOLUTE, np.array([0.0, 0.0, 1.0]), np.array([0.0, 0.1, 0.3]), 0.3)
    observed = np.concatenate([points[~seg], displaced(truth, points[seg])])
    updater = CloudUpdater(domain, camera, _depth(points, camera), motion_fit=MotionFitConfig(particles=particles,
                                                                                              min_points=20))
    from planning.core.belief import ParticleBelief

    prior = ParticleBelief([domain.initial_state(i) for i in range(4)], np.ones(4))
    post, info = updater.update(prior, (action, 0.9, 0.5), ("cloud", observed), np.random.default_rng(0))
    best = post.particles[int(np.argmax(post.probabilities))]
    joint = domain.model.joints[best[0]][1]
    fitted = particles > 0 and action.startswith("Pull")
    assert len(info.refit) == (particles if fitted else 0)
    if fitted:
        assert abs(joint.origin[1] - 0.1) < 0.03 and abs(abs(joint.axis[2]) - 1.0) < 1e-9
        assert best[1][1] == pytest.approx(0.3, abs=0.02)
        assert post.probabilities[info.refit].sum() > 0.99
    else:
        assert joint.origin[1] == 0.5  # nothing to recover the hinge with
