"""The belief stage's one frozen config: cloud fusion, detection association, particle sampling.

The detector's own noise model (input noise, class and joint perturbations) is ``perception.detector.config
.NoiseConfig``; this dataclass holds everything else. Defaults live here only; ``pipeline/belief.py`` derives
its Hydra schema from it. Units: metres, radians unless a name says degrees.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np


class BeliefError(ValueError):
    """The belief stage cannot build a belief from its input; the message names what is wrong."""


@dataclass(frozen=True)
class BeliefConfig:
    """Every parameter of building a ``KinematicBelief`` from RGB-D views and detector samples."""

    # --- observed cloud ------------------------------------------------------------------------------
    voxel: float = 0.01
    """Voxel edge of the fused cloud, metres (one point per occupied voxel, the mean of its pixels)."""
    max_depth: float = 5.0
    """Pixels farther than this from the camera are dropped, metres (the floor out to the horizon)."""
    normal_radius: float = 0.03
    """Neighbourhood radius of the normals that find horizontal surfaces, metres."""
    support_normal_deg: float = 15.0
    """A point belongs to a horizontal surface when its normal is within this of world z, degrees."""
    support_min_points: int = 30
    """Fewest horizontal points (after voxelisation) at one height for a surface to count."""
    support_margin: float = 0.01
    """Points up to this high above a support plane are removed with it, metres."""
    support_overhang: float = 0.2
    """A horizontal surface is a support (floor, table), not part of the object, when at least this fraction
    of its points lies outside the xy bounds of everything above it (a table overhangs the object; a shelf
    board or the object's top does not)."""
    # --- detections ----------------------------------------------------------------------------------
    n_samples: int = 4
    """Noisy detector passes per view (``Predictor.predict``'s ``n_samples``)."""
    min_detection_points: int = 10
    """A detection whose mask covers fewer fused points is dropped."""
    association_voxel: float = 0.03
    """Cell edge on which detections are compared for association, metres: coarser than a pixel's footprint
    (~1.5 cm at 1.7 m with the 128 px, 60 degree head camera), so two views' pixels of one surface share
    cells, while they seldom share ``voxel``-sized voxels."""
    association_iou: float = 0.4
    """A detection joins a candidate link when the IoU of its cells with the link's core cells (those the
    detection's view sees) is at least this; otherwise it starts a new candidate."""
    segment_vote: float = 0.5
    """A point belongs to a candidate link when at least this fraction of the link's detections from views
    that see the point cover it (each point goes to its best-voted link only)."""
    min_link_detections: float = 0.5
    """A candidate link needs at least ``max(1, this * n_samples)`` detections (spurious one-off masks fall out)."""
    min_segment_points: int = 20
    """A candidate link whose segment keeps fewer fused points is dropped."""
    # --- handle split (``perception.belief.handles``) ---------------------------------------------------
    split_by_handles: bool = True
    """Cut a candidate link whose vertical front has rows of handles at different heights into one link per
    row (a closed drawer over a door is one flat front at 128 px; its handles are not)."""
    handle_offset: tuple[float, float] = (0.012, 0.07)
    """Distances in front of the face plane of a handle's points, metres."""
    handle_inside: float = 0.97
    """Handle points lie inside the face's rectangle shrunk to this fraction (not its rim)."""
    handle_radius: float = 0.025
    """Handle points closer than this are one handle, metres."""
    handle_min_points: int = 5
    """Fewest fused points of a handle."""
    handle_max_extent: float = 0.3
    """Largest extent of a handle along either face edge, metres (larger protrusions are not handles)."""
    split_min_gap: float = 0.1
    """Handles at heights closer than this are one row, metres."""
    # --- particles -----------------------------------------------------------------------------------
    num_particles: int = 100
    """M, particles (complete kinematic-model hypotheses)."""
    geometric_fraction: float = 0.5
    """Per particle and link, the chance its joint is a geometric proposal of the segment rather than one of
    the link's detections (0: detector only; 1: geometry only, types from the detections' type votes)."""
    geometric_type_uniform: float = 0.5
    """Geometric proposals (1 prismatic along the face normal, 4 revolute about the face's edges) are drawn
    with this weight uniformly, the rest in proportion to the link's detected type probabilities."""
    gravity_aligned: bool = True
    """Snap a segment's face frame to gravity (vertical faces have vertical and horizontal edges)."""
    edge_percentile: float = 1.0
    """A face's edges are at this percentile (and 100 minus it) of its points along each edge direction."""
    edge_jitter: float = 0.015
    """Std of the shift of a revolute proposal's edge across the face, metres: a mask edge is uncertain by
    a pixel or two (~1.5 cm per pixel at 1.7 m with the 128 px, 60 degree head camera)."""
    prismatic_travel_fraction: float = 0.9
    """Prismatic upper limit = this times the observed object's extent along the axis (a drawer's depth)."""
    prismatic_upper_default: float = 0.3
    """Prismatic upper limit where that extent is under two voxels, metres."""
    revolute_upper: float = float(np.pi / 2)
    """Revolute upper limit, radians (lower limits are 0, the observed closed state)."""

    def __post_init__(self) -> None:
        positive = ("voxel", "association_voxel", "max_depth", "normal_radius", "support_margin", "revolute_upper",
                    "prismatic_travel_fraction", "prismatic_upper_default")
        for name in positive:
            if not getattr(self, name) > 0:
                raise ValueError(f"BeliefConfig.{name}={getattr(self, name)} must be > 0")
        for name in ("geometric_fraction", "geometric_type_uniform", "support_overhang", "association_iou",
                     "segment_vote", "min_link_detections"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"BeliefConfig.{name}={getattr(self, name)} must be in [0, 1]")
        for name in ("n_samples", "num_particles"):
            if getattr(self, name) < 1:
                raise ValueError(f"BeliefConfig.{name}={getattr(self, name)} must be >= 1")
        if not 0.0 <= self.handle_offset[0] < self.handle_offset[1]:
            raise ValueError(f"BeliefConfig.handle_offset={self.handle_offset} must be (lo, hi) with 0 <= lo < hi "
                             "(metres)")
        for name in ("handle_radius", "handle_max_extent", "split_min_gap", "handle_inside"):
            if not getattr(self, name) > 0:
                raise ValueError(f"BeliefConfig.{name}={getattr(self, name)} must be > 0")
        if self.handle_min_points < 1:
            raise ValueError(f"BeliefConfig.handle_min_points={self.handle_min_points} must be >= 1")
        if self.edge_jitter < 0:
            raise ValueError(f"BeliefConfig.edge_jitter={self.edge_jitter} must be >= 0 (metres)")
        if not 0.0 <= self.edge_percentile < 50.0:
            raise ValueError(f"BeliefConfig.edge_percentile={self.edge_percentile} must be in [0, 50)")

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)
