"""M particles over the candidate links: per particle and link, a joint from a detection or from geometry.

For each particle and candidate link independently: with probability ``1 - geometric_fraction`` the joint
is one of the link's associated detections (drawn in proportion to score; its noisy sampled motion type,
its world-frame axis and origin), otherwise one of the segment's five geometric proposals
(``proposals.geometric_proposals``), drawn with weight ``geometric_type_uniform`` uniformly and the rest in
proportion to the link's mean detected type probabilities (systematically, so each proposal gets its share),
a revolute edge shifted across the face by N(0, ``edge_jitter``). Axes are oriented so positive motion opens the
part toward the viewer; prismatic origins are the segment centroid; limits come from the config; every
joint is observed closed (current = lower = 0). A link without detections of its own (a piece of a link
cut by ``handles.split_by_handles``: the detections saw the whole front) takes every joint from geometry,
prismatic and revolute equally likely. Weights are uniform. World frame, metres, radians.
"""
from __future__ import annotations

import numpy as np

from perception.belief.association import CandidateLinks
from perception.belief.cloud import ObservedCloud
from perception.belief.config import BeliefConfig
from perception.belief.particles import PRISMATIC, REVOLUTE, KinematicBelief
from perception.belief.proposals import geometric_proposals, orient_toward_viewer

SOURCES = ("detector", "geometry")
"""Index order of ``meta["joint_source"]``: where each particle's joint of each link came from."""


def _viewer_of(cloud: ObservedCloud, segment: np.ndarray) -> np.ndarray:
    """(3,) mean camera centre of the views that see ``segment``, weighted by how much of it each sees."""
    seen = cloud.visible[:, segment].sum(axis=1).astype(np.float64)
    if seen.sum() == 0:
        seen = np.ones(len(cloud.camera_centers))
    return (seen[:, None] * cloud.camera_centers).sum(axis=0) / seen.sum()


def _prismatic_upper(points: np.ndarray, axis: np.ndarray, config: BeliefConfig) -> float:
    extent = float(np.ptp(points @ axis))
    if extent < 2 * config.voxel:
        return config.prismatic_upper_default
    return config.prismatic_travel_fraction * extent


def _geometric_weights(links: CandidateLinks, k: int, config: BeliefConfig) -> np.ndarray:
    """(5,) probabilities of the five geometric proposals of link ``k`` (types equally likely without detections)."""
    if not links.detections[k]:
        return np.r_[0.5, np.full(4, 0.125)]
    probs = np.mean([d.type_probs for d in links.detections[k]], axis=0)
    movable = probs[PRISMATIC] + probs[REVOLUTE]
    informed = np.r_[probs[PRISMATIC], np.full(4, probs[REVOLUTE] / 4)] / max(movable, 1e-12)
    return config.geometric_type_uniform / 5 + (1 - config.geometric_type_uniform) * informed


def _systematic(weights: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    """(n,) indices into ``weights`` by systematic sampling, shuffled: each index appears floor or ceil of
    n * weight times, so with a few dozen geometric draws no proposal goes missing by chance."""
    cumulative = np.cumsum(weights / weights.sum())
    picks = np.searchsorted(cumulative, (rng.random() + np.arange(n)) / n, side="right")
    return rng.permutation(np.minimum(picks, len(weights) - 1))


def sample_particles(cloud: ObservedCloud, links: CandidateLinks, config: BeliefConfig, rng: np.random.Generator,
                     intrinsics: np.ndarray, extrinsics: np.ndarray, image_size: tuple[int, int],
                     meta: dict | None = None) -> KinematicBelief:
    """A ``KinematicBelief`` of ``config.num_particles`` particles over ``links`` (module docstring).

    intrinsics (V, 3, 3) / extrinsics (V, 4, 4) world -> OpenCV camera / image_size (H, W) of the views.
    ``meta`` gains ``joint_source`` ((M, K) indices into ``SOURCES``).
    """
    m, k_links = config.num_particles, links.num_links
    joint_type = np.zeros((m, k_links), np.int64)
    axis, origin = np.zeros((m, k_links, 3)), np.zeros((m, k_links, 3))
    upper = np.zeros((m, k_links))
    source = np.zeros((m, k_links), np.int64)
    for k in range(k_links):
        seg = cloud.points[links.segments[k]]
        centroid = seg.mean(axis=0)
        viewer = _viewer_of(cloud, links.segments[k])
        g_types, g_axes, g_origins, g_across = geometric_proposals(
            seg, cloud.normals[links.segments[k]], viewer, config.gravity_aligned, config.edge_percentile)
        g_weights = _geometric_weights(links, k, config)
        dets = links.detections[k]
        scores = np.array([d.score for d in dets])
        use_geometry = rng.random(m) < config.geometric_fraction if dets else np.ones(m, bool)
        pick_geometry = np.zeros(m, np.int64)
        pick_geometry[use_geometry] = _systematic(g_weights, int(use_geometry.sum()), rng)
        pick_detection = rng.choice(len(dets), size=m, p=scores / scores.sum()) if dets else np.zeros(m, np.int64)
        edge_shift = rng.normal(0.0, config.edge_jitter, size=m)
        for p in range(m):
            if use_geometry[p]:
                j = pick_geometry[p]
                t, a, o = g_types[j], g_axes[j], g_origins[j] + edge_shift[p] * g_across[j]
            else:
                det = dets[pick_detection[p]]
                t = det.motion_type
                o = centroid if t != REVOLUTE else det.origin
                a = orient_toward_viewer(t, det.axis, o, centroid, cloud.camera_centers[det.view])
            joint_type[p, k], axis[p, k], origin[p, k], source[p, k] = t, a, o, int(use_geometry[p])
            # A fixed joint keeps the detection's axis (the file needs one) and limits [0, 0].
            upper[p, k] = (_prismatic_upper(cloud.points, a, config) if t == PRISMATIC
                           else config.revolute_upper if t == REVOLUTE else 0.0)
    zeros = np.zeros((m, k_links))
    meta = dict(meta or {})
    meta["joint_source"] = source.tolist()
    meta["joint_source_names"] = list(SOURCES)
    return KinematicBelief(cloud.points, links.segments, links.labels, joint_type, axis, origin, zeros, upper,
                           zeros.copy(), np.zeros(m), intrinsics, extrinsics, image_size, meta)
