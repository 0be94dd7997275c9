"""The coverage metric on hand-made hypotheses: 5 degrees off counts, 15 does not; 1 cm off the line counts,
3 cm does not; axis sign and position along the axis do not matter; types must agree."""
from __future__ import annotations

import numpy as np
import pytest

from perception.belief.coverage import (
    CoverageConfig,
    TrueJoint,
    axis_angle_deg,
    joint_matches,
    link_coverage,
    point_line_distance,
)
from perception.belief.particles import FIXED, PRISMATIC, REVOLUTE, KinematicBelief

HINGE = TrueJoint("door", "j0", "revolute", np.array([0.0, 0.0, 1.0]), np.array([0.1, 0.2, 0.7]), 5)
SLIDE = TrueJoint("drawer", "j1", "prismatic", np.array([-1.0, 0.0, 0.0]), np.array([0.0, 0.0, 0.6]), 6)


def tilted(axis: np.ndarray, degrees: float) -> np.ndarray:
    """``axis`` rotated by ``degrees`` toward a perpendicular."""
    perp = np.cross(axis, [1.0, 0.0, 0.0] if abs(axis[0]) < 0.9 else [0.0, 1.0, 0.0])
    perp /= np.linalg.norm(perp)
    a = np.deg2rad(degrees)
    return np.cos(a) * axis + np.sin(a) * perp


@pytest.mark.parametrize("degrees,expected", [(0.0, True), (5.0, True), (9.9, True), (15.0, False), (90.0, False)])
def test_axis_tolerance_is_ten_degrees(degrees, expected):
    assert joint_matches(REVOLUTE, tilted(HINGE.axis, degrees), HINGE.origin, HINGE) == expected
    assert joint_matches(PRISMATIC, tilted(SLIDE.axis, degrees), SLIDE.origin, SLIDE) == expected


def test_axis_sign_does_not_matter():
    assert joint_matches(REVOLUTE, -tilted(HINGE.axis, 5.0), HINGE.origin, HINGE)
    assert joint_matches(PRISMATIC, -SLIDE.axis, SLIDE.origin, SLIDE)
    assert axis_angle_deg(np.array([1.0, 0, 0]), np.array([-1.0, 0, 0])) == pytest.approx(0.0)


@pytest.mark.parametrize("offset,expected", [(0.0, True), (0.01, True), (0.019, True), (0.03, False)])
def test_revolute_origin_within_two_centimetres_of_the_line(offset, expected):
    origin = HINGE.origin + [offset, 0.0, 0.0]
    assert joint_matches(REVOLUTE, HINGE.axis, origin, HINGE) == expected


def test_origin_anywhere_along_the_axis_line_matches():
    assert joint_matches(REVOLUTE, HINGE.axis, HINGE.origin + 0.5 * HINGE.axis + [0.01, 0, 0], HINGE)
    assert point_line_distance(HINGE.origin, HINGE.origin + [0, 0.03, 0.4], HINGE.axis) == pytest.approx(0.03)


def test_prismatic_origin_is_not_compared():
    assert joint_matches(PRISMATIC, SLIDE.axis, SLIDE.origin + [0.3, 0.3, 0.3], SLIDE)


def test_types_must_agree():
    assert not joint_matches(PRISMATIC, HINGE.axis, HINGE.origin, HINGE)
    assert not joint_matches(FIXED, HINGE.axis, HINGE.origin, HINGE)
    assert not joint_matches(REVOLUTE, SLIDE.axis, SLIDE.origin, SLIDE)
    continuous = TrueJoint("knob", "j2", "continuous", HINGE.axis, HINGE.origin, 7)
    assert joint_matches(REVOLUTE, HINGE.axis, HINGE.origin, continuous)


def test_tolerances_are_configurable():
    loose = CoverageConfig(angle_deg=20.0, origin_distance=0.05)
    assert joint_matches(REVOLUTE, tilted(HINGE.axis, 15.0), HINGE.origin + [0.03, 0, 0], HINGE, loose)


def test_vectorised_over_particles_and_links():
    types = np.array([[REVOLUTE, PRISMATIC], [REVOLUTE, REVOLUTE]])
    axes = np.stack([np.stack([tilted(HINGE.axis, 5.0), HINGE.axis]), np.stack([tilted(HINGE.axis, 15.0),
                                                                                  HINGE.axis])])
    origins = np.broadcast_to(HINGE.origin, (2, 2, 3)).copy()
    origins[1, 1] += [0.03, 0.0, 0.0]
    assert joint_matches(types, axes, origins, HINGE).tolist() == [[True, False], [False, False]]


def _belief(joint_type, axis, origin, segments, sources) -> KinematicBelief:
    m, k = np.shape(joint_type)
    points = np.arange(12, dtype=float).reshape(4, 3)
    zeros = np.zeros((m, k))
    return KinematicBelief(points, segments, np.zeros(k, int), joint_type, axis, origin, zeros, zeros + 1.0,
                           zeros, np.zeros(m), np.eye(3)[None], np.eye(4)[None], (4, 4),
                           {"joint_source": sources, "joint_source_names": ["detector", "geometry"]})


def test_link_coverage_needs_the_match_on_the_link_whose_segment_is_the_target():
    segments = np.array([[True, True, False, False], [False, False, True, True]])
    truth_mask = np.array([False, False, True, True])  # the target is candidate 1
    good, bad = HINGE.axis, tilted(HINGE.axis, 40.0)
    on_wrong_link = _belief([[REVOLUTE, REVOLUTE]], [[good, bad]], [[HINGE.origin, HINGE.origin]], segments, [[0, 0]])
    result = link_coverage(on_wrong_link, HINGE, truth_mask)
    assert result["segment_found"] and result["best_iou"] == 1.0
    assert not result["covered"] and result["covered_any_segment"]
    on_target = _belief([[REVOLUTE, REVOLUTE], [REVOLUTE, REVOLUTE]], [[bad, bad], [bad, good]],
                        np.broadcast_to(HINGE.origin, (2, 2, 3)), segments, [[0, 0], [0, 1]])
    result = link_coverage(on_target, HINGE, truth_mask)
    assert result["covered"] and result["matching_fraction"] == 0.5
    assert result["covered_by"] == {"detector": False, "geometry": True}


def test_link_coverage_without_a_matching_segment_is_not_covered():
    segments = np.array([[True, True, True, False]])
    truth_mask = np.array([False, False, False, True])  # IoU 0 with the only candidate
    belief = _belief([[REVOLUTE]], [[HINGE.axis]], [[HINGE.origin]], segments, [[1]])
    result = link_coverage(belief, HINGE, truth_mask)
    assert not result["segment_found"] and not result["covered"] and result["covered_any_segment"]
