"""What a set of particles predicts the camera sees, in the shape that makes many particles cheap.

Particles of a kinematic-model belief share most of their geometry: the same static body, the same few
link point segments, and differ only in where each segment is placed (joint type, axis, amount). A
``PredictedScene`` therefore stores each distinct point segment once, in its own frame, and per particle a
few (segment, rigid transform) placements. Particle ``p``'s predicted cloud is the union over its slots
``l`` with ``segment_index[p, l] >= 0`` of ``transforms[p, l] @ segments[segment_index[p, l]]``.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from perception.observation.hierarchy import DEFAULT_VOXELS, PointHierarchy, build_hierarchy


@dataclass(frozen=True)
class PredictedScene:
    """Per-particle predicted point clouds as placements of shared segments.

    segments: tuple of (N_k, 3) float64 point sets, each in its own frame, metres (non-empty).
    segment_index: (P, L) int64, the segment in slot ``l`` of particle ``p``; -1 leaves the slot empty.
    transforms: (P, L, 4, 4) float64, world_T_segment of each slot (rigid; ignored for empty slots).
    """

    segments: tuple[np.ndarray, ...]
    segment_index: np.ndarray
    transforms: np.ndarray
    voxels: tuple[float, ...] = DEFAULT_VOXELS
    """Voxel edges (metres, coarsest first) of the bounding hierarchies built over each segment."""
    hierarchies: tuple[PointHierarchy, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        segments = tuple(np.ascontiguousarray(s, dtype=np.float64).reshape(-1, 3) for s in self.segments)
        index = np.asarray(self.segment_index, dtype=np.int64)
        transforms = np.asarray(self.transforms, dtype=np.float64)
        if index.ndim != 2:
            raise ValueError(f"PredictedScene: segment_index has shape {index.shape}, expected (P, L)")
        if transforms.shape != index.shape + (4, 4):
            raise ValueError(f"PredictedScene: transforms has shape {transforms.shape}, expected {index.shape + (4, 4)}")
        if index.size and (index.max() >= len(segments) or index.min() < -1):
            raise ValueError(f"PredictedScene: segment_index values must be in [-1, {len(segments) - 1}]")
        for k, seg in enumerate(segments):
            if len(seg) == 0:
                raise ValueError(f"PredictedScene: segment {k} is empty (drop it and mark its slots -1)")
        empty = np.nonzero((index < 0).all(axis=1))[0]
        if len(empty):
            raise ValueError(f"PredictedScene: particles {empty[:10].tolist()} predict no points at all")
        object.__setattr__(self, "segments", segments)
        object.__setattr__(self, "segment_index", index)
        object.__setattr__(self, "transforms", transforms)
        object.__setattr__(self, "hierarchies", tuple(build_hierarchy(s, self.voxels) for s in segments))

    @property
    def num_particles(self) -> int:
        return self.segment_index.shape[0]

    def particle_cloud(self, p: int) -> np.ndarray:
        """(N, 3) float64 world-frame predicted cloud of particle ``p`` (materialised; for checks and plots)."""
        parts = [self.segments[k] @ t[:3, :3].T + t[:3, 3]
                 for k, t in zip(self.segment_index[p], self.transforms[p]) if k >= 0]
        return np.concatenate(parts, axis=0)

    def instances(self, decimals: int = 12) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Distinct placements, so a segment placed identically in many particles is processed once.

        Returns ``inst_segment`` (I,) int, ``inst_transform`` (I, 4, 4) and ``slot_instance`` (P, L) int
        (index into the instances; I, one past the last, for an empty slot). Transforms equal to
        ``decimals`` places count as the same placement.
        """
        index, transforms = self.segment_index, self.transforms
        keys = np.concatenate([index[..., None].astype(np.float64),
                               np.round(transforms[..., :3, :].reshape(index.shape + (12,)), decimals)], axis=-1)
        flat = keys.reshape(-1, 13)
        filled = flat[:, 0] >= 0
        unique, inverse = np.unique(flat[filled], axis=0, return_inverse=True)
        slot_instance = np.full(flat.shape[0], len(unique), dtype=np.int64)
        slot_instance[filled] = inverse.reshape(-1)
        first = np.zeros(len(unique), dtype=np.int64)
        first[inverse.reshape(-1)[::-1]] = np.nonzero(filled)[0][::-1]
        inst_transform = transforms.reshape(-1, 4, 4)[first]
        return unique[:, 0].astype(np.int64), inst_transform, slot_instance.reshape(index.shape)


def static_and_links_scene(static_points: np.ndarray | None, link_segments: tuple[np.ndarray, ...],
                           particle_links: np.ndarray, link_transforms: np.ndarray,
                           voxels: tuple[float, ...] = DEFAULT_VOXELS) -> PredictedScene:
    """The common kinematic-belief case: one static body shared by every particle plus moved links.

    static_points: (S, 3) world-frame points every particle predicts unchanged, or None.
    link_segments: distinct link point segments, each (N_k, 3) in its link frame.
    particle_links: (P, L) int, which segment each particle places in slot ``l`` (-1 for none).
    link_transforms: (P, L, 4, 4) world_T_link placements.
    """
    particle_links = np.asarray(particle_links, dtype=np.int64)
    link_transforms = np.asarray(link_transforms, dtype=np.float64)
    if static_points is None or len(static_points) == 0:
        return PredictedScene(tuple(link_segments), particle_links, link_transforms, voxels)
    num = particle_links.shape[0]
    index = np.concatenate([np.zeros((num, 1), np.int64), np.where(particle_links >= 0, particle_links + 1, -1)], axis=1)
    transforms = np.concatenate([np.broadcast_to(np.eye(4), (num, 1, 4, 4)), link_transforms], axis=1)
    return PredictedScene((np.asarray(static_points),) + tuple(link_segments), index, transforms, voxels)
