"""The percentile distance over what changed: points the before-action cloud does not already explain.

After a pull only the acted-on part moves; the static body is predicted identically by every particle and,
in the observation, lies where the before cloud has it. Over the whole cloud a moved link is often a few
percent of the points, so a 95th percentile never sees it (at 128 px every particle ties with the truth at
0 m, the static points coinciding pixel for pixel), and where it does see it, the body's sampling gaps
(~1 cm between a dense render and a 1 cm voxelised belief) swamp the centimetre a wrong axis makes.
Restricting both directions to the points farther than ``radius`` from the before cloud keeps exactly the
part that discriminates: observed points that moved (or appeared) and each particle's predicted points that
it moved away from where anything was. A particle predicting no change is still judged by the observed
points that changed; when neither side changed the distance is 0 (nothing to tell particles apart).
All points are metres; ``observed`` and ``before`` are world frame.
"""
from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from perception.observation.scene import PredictedScene


def _cloud(name: str, points: np.ndarray) -> np.ndarray:
    """``points`` as an (N >= 1, 3) float64 array, or a ValueError naming ``name`` and what was expected."""
    points = np.asarray(points, np.float64)
    if points.ndim != 2 or points.shape[1] != 3 or len(points) == 0:
        raise ValueError(f"changed_percentile_distances: {name} cloud has shape {points.shape}, expected (N >= 1, 3)")
    return points


def _percentile(values: np.ndarray, percentile: float) -> float:
    return float(np.percentile(values, percentile)) if len(values) else 0.0


def changed_points(points: np.ndarray, before: np.ndarray | cKDTree, radius: float) -> np.ndarray:
    """(N,) bool: which of ``points`` (N, 3) lie farther than ``radius`` (m) from every ``before`` point
    ((M, 3), or a KD-tree over them)."""
    tree = before if isinstance(before, cKDTree) else cKDTree(np.asarray(before, np.float64).reshape(-1, 3))
    return tree.query(np.asarray(points, np.float64).reshape(-1, 3))[0] > radius


def changed_percentile_distances(observed: np.ndarray, scene: PredictedScene, before: np.ndarray, radius: float,
                                 percentile: float) -> np.ndarray:
    """(P,) per particle: the larger of the ``percentile``-th percentiles of (a) the distances of the changed
    observed points to the particle's whole prediction and (b) the distances of its changed predicted points
    to the whole observation (metres); a side with no changed point counts 0.

    observed: (N, 3) after-action cloud. before: (M, 3) the before-action cloud the predictions were moved
    from (a belief's fused points). radius: how far (m) from every before point a point must lie to count as
    changed; above the clouds' sampling gaps (1.5x a 1 cm belief voxel), else unchanged body points count.
    Exact (every needed nearest-neighbour distance, scipy KD-trees); each distinct placement is searched once
    and only its changed points are, so the unchanged body costs one before-cloud query per placement.
    """
    if not radius > 0:
        raise ValueError(f"changed_percentile_distances: radius={radius} must be > 0 (metres)")
    if not 0.0 < percentile <= 100.0:
        raise ValueError(f"changed_percentile_distances: percentile={percentile} must be in (0, 100]")
    before_tree, obs_tree = cKDTree(_cloud("before", before)), cKDTree(_cloud("observed", observed))
    changed_obs = obs_tree.data[changed_points(obs_tree.data, before_tree, radius)]
    inst_segment, inst_transform, slot_instance = scene.instances()
    rot, trans = inst_transform[:, :3, :3], inst_transform[:, :3, 3]
    to_obs, from_obs = [], []  # per placement: its changed points -> observed; changed observed -> it
    for i, k in enumerate(inst_segment):
        points = scene.segments[k] @ rot[i].T + trans[i]
        moved = points[changed_points(points, before_tree, radius)]
        to_obs.append(obs_tree.query(moved)[0] if len(moved) else np.empty(0))
        from_obs.append(scene.hierarchies[k].tree.query((changed_obs - trans[i]) @ rot[i])[0])
    out = np.empty(scene.num_particles)
    for p, slots in enumerate(slot_instance):
        used = [i for i in slots if i < len(inst_segment)]
        obs_side = np.min([from_obs[i] for i in used], axis=0)
        pred_side = np.concatenate([to_obs[i] for i in used])
        out[p] = max(_percentile(obs_side, percentile), _percentile(pred_side, percentile))
    return out
