"""Detections lifted onto the fused cloud and associated across views and samples into candidate links.

A detection's mask selects pixels; their fused points are the detection's point set. Detections are taken
in descending score and greedily joined to the candidate link whose *core* (cells that at least
``segment_vote`` of its detections cover, counted over the detections whose views see the cell) overlaps
them best, restricted to what the detection's view sees, so a part seen from two sides still associates.
Overlap is measured on cells of ``association_voxel`` (coarser than a pixel's footprint): two views'
pixels of one surface land in the same cells but seldom in the same fine voxels. Segments are then
decided per fused point.
Joint parameters are moved from each view's OpenCV camera frame into the world frame here.
"""
from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np

from perception.belief.cloud import ObservedCloud
from perception.belief.config import BeliefConfig, BeliefError

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class LiftedDetection:
    """One detector sample's detection on the fused cloud; joint parameters in the world frame.

    points: (P,) sorted int64 fused point indices. label: category index (0 drawer, 1 door, 2 lid).
    motion_type: the sample's noisy type (``MOTION_TYPES`` index). type_probs: (3,) the model's probabilities.
    axis: (3,) unit world direction; origin: (3,) world point, metres.
    """

    view: int
    sample: int
    score: float
    label: int
    motion_type: int
    type_probs: np.ndarray
    axis: np.ndarray
    origin: np.ndarray
    points: np.ndarray


@dataclass(frozen=True)
class CandidateLinks:
    """K candidate movable links: (K, N) exclusive bool ``segments`` over the fused cloud, (K,) majority
    ``labels``, and per link its associated detections (best score first; none for a piece of a link that
    ``handles.split_by_handles`` cut)."""

    segments: np.ndarray
    labels: np.ndarray
    detections: tuple[tuple[LiftedDetection, ...], ...]
    stats: dict = field(default_factory=dict)

    @property
    def num_links(self) -> int:
        return len(self.segments)


def lift_detections(cloud: ObservedCloud, samples: list[list[dict]], extrinsics: np.ndarray,
                    config: BeliefConfig) -> list[LiftedDetection]:
    """Every detection of ``samples[v][s]`` (``Predictor.predict`` output, camera frame) with at least
    ``min_detection_points`` fused points, joint parameters moved to the world frame."""
    out = []
    for v, per_view in enumerate(samples):
        rot, trans = extrinsics[v][:3, :3], extrinsics[v][:3, 3]
        for s, det in enumerate(per_view):
            for i in range(len(det["scores"])):
                idx = cloud.pixel_index[v][det["masks"][i]]
                idx = np.unique(idx[idx >= 0])
                if len(idx) < config.min_detection_points:
                    continue
                axis = rot.T @ np.asarray(det["axis"][i], np.float64)
                out.append(LiftedDetection(
                    view=v, sample=s, score=float(det["scores"][i]), label=int(det["labels"][i]) - 1,
                    motion_type=int(det["motion_type"][i]), type_probs=np.asarray(det["type_probs"][i], np.float64),
                    axis=axis / max(np.linalg.norm(axis), 1e-12),
                    origin=rot.T @ (np.asarray(det["origin"][i], np.float64) - trans), points=idx))
    return out


def _fraction(votes: np.ndarray, seen: np.ndarray) -> np.ndarray:
    return np.divide(votes, seen, out=np.zeros_like(votes), where=seen > 0)


class _Cluster:
    """Vote counts of one candidate link over the N fused points and over the C association cells."""

    def __init__(self, num_points: int, num_cells: int):
        self.votes, self.seen = np.zeros(num_points), np.zeros(num_points)  # seen: member detections whose view sees it
        self.cell_votes, self.cell_seen = np.zeros(num_cells), np.zeros(num_cells)
        self.members: list[LiftedDetection] = []

    def add(self, det: LiftedDetection, cells: np.ndarray, visible: np.ndarray, visible_cells: np.ndarray) -> None:
        self.votes[det.points] += 1
        self.seen += visible
        self.cell_votes[cells] += 1
        self.cell_seen += visible_cells
        self.members.append(det)

    def fraction(self) -> np.ndarray:
        return _fraction(self.votes, self.seen)

    def core(self, vote: float) -> np.ndarray:
        return _fraction(self.cell_votes, self.cell_seen) >= vote


def associate(cloud: ObservedCloud, detections: list[LiftedDetection], config: BeliefConfig,
              raw_count: int | None = None) -> CandidateLinks:
    """Group ``detections`` into candidate links (``CandidateLinks``), most supported first.

    Raises ``BeliefError`` when no detection (or no candidate link surviving the support and size filters)
    remains: the stage does not invent links from geometry alone. ``raw_count``: detections before lifting
    (for the message).
    """
    if not detections:
        before = "" if raw_count is None else f"of the {raw_count} detections, "
        raise BeliefError(f"{before}no detection covers min_detection_points={config.min_detection_points} points of "
                          "the observed cloud (masks off the object, or on the removed table): check the detector "
                          "checkpoint and that the object is in view")
    _, cell_of = np.unique(np.floor(cloud.points / config.association_voxel).astype(np.int64), axis=0,
                           return_inverse=True)
    cell_of = cell_of.reshape(-1)
    num_cells = int(cell_of.max()) + 1
    visible_cells = np.zeros((len(cloud.visible), num_cells), bool)
    for v, vis in enumerate(cloud.visible):
        visible_cells[v, cell_of[vis]] = True
    clusters: list[_Cluster] = []
    for det in sorted(detections, key=lambda d: -d.score):
        cells = np.unique(cell_of[det.points])
        mine = np.zeros(num_cells, bool)
        mine[cells] = True
        best, best_iou = None, config.association_iou
        for c in clusters:
            core = c.core(config.segment_vote) & visible_cells[det.view]
            union = np.count_nonzero(core | mine)
            iou = np.count_nonzero(core & mine) / union if union else 0.0
            if iou >= best_iou:
                best, best_iou = c, iou
        if best is None:
            best = _Cluster(cloud.num_points, num_cells)
            clusters.append(best)
        best.add(det, cells, cloud.visible[det.view], visible_cells[det.view])
    need = max(1.0, config.min_link_detections * config.n_samples)
    kept = [c for c in clusters if len(c.members) >= need]
    if not kept:
        raise BeliefError(f"{len(detections)} detections formed {len(clusters)} candidate links, none with the "
                          f"{need:g} detections min_link_detections * n_samples asks for")
    fractions = np.stack([c.fraction() for c in kept])
    best_link = fractions.argmax(axis=0)
    assigned = fractions.max(axis=0) >= config.segment_vote
    segments = (best_link[None, :] == np.arange(len(kept))[:, None]) & assigned[None, :]
    sizes = segments.sum(axis=1)
    order = [i for i in sorted(range(len(kept)), key=lambda i: -sum(d.score for d in kept[i].members))
             if sizes[i] >= config.min_segment_points]
    if not order:
        raise BeliefError(f"every candidate link has fewer than min_segment_points={config.min_segment_points} "
                          f"points of its own (segment sizes {sizes.tolist()})")
    labels = np.array([np.bincount([d.label for d in kept[i].members], minlength=3).argmax() for i in order])
    stats = {"detections": len(detections), "clusters": len(clusters), "links": len(order),
             "dropped_small_support": len(clusters) - len(kept), "dropped_small_segment": len(kept) - len(order)}
    log.info("associated %d detections into %d candidate links (%d clusters)", len(detections), len(order),
             len(clusters))
    return CandidateLinks(segments[order], labels, tuple(tuple(kept[i].members) for i in order), stats)
