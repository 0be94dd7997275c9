"""Symmetric distances between one observed cloud and every particle's predicted cloud.

``hausdorff_batched`` is exact (equal to the naive open3d pairs up to float rounding) yet searches only a
small part of the points, with compiled early-break passes (``kernels``, Taha & Hanbury 2015) over KD-trees
(``kdtree``). The placements most particles share (the static body) are searched once: their largest
distance to the observed cloud seeds each particle's running maximum, and each observed point's distance to
them caps that point's distance for every particle that has them. Per particle only its own (moved)
placements are searched: the largest-cap observed points, the placements' points, then the observed points
whose cap still exceeds the running maximum, each search stopping at the first neighbour within it.
Observed points are moved into each placed segment's frame rather than the segments being moved and
re-indexed, so each segment's tree is built once per scene. ``percentile_distances`` is the robust variant;
it needs every distance and so searches every point, with the same compiled trees.
All points are metres; ``observed`` is world frame, (N, 3).
"""
from __future__ import annotations

import numpy as np
import open3d as o3d
from numba import njit

from perception.observation.kdtree import build_forest
from perception.observation.kernels import hausdorff_pass, percentile_pass, shared_from_obs, shared_to_obs
from perception.observation.scene import PredictedScene

PARALLEL_QUERY_MIN = 50_000
"""Queries of at least this many points use every core; smaller ones stay on one thread, because
cKDTree starts its threads on every call (~0.2 ms each, more than a small query costs)."""


