"""Split a candidate link whose front carries handles at different heights into one link per row of handles.

At the detector's 128 px a closed drawer stacked on a door (or on another drawer) is one flat front: the
gap between them is a few millimetres, under a pixel, and the detector's mask covers both. What the fused
cloud does show is the handles, small clusters of points standing 1-7 cm off the front. A movable front has
one handle (or one row of them), so handle clusters at clearly different heights mark fronts stacked
one above the other; the segment is cut at the mid-heights between them. Fronts side by side are not cut:
two handles at one height are as often one wide drawer's pair. Vertical faces only (world z up), metres.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from perception.belief.association import CandidateLinks
from perception.belief.cloud import ObservedCloud
from perception.belief.config import BeliefConfig
from perception.belief.proposals import face_frame


def handle_heights(points: np.ndarray, normals: np.ndarray, viewer: np.ndarray, config: BeliefConfig) -> np.ndarray:
    """Sorted world heights (metres) of the handle clusters on the vertical front of ``points`` (P, 3) with
    ``normals`` (P, 3), seen from ``viewer`` (3,); empty where the front is horizontal or has none.

    A handle point lies ``config.handle_offset`` in front of the face plane and inside the face's
    rectangle shrunk to ``config.handle_inside``; a cluster (points within ``handle_radius`` of each other)
    counts with at least ``handle_min_points`` points and at most ``handle_max_extent`` across in u and v.
    """
    face = face_frame(points, normals, viewer, True, 1.0)
    if abs(face.normal[2]) > 0.5:
        return np.zeros(0)
    rel = np.asarray(points, np.float64) - face.center
    pn, pu, pv = rel @ face.normal, rel @ face.u, rel @ face.v
    lo, hi = config.handle_offset
    inside = ((np.abs(pu) <= config.handle_inside * face.u_range[1])
              & (np.abs(pv) <= config.handle_inside * face.v_range[1]))
    keep = np.nonzero(inside & (pn > lo) & (pn < hi))[0]
    if len(keep) < config.handle_min_points:
        return np.zeros(0)
    pairs = cKDTree(points[keep]).query_pairs(config.handle_radius, output_type="ndarray")
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(len(keep), len(keep)))
    count, label = connected_components(graph, directed=False)
    heights = []
    for c in range(count):
        members = keep[label == c]
        if len(members) < config.handle_min_points:
            continue
        if np.ptp(pu[members]) > config.handle_max_extent or np.ptp(pv[members]) > config.handle_max_extent:
            continue
        heights.append(float(np.median(points[members, 2])))
    return np.sort(np.array(heights))


def cut_heights(heights: np.ndarray, min_gap: float) -> np.ndarray:
    """World heights at which to cut a front with handles at sorted ``heights``: the midpoints between
    consecutive rows of handles at least ``min_gap`` apart (handles closer than that are one row)."""
    rows: list[list[float]] = []
    for h in heights:
        if rows and h - rows[-1][-1] < min_gap:
            rows[-1].append(float(h))
        else:
            rows.append([float(h)])
    return np.array([(rows[i][-1] + rows[i + 1][0]) / 2 for i in range(len(rows) - 1)])


def split_by_handles(cloud: ObservedCloud, links: CandidateLinks, config: BeliefConfig) -> CandidateLinks:
    """``links`` with every segment whose front has rows of handles ``split_min_gap`` apart cut into one
    segment per row (module docstring). The pieces keep the link's label but no detections (those saw the
    whole front, so their joints and types are not the piece's: ``sampling`` draws its joints from geometry);
    a piece with fewer than ``min_segment_points`` points joins its neighbour. Unchanged where
    ``config.split_by_handles`` is off or no front qualifies."""
    if not config.split_by_handles:
        return links
    segments, labels, detections, splits = [], [], [], 0
    for k, segment in enumerate(links.segments):
        idx = np.nonzero(segment)[0]
        viewer = cloud.camera_centers[np.argmax(cloud.visible[:, idx].sum(axis=1))]
        cuts = cut_heights(handle_heights(cloud.points[idx], cloud.normals[idx], viewer, config),
                           config.split_min_gap) if len(idx) >= 2 * config.min_segment_points else np.zeros(0)
        pieces = _pieces(idx, cloud.points[idx, 2], cuts, config.min_segment_points)
        splits += len(pieces) - 1
        for piece in pieces:
            mask = np.zeros(cloud.num_points, bool)
            mask[piece] = True
            segments.append(mask)
            labels.append(links.labels[k])
            detections.append(links.detections[k] if len(pieces) == 1 else ())
    if not splits:
        return links
    stats = dict(links.stats, links=len(segments), handle_splits=splits)
    return replace(links, segments=np.stack(segments), labels=np.array(labels), detections=tuple(detections),
                   stats=stats)


def _pieces(idx: np.ndarray, z: np.ndarray, cuts: np.ndarray, min_points: int) -> list[np.ndarray]:
    """``idx`` split at the heights ``cuts`` (ascending), bottom first; small pieces merged into the next."""
    band = np.searchsorted(cuts, z)
    pieces = [idx[band == b] for b in range(len(cuts) + 1)]
    merged: list[np.ndarray] = []
    for piece in pieces:
        if merged and len(merged[-1]) < min_points:
            merged[-1] = np.concatenate([merged[-1], piece])
        else:
            merged.append(piece)
    if len(merged) > 1 and len(merged[-1]) < min_points:
        merged[-2] = np.concatenate([merged[-2], merged.pop()])
    return [np.sort(p) for p in merged if len(p)]
