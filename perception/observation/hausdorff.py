"""Symmetric distances between one observed cloud and every particle's predicted cloud.

``hausdorff_batched`` is exact (equal to the naive open3d pairs up to float rounding) yet queries only a
small part of the points: it walks coarse-to-fine levels of both clouds (``hierarchy``), keeps per particle
the largest exact nearest-neighbour distance found so far (a lower bound of that particle's Hausdorff
distance) and queries a point only while the Lipschitz bound inherited from its coarser representative can
still exceed it. Observed points are moved into each placed segment's frame rather than the segments being
moved and re-indexed, so every KD-tree is built once per segment. ``percentile_distances`` is the robust
variant; it needs every distance and so queries every point.
All points are metres; ``observed`` is world frame, (N, 3).
"""
from __future__ import annotations

import numpy as np
import open3d as o3d

from perception.observation.hierarchy import build_hierarchy
from perception.observation.scene import PredictedScene

PARALLEL_QUERY_MIN = 50_000
"""Queries of at least this many points use every core; smaller ones stay on one thread, because
cKDTree starts its threads on every call (~0.2 ms each, more than a small query costs)."""


def _query(tree, points: np.ndarray, k: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """cKDTree query with the thread count chosen by size; returns (distances, indices)."""
    return tree.query(points, k=k, workers=-1 if len(points) >= PARALLEL_QUERY_MIN else 1)


def _check_observed(observed: np.ndarray) -> np.ndarray:
    observed = np.ascontiguousarray(observed, dtype=np.float64)
    if observed.ndim != 2 or observed.shape[1] != 3:
        raise ValueError(f"observed cloud has shape {observed.shape}, expected (N, 3)")
    if len(observed) == 0:
        raise ValueError("observed cloud is empty: no Hausdorff distance is defined (expected N >= 1 points)")
    return observed


def _gather_max(values: np.ndarray, slot_instance: np.ndarray) -> np.ndarray:
    """(P,) max over each particle's slots of per-instance ``values`` (I,); empty slots give -inf."""
    padded = np.append(values, -np.inf)
    return padded[slot_instance].max(axis=1)


NEIGHBOURS = 4
"""Nearest neighbours kept per exactly queried point: a finer point's distance is at most its distance to
any of them, a much tighter bound than the triangle inequality where the distance field is flat."""


def _neighbour_bound(points: np.ndarray, targets: np.ndarray, neighbours: np.ndarray, bound: np.ndarray,
                     lower: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Tighten ``bound`` (n,) on the nearest distance from ``points`` (n, 3) to ``targets`` using the
    ``neighbours`` (n, K) target ids inherited from their representative (-1: none); returns the tightened
    bound and which points still need an exact query (bound above ``lower`` (n,))."""
    have = neighbours[:, 0] >= 0
    if have.any():
        diff = targets[neighbours[have]] - points[have, None, :]
        bound = bound.copy()
        bound[have] = np.minimum(bound[have], np.sqrt(np.einsum("nkj,nkj->nk", diff, diff).min(axis=1)))
    return bound, bound > lower


def _shared_instances(slot_instance: np.ndarray, num_inst: int) -> np.ndarray:
    """(I,) bool: placements used by at least a quarter of the particles (the static body, typically).

    Those are cheaper to compute once at every point than to prune particle by particle."""
    counts = np.bincount(slot_instance.reshape(-1), minlength=num_inst + 1)[:num_inst]
    return counts >= max(2, slot_instance.shape[0] // 4)


def hausdorff_batched(observed: np.ndarray, scene: PredictedScene, stats: dict | None = None) -> np.ndarray:
    """(P,) float64 exact symmetric Hausdorff distance (metres) of ``observed`` (N, 3) to each particle.

    stats: if given, filled with the number of nearest-neighbour queries made per level and direction.
    """
    observed = _check_observed(observed)
    obs_h = build_hierarchy(observed, scene.voxels)
    stats = {} if stats is None else stats
    inst_segment, inst_transform, slot_instance = scene.instances()
    num_inst, num_particles = len(inst_segment), scene.num_particles
    slot_particle = np.broadcast_to(np.arange(num_particles)[:, None], slot_instance.shape)
    filled = slot_instance < num_inst
    rot, trans = inst_transform[:, :3, :3], inst_transform[:, :3, 3]
    shared = _shared_instances(slot_instance, num_inst)

    # Shared placements: every distance, once. They seed each particle's lower bound (pred -> obs) and cap
    # the observed points' distances (obs -> pred) for every particle that contains them.
    shared_max = np.full(num_inst, -np.inf)
    shared_obs = np.full((num_inst + 1, len(observed)), np.inf)
    for i in np.nonzero(shared)[0]:
        seg, h = scene.segments[inst_segment[i]], scene.hierarchies[inst_segment[i]]
        shared_max[i] = _query(obs_h.tree, seg @ rot[i].T + trans[i])[0].max()
        shared_obs[i] = _query(h.tree, (observed - trans[i]) @ rot[i])[0]
        stats["shared"] = stats.get("shared", 0) + len(seg) + len(observed)
    lower = np.maximum(0.0, _gather_max(shared_max, slot_instance))
    own_slot = np.where(filled & ~np.append(shared, False)[slot_instance], slot_instance, num_inst)
    obs_cap = shared_obs[np.where(own_slot == num_inst, slot_instance, num_inst)].min(axis=1)  # (P, N)
    has_own = (own_slot < num_inst).any(axis=1)
    # A particle made only of shared placements is already exact in both directions.
    lower = np.where(has_own, lower, np.maximum(lower, obs_cap.max(axis=1)))

    by_segment = [np.nonzero((inst_segment == k) & ~shared)[0] for k in range(len(scene.segments))]
    pred_val: list = [None] * len(scene.segments)  # per segment: (I_k, n_l) bounds or exact values
    pred_exact: list = [None] * len(scene.segments)
    pred_nb: list = [None] * len(scene.segments)  # per segment: (I_k, n_l, K) observed neighbours of a rep
    obs_val = obs_exact = obs_nb = None
    for level in range(obs_h.num_levels):
        # --- predicted -> observed: moved segment points against the observed tree -------------------------
        inst_lower = np.full(num_inst + 1, np.inf)
        np.minimum.at(inst_lower, slot_instance[filled], lower[slot_particle[filled]])
        inst_max = np.full(num_inst, -np.inf)
        for k, insts in enumerate(by_segment):
            if len(insts) == 0:
                continue
            h = scene.hierarchies[k]
            if level == 0:
                val = np.full((len(insts), len(h.indices[0])), np.inf)
                exact = np.zeros(val.shape, bool)
                nb = np.full(val.shape + (NEIGHBOURS,), -1, np.int64)
            else:
                parent, radius = h.parent[level], h.radius[level]
                exact = pred_exact[k][:, parent] & (radius == 0)
                val = np.where(exact, pred_val[k][:, parent], pred_val[k][:, parent] + radius)
                nb = pred_nb[k][:, parent]
            rows, cols = np.nonzero(~exact & (val > inst_lower[insts][:, None]))
            if len(rows):
                inst = insts[rows]
                moved = np.einsum("nij,nj->ni", rot[inst], h.points[h.indices[level][cols]]) + trans[inst]
                val[rows, cols], keep = _neighbour_bound(moved, obs_h.points, nb[rows, cols], val[rows, cols],
                                                         inst_lower[inst])
                rows, cols, moved = rows[keep], cols[keep], moved[keep]
                dist, ids = _query(obs_h.tree, moved, NEIGHBOURS)
                val[rows, cols], nb[rows, cols] = dist[:, 0], ids
                exact[rows, cols] = True
                np.maximum.at(inst_max, insts[rows], dist[:, 0])
                stats[f"pred_{level}"] = stats.get(f"pred_{level}", 0) + len(rows)
            pred_val[k], pred_exact[k], pred_nb[k] = val, exact, nb
        lower = np.maximum(lower, _gather_max(inst_max, slot_instance))

        # --- observed -> predicted: observed points in each placement's frame against the segment trees -----
        idx = obs_h.indices[level]
        cap = obs_cap[:, idx]
        if level == 0:
            exact = np.broadcast_to(~has_own[:, None], cap.shape).copy()
            val = np.where(exact, cap, np.inf)
            nb = np.full((num_inst + 1, len(idx), NEIGHBOURS), -1, np.int64)
        else:
            parent, radius = obs_h.parent[level], obs_h.radius[level]
            exact = obs_exact[:, parent] & (radius == 0)
            val = np.where(exact, obs_val[:, parent], np.minimum(cap, obs_val[:, parent] + radius))
            nb = obs_nb[:, parent]
        rows, cols = np.nonzero(~exact & (val > lower[:, None]))
        if len(rows):
            # One pair per (candidate, own slot); W^-1 x = R^T (x - t) keeps every segment's tree where it is.
            slot_rows, slots = np.nonzero(own_slot[rows] < num_inst)
            pair_inst, pair_col = own_slot[rows[slot_rows], slots], cols[slot_rows]
            local = np.einsum("nji,nj->ni", rot[pair_inst], observed[idx[pair_col]] - trans[pair_inst])
            bound = np.full(len(pair_inst), np.inf)
            for k, segment in enumerate(scene.segments):
                sel = np.nonzero(inst_segment[pair_inst] == k)[0]
                if len(sel):
                    bound[sel], _ = _neighbour_bound(local[sel], segment, nb[pair_inst[sel], pair_col[sel]],
                                                     bound[sel], np.zeros(len(sel)))
            tight = val[rows, cols].copy()
            np.minimum.at(tight, slot_rows, bound)
            val[rows, cols] = tight
            still = tight > lower[rows]
            rows, cols = rows[still], cols[still]
            keep_pair = still[slot_rows]
            slot_rows = np.cumsum(still)[slot_rows[keep_pair]] - 1  # re-index pairs onto the kept candidates
            pair_inst, pair_col, local = pair_inst[keep_pair], pair_col[keep_pair], local[keep_pair]
            pair_dist = np.empty(len(pair_inst))
            for k in range(len(scene.segments)):
                sel = np.nonzero(inst_segment[pair_inst] == k)[0]
                if len(sel):
                    dist, ids = _query(scene.hierarchies[k].tree, local[sel], NEIGHBOURS)
                    pair_dist[sel] = dist[:, 0]
                    nb[pair_inst[sel], pair_col[sel]] = ids
                    stats[f"obs_{level}"] = stats.get(f"obs_{level}", 0) + len(sel)
            exact_vals = cap[rows, cols].copy()
            np.minimum.at(exact_vals, slot_rows, pair_dist)
            val[rows, cols] = exact_vals
            exact[rows, cols] = True
            found = np.full(num_particles, -np.inf)
            np.maximum.at(found, rows, exact_vals)
            lower = np.maximum(lower, found)
        obs_val, obs_exact, obs_nb = val, exact, nb
    return lower


def _directed(source: o3d.geometry.PointCloud, target: o3d.geometry.PointCloud) -> np.ndarray:
    return np.asarray(source.compute_point_cloud_distance(target))


def hausdorff_naive(observed: np.ndarray, clouds: list[np.ndarray]) -> np.ndarray:
    """(P,) reference: open3d ``compute_point_cloud_distance`` both ways for each (N_p, 3) world cloud."""
    obs = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(_check_observed(observed)))
    out = []
    for cloud in clouds:
        pred = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(np.asarray(cloud, dtype=np.float64)))
        out.append(max(_directed(obs, pred).max(), _directed(pred, obs).max()))
    return np.array(out)


def directed_distances(observed: np.ndarray, scene: PredictedScene) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Every nearest-neighbour distance, per particle: (observed -> predicted (N,), predicted -> observed)."""
    from scipy.spatial import cKDTree

    observed = _check_observed(observed)
    obs_tree = cKDTree(observed)
    inst_segment, inst_transform, slot_instance = scene.instances()
    rot, trans = inst_transform[:, :3, :3], inst_transform[:, :3, 3]
    to_obs, from_obs = [], []
    for i, k in enumerate(inst_segment):
        to_obs.append(_query(obs_tree, scene.segments[k] @ rot[i].T + trans[i])[0])
        from_obs.append(_query(scene.hierarchies[k].tree, (observed - trans[i]) @ rot[i])[0])
    obs_side, pred_side = [], []
    for slots in slot_instance:
        used = [i for i in slots if i < len(inst_segment)]
        obs_side.append(np.min([from_obs[i] for i in used], axis=0))
        pred_side.append(np.concatenate([to_obs[i] for i in used]))
    return obs_side, pred_side


def percentile_distances(observed: np.ndarray, scene: PredictedScene, percentile: float) -> np.ndarray:
    """(P,) robust symmetric distance: the larger of the two directed ``percentile``-th percentiles (metres).

    ``percentile = 100`` is the Hausdorff distance; lower values ignore that fraction of points in each
    direction (newly exposed surfaces, points hidden by rails, segmentation bleed).
    """
    if not 0.0 < percentile <= 100.0:
        raise ValueError(f"percentile={percentile} must be in (0, 100]")
    obs_side, pred_side = directed_distances(observed, scene)
    return np.array([max(np.percentile(a, percentile), np.percentile(b, percentile))
                     for a, b in zip(obs_side, pred_side)])