def _query(tree, points: np.ndarray, k: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """cKDTree query with the thread count chosen by size; returns (distances, indices)."""
    return tree.query(points, k=k, workers=-1 if len(points) >= PARALLEL_QUERY_MIN else 1)


def _check_observed(observed: np.ndarray) -> np.ndarray:
    """``observed`` as a contiguous (N, 3) float64 array (metres, N >= 1), or a ValueError saying why not."""
    observed = np.ascontiguousarray(observed, dtype=np.float64)
    if observed.ndim != 2 or observed.shape[1] != 3:
        raise ValueError(f"observed cloud has shape {observed.shape}, expected (N, 3)")
    if len(observed) == 0:
        raise ValueError("observed cloud is empty: no Hausdorff distance is defined (expected N >= 1 points)")
    return observed


def _shared_instances(slot_instance: np.ndarray, num_inst: int) -> np.ndarray:
    """(I,) bool: placements used by at least a quarter of the particles (the static body, typically).

    Those are cheaper to compute once at every point than to search particle by particle."""
    counts = np.bincount(slot_instance.reshape(-1), minlength=num_inst + 1)[:num_inst]
    return counts >= max(2, slot_instance.shape[0] // 4)


def _segment_forest(scene: PredictedScene) -> tuple:
    """The compiled KD-tree forest over ``scene.segments`` (each in its own frame) and (K, 3, 3) anchors per
    segment (centroid, box corners), built on first use and kept on the (immutable) scene."""
    cached = scene.__dict__.get("_kernel_forest")
    if cached is None:
        offsets = np.cumsum([0] + [len(s) for s in scene.segments]).astype(np.int64)
        anchors = np.stack([np.stack([s.mean(axis=0), s.min(axis=0), s.max(axis=0)]) for s in scene.segments])
        cached = (build_forest(np.concatenate(scene.segments), offsets), anchors)
        object.__setattr__(scene, "_kernel_forest", cached)
    return cached


@njit(cache=True, nogil=True)
def particle_sequence(features):
    """(P,) visiting order: a greedy nearest-neighbour chain through ``features`` (P, F) (metres), from 0."""
    num = features.shape[0]
    done, sequence = np.zeros(num, np.bool_), np.zeros(num, np.int64)
    if num == 0:
        return sequence
    done[0] = True
    for t in range(1, num):
        cur, best, pick = sequence[t - 1], np.inf, -1
        for j in range(num):
            if not done[j]:
                d = 0.0
                for f in range(features.shape[1]):
                    d += (features[cur, f] - features[j, f]) ** 2
                if d < best:
                    best, pick = d, j
        sequence[t], done[pick] = pick, True
    return sequence


def _sequence(own: np.ndarray, inst_segment: np.ndarray, rot: np.ndarray, trans: np.ndarray,
              anchors: np.ndarray) -> np.ndarray:
    """(P,) particle visiting order that keeps similar own placements together: a greedy chain through
    the world positions (metres) of the first own placement's anchors, segments kept apart."""
    first = own[np.arange(len(own)), np.argmax(own >= 0, axis=1)]
    seg = np.where(first >= 0, inst_segment[first], -1)
    moved = np.einsum("pij,pkj->pki", rot[first], anchors[seg]) + trans[first][:, None]
    features = np.concatenate([moved.reshape(len(own), -1), 1e3 * seg[:, None]], axis=1)
    return particle_sequence(np.ascontiguousarray(features))


def _prepare(observed: np.ndarray, scene: PredictedScene, full: bool) -> dict:
    """Everything the compiled passes take: the trees, the placements split into shared and own, and the
    shared placements' distances (computed once; ``full`` keeps every predicted-side one too)."""
    observed = _check_observed(observed)
    obs = build_forest(observed, np.array([0, len(observed)], np.int64))
    segs, anchors = _segment_forest(scene)
    inst_segment, inst_transform, slot_instance = scene.instances()
    num_inst = len(inst_segment)
    rot = np.ascontiguousarray(inst_transform[:, :3, :3])
    trans = np.ascontiguousarray(inst_transform[:, :3, 3])
    shared_ids = np.nonzero(_shared_instances(slot_instance, num_inst))[0]
    trees = (obs[0], obs[2], obs[3], segs[0], segs[2], segs[3], segs[4], inst_segment, rot, trans)
    max2, pred2 = shared_to_obs(obs[0], obs[2], obs[3], segs[0], segs[3], segs[4], inst_segment, rot, trans,
                                shared_ids, full)
    position = np.full(num_inst + 1, -1, np.int64)
    position[shared_ids] = np.arange(len(shared_ids))
    shared_of = position[slot_instance]  # (P, L): row of pred2 / obs2, -1 for own or empty slots
    own = np.where((slot_instance < num_inst) & (shared_of < 0), slot_instance, -1)
    member = np.zeros((scene.num_particles, len(shared_ids) + 1), np.int64)  # (P, S): slots holding each
    np.add.at(member, (np.broadcast_to(np.arange(scene.num_particles)[:, None], shared_of.shape), shared_of), 1)
    member = member[:, :-1]  # drop the column that -1 wrote to
    lower2 = np.where(member > 0, max2[None], 0.0).max(axis=1, initial=0.0)
    # Observed points within the smallest running max of every particle need no exact shared distance.
    obs2 = shared_from_obs(obs[0], segs[0], segs[2], segs[3], segs[4], inst_segment, rot, trans, shared_ids,
                           -1.0 if full else lower2.min())
    groups, group = np.unique(member, axis=0, return_inverse=True)
    cap2 = np.where(groups[:, :, None] > 0, obs2[None], np.inf).min(axis=1, initial=np.inf)
    sizes = np.array([len(scene.segments[inst_segment[i]]) for i in shared_ids], np.int64)
    shared2, count = _sorted_shared(groups if full else groups[:0], pred2, sizes)
    return dict(trees=trees, own=own, cap2=cap2, lower2=lower2, anchors=anchors, shared2=shared2,
                shared_count=count, group=group.reshape(-1).astype(np.int64),
                shared_work=int(sizes.sum() + len(shared_ids) * len(observed)))


def _sorted_shared(groups: np.ndarray, pred2: np.ndarray, sizes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per particle group (``groups`` (G, S): how many slots hold each shared placement), the sorted squared
    distances (m^2) of its shared points to the observed cloud, (G, M) padded with inf, and (G,) how many."""
    values = [np.sort(np.concatenate([np.tile(pred2[s, :sizes[s]], g[s]) for s in range(len(g))] + [np.empty(0)]))
              for g in groups]
    count = np.array([len(v) for v in values], np.int64)
    padded = np.full((len(values), max(1, count.max(initial=0))), np.inf)
    for g, v in enumerate(values):
        padded[g, :len(v)] = v
    return padded, count


def hausdorff_batched(observed: np.ndarray, scene: PredictedScene, stats: dict | None = None) -> np.ndarray:
    """(P,) float64 exact symmetric Hausdorff distance (metres) of ``observed`` (N, 3) to each particle.

    stats: if given, filled with the points searched for the shared placements (``shared``) and, for the
    particles' own placements, the tree searches (points their candidates did not settle) per direction:
    observed -> predicted (``obs``) and predicted -> observed (``pred``).
    """
    k = _prepare(observed, scene, full=False)
    order = np.ascontiguousarray(np.argsort(-k["cap2"], axis=1, kind="stable"))
    sequence = _sequence(k["own"], *k["trees"][7:], k["anchors"])
    out, counts = hausdorff_pass(*k["trees"], k["own"], k["lower2"], k["cap2"], order, k["group"], sequence)
    if stats is not None:
        stats.update(shared=k["shared_work"], obs=int(counts[:, 0].sum()), pred=int(counts[:, 1].sum()))
    return out


def _directed(source: o3d.geometry.PointCloud, target: o3d.geometry.PointCloud) -> np.ndarray:
    """(len(source),) distance (metres) of each source point to its nearest target point (open3d)."""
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
    k = _prepare(observed, scene, full=True)
    sequence = _sequence(k["own"], *k["trees"][7:], k["anchors"])
    return percentile_pass(*k["trees"], k["own"], k["cap2"], k["group"], k["shared2"], k["shared_count"], sequence,
                           percentile / 100.0)
