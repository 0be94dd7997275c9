"""The handle split of candidate links (``perception.belief.handles``) on synthetic fronts."""
from dataclasses import replace

import numpy as np
import pytest

from perception.belief.association import CandidateLinks
from perception.belief.cloud import ObservedCloud
from perception.belief.config import BeliefConfig
from perception.belief.handles import cut_heights, split_by_handles

VIEWER = np.array([-2.0, 0.0, 0.6])


def _front(handles: list[tuple[float, float, float, float]]) -> tuple[ObservedCloud, CandidateLinks]:
    """A 0.6 m wide, 1 m tall front in the plane x = 0 facing -x (the viewer), 1 cm grid, plus box handles
    (y centre, z centre, width, height) 3 cm in front of it; one candidate link holding every point."""
    y, z = np.meshgrid(np.arange(-0.3, 0.3001, 0.01), np.arange(0.0, 1.0001, 0.01))
    face = np.c_[np.zeros(y.size), y.ravel(), z.ravel()]
    parts, normals = [face], [np.tile([-1.0, 0.0, 0.0], (len(face), 1))]
    for yc, zc, w, h in handles:
        hy, hz = np.meshgrid(np.arange(yc - w / 2, yc + w / 2 + 1e-9, 0.01), np.arange(zc - h / 2, zc + h / 2 + 1e-9, 0.01))
        bar = np.c_[np.full(hy.size, -0.03), hy.ravel(), hz.ravel()]
        parts.append(bar)
        normals.append(np.tile([-1.0, 0.0, 0.0], (len(bar), 1)))
    points, normals = np.concatenate(parts), np.concatenate(normals)
    n = len(points)
    cloud = ObservedCloud(points, normals, np.full((1, 2, 2), -1), np.ones((1, n), bool), VIEWER[None],
                          np.zeros(n, np.int32), ())
    links = CandidateLinks(np.ones((1, n), bool), np.array([1]), (("a detection",),), {"links": 1})
    return cloud, links


def test_handles_at_two_heights_cut_the_front_between_them():
    cloud, links = _front([(0.2, 0.3, 0.02, 0.12), (0.0, 0.8, 0.15, 0.02)])  # a door's bar, a drawer's pull
    out = split_by_handles(cloud, links, BeliefConfig())
    assert out.num_links == 2 and out.stats["handle_splits"] == 1
    assert (out.segments.sum(axis=0) == 1).all(), "the pieces partition the segment"
    low, high = (cloud.points[s, 2] for s in out.segments)
    assert low.max() < 0.56 and high.min() > 0.54, "cut at the mid-height 0.55"
    assert out.labels.tolist() == [1, 1] and out.detections == ((), ()), "pieces: no detections of their own"


def test_pieces_draw_joints_from_geometry_with_types_even():
    """A piece has no detections: every particle's joint is a geometric proposal, half of them prismatic."""
    from perception.belief.particles import PRISMATIC
    from perception.belief.sampling import sample_particles

    cloud, links = _front([(0.2, 0.3, 0.02, 0.12), (0.0, 0.8, 0.15, 0.02)])
    out = split_by_handles(cloud, links, BeliefConfig())
    belief = sample_particles(cloud, out, BeliefConfig(num_particles=200), np.random.default_rng(0),
                              np.eye(3)[None], np.eye(4)[None], (2, 2))
    assert (np.asarray(belief.meta["joint_source"]) == 1).all()
    assert (belief.joint_type == PRISMATIC).mean(axis=0) == pytest.approx([0.5, 0.5], abs=0.01)


def test_no_cut_for_one_row_of_handles_or_when_off():
    cloud, links = _front([(-0.15, 0.8, 0.08, 0.02), (0.15, 0.82, 0.08, 0.02)])  # a wide drawer's pair
    assert split_by_handles(cloud, links, BeliefConfig()) is links
    cloud, links = _front([(0.2, 0.3, 0.02, 0.12), (0.0, 0.8, 0.15, 0.02)])
    assert split_by_handles(cloud, links, BeliefConfig(split_by_handles=False)) is links


def test_large_protrusions_and_rim_points_are_not_handles():
    cloud, links = _front([(0.0, 0.3, 0.4, 0.1), (0.0, 0.8, 0.15, 0.02)])  # a 40 cm ledge is no handle
    assert split_by_handles(cloud, links, BeliefConfig()) is links
    cloud, links = _front([(0.0, 0.3, 0.0, 0.0), (0.0, 0.8, 0.15, 0.02)])  # 1 point: under handle_min_points
    assert split_by_handles(cloud, links, BeliefConfig()) is links
    assert split_by_handles(cloud, links, BeliefConfig(handle_min_points=1)).num_links == 2


def test_cut_heights_groups_rows():
    assert cut_heights(np.array([0.3, 0.35, 0.8]), 0.1).tolist() == pytest.approx([0.575])
    assert cut_heights(np.array([0.2, 0.5, 0.8]), 0.1).tolist() == pytest.approx([0.35, 0.65])
    assert cut_heights(np.array([0.5]), 0.1).size == 0


def test_config_checks():
    with pytest.raises(ValueError, match="handle_offset"):
        BeliefConfig(handle_offset=(0.05, 0.01))
    with pytest.raises(ValueError, match="split_min_gap"):
        replace(BeliefConfig(), split_min_gap=0.0)
