"""Coarse-to-fine nested subsets of a point set, used to bound nearest-neighbour distances.

For a rigid motion W, ``|W y - W p| = |y - p|``, so the distance from a moved point ``W y`` to any fixed set
is within ``|y - p|`` of the distance from its representative ``W p``. Distances exactly computed at a
coarse level therefore bound every finer point, and the exact Hausdorff search only queries the points whose
bound can still beat the current maximum. The bounds hold in any frame, so one hierarchy per point set is
built once and reused under every particle's transform.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

DEFAULT_VOXELS: tuple[float, ...] = (0.4, 0.2, 0.1, 0.05, 0.025)
"""Voxel edges (metres) of the coarse levels, coarsest first; the finest level is every point."""


@dataclass(frozen=True)
class PointHierarchy:
    """Nested levels of ``points``: level ``l`` holds ``indices[l]`` (into ``points``), coarsest first.

    ``parent[l]`` (len(indices[l]),) indexes level ``l - 1`` (``parent[0]`` is unused, all -1): the
    representative of the point's coarser voxel. ``radius[l]`` is the distance (metres) of each level-``l``
    point to that parent, 0 for a point that is its own parent (levels are nested). The last level is
    ``arange(N)``.
    """

    points: np.ndarray
    """(N, 3) float64, the set's own frame, metres."""
    tree: cKDTree
    """KD-tree over ``points`` (built once)."""
    indices: tuple[np.ndarray, ...]
    parent: tuple[np.ndarray, ...]
    radius: tuple[np.ndarray, ...]

    @property
    def num_levels(self) -> int:
        return len(self.indices)


def _voxel_keys(points: np.ndarray, voxel: float) -> np.ndarray:
    """(N,) int64 key of each point's voxel (21 bits per axis: exact for clouds under ~2 km at 1 mm)."""
    cells = np.floor(points / voxel).astype(np.int64) + (1 << 20)
    return (cells[:, 0] << 42) | (cells[:, 1] << 21) | cells[:, 2]


def build_hierarchy(points: np.ndarray, voxels: tuple[float, ...] = DEFAULT_VOXELS) -> PointHierarchy:
    """Build the levels of ``points`` (N, 3) metres: one representative per voxel for each edge in
    ``voxels`` (coarsest first, each level a subset of the next), then every point.

    A point's parent is the representative of its voxel one level up (not its nearest representative:
    that would need a KD-tree per level, and the bound only needs some nearby representative)."""
    points = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 3)
    if len(points) == 0:
        raise ValueError("build_hierarchy: the point set is empty (expected (N, 3) with N >= 1)")
    if any(b >= a for a, b in zip(voxels, voxels[1:])):
        raise ValueError(f"build_hierarchy: voxels {voxels} must be strictly decreasing (coarsest first)")
    levels, parents = [np.arange(len(points))], []
    for voxel in reversed(voxels):  # finest first, so that each level is a subset of the finer one
        fine = levels[0]
        _, first, inverse = np.unique(_voxel_keys(points[fine], voxel), return_index=True, return_inverse=True)
        order = np.argsort(first)  # keep representatives in point order
        rank = np.empty_like(order)
        rank[order] = np.arange(len(order))
        levels.insert(0, fine[first[order]])
        parents.insert(0, rank[inverse.reshape(-1)])
    parents.insert(0, np.full(len(levels[0]), -1))
    radii = [np.zeros(len(levels[0]))]
    for level in range(1, len(levels)):
        up = levels[level - 1][parents[level]]
        radii.append(np.linalg.norm(points[levels[level]] - points[up], axis=1))
    return PointHierarchy(points, cKDTree(points), tuple(levels), tuple(parents), tuple(radii))
