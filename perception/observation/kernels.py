"""Compiled (numba) passes behind ``hausdorff_batched`` and ``percentile_distances``.

Squared distances (m^2) throughout. Placements are rigid: an observed point x is moved into a placement's
frame (``R^T (x - t)``) and searched in that segment's tree, never the other way round. The exact Hausdorff
search is the early-break one of Taha & Hanbury (2015): a point's search stops at the first neighbour within
the running maximum (it cannot raise it); only points that raise it get an exact nearest-neighbour search.
Candidates tried before any search: the previous point's neighbour (tree order keeps consecutive points
close) and ``witness`` tables, per point, that every particle updates (both directions: a pair found one way
certifies the other), so that particles with similar placements settle each other's points with one
distance. Candidates are always measured, so they change the work done, never the result.

Recurring arguments: ``obs_*`` / ``seg_*``: the observed tree and the segment forest (``kdtree``: points,
nodef, nodei; ``seg_roots`` per segment); ``inst_seg`` (I,), ``rot`` (I, 3, 3), ``trans`` (I, 3): each
placement's segment and world_T_segment; ``stack``: (STACK, 2) scratch.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from perception.observation.kdtree import STACK, nearest

KDTREE_SHA1 = "b1d34de89fd1"
"""sha1 (12 hex digits) of kdtree.py. numba caches each function keyed on its own file only, so this
module's cached machine code keeps the kdtree functions it was compiled with; a unit test fails when kdtree.py
no longer matches, and updating this value (an edit of this file) makes numba recompile this module."""
SPREAD = 48
"""Points of the strided first sweep over a placed segment in the early-break search."""
TOP = 16
"""Observed points searched first, by decreasing cap, in the early-break search."""


@njit(cache=True, nogil=True)
def _moved(rot, trans, i, pts, n):
    """``rot[i] @ pts[n] + trans[i]``: segment point ``n`` placed by placement ``i`` (metres)."""
    p0, p1, p2 = pts[n, 0], pts[n, 1], pts[n, 2]
    return (rot[i, 0, 0] * p0 + rot[i, 0, 1] * p1 + rot[i, 0, 2] * p2 + trans[i, 0],
            rot[i, 1, 0] * p0 + rot[i, 1, 1] * p1 + rot[i, 1, 2] * p2 + trans[i, 1],
            rot[i, 2, 0] * p0 + rot[i, 2, 1] * p1 + rot[i, 2, 2] * p2 + trans[i, 2])


@njit(cache=True, nogil=True)
def _local(rot, trans, i, pts, n):
    """``rot[i].T @ (pts[n] - trans[i])``: world point ``n`` in the frame of placement ``i`` (metres)."""
    e0, e1, e2 = pts[n, 0] - trans[i, 0], pts[n, 1] - trans[i, 1], pts[n, 2] - trans[i, 2]
    return (rot[i, 0, 0] * e0 + rot[i, 1, 0] * e1 + rot[i, 2, 0] * e2,
            rot[i, 0, 1] * e0 + rot[i, 1, 1] * e1 + rot[i, 2, 1] * e2,
            rot[i, 0, 2] * e0 + rot[i, 1, 2] * e1 + rot[i, 2, 2] * e2)


@njit(cache=True, nogil=True)
def _dist2(pts, k, q0, q1, q2):
    """Squared distance (m^2) from point ``pts[k]`` to (q0, q1, q2); inf for ``k < 0`` (no candidate)."""
    if k < 0:
        return np.inf
    e0, e1, e2 = pts[k, 0] - q0, pts[k, 1] - q1, pts[k, 2] - q2
    return e0 * e0 + e1 * e1 + e2 * e2


@njit(cache=True, nogil=True)
def _to_tree(seg_pts, a, b, rot, trans, i, obs_pts, obs_nf, obs_ni, l2, out, witness, back, k, stack):
    """Segment points ``seg_pts[a:b]`` (segment ``k``) placed by placement ``i`` against the observed tree.

    ``out`` None: returns max(``l2``, their largest squared distance to the observed cloud), each search
    stopping at the running max; a strided sweep (``SPREAD`` points) first brings the running max near its
    final value (in tree order a moved segment's distances grow gradually, and each raise costs an exact
    search). ``out`` an array: each squared distance, raised to ``l2`` (-1: none; searches stop there),
    goes to ``out[n - a]``. ``witness`` (n_seg,): per segment point, an observed point near it; ``back``
    (segments, N): the other way. Also returns the number of tree searches."""
    searches, sweeps = 0, 2 if out is None else 1
    for sweep in range(sweeps):
        hint, stride = -1, max(1, (b - a) // SPREAD) if sweep < sweeps - 1 else 1
        for n in range(a, b, stride):
            q0, q1, q2 = _moved(rot, trans, i, seg_pts, n)
            d2, best, w = _dist2(obs_pts, hint, q0, q1, q2), hint, witness[n]
            d = _dist2(obs_pts, w, q0, q1, q2)
            if d < d2:
                d2, best = d, w
            if d2 > l2:
                d2, best = nearest(obs_pts, obs_nf, obs_ni, 0, q0, q1, q2, d2, best, l2, stack)
                searches += 1
            hint = witness[n] = best
            if best >= 0:
                back[k, best] = n
            if out is None:
                l2 = max(l2, d2)
            else:
                out[n - a] = max(d2, l2)
    return l2, searches


@njit(cache=True, nogil=True)
def _from_tree(obs_pts, seg_pts, seg_nf, seg_ni, seg_roots, inst_seg, rot, trans, slots, cap2, order, l2, out,
               rest, witness, back, hints, stack):
    """Observed points against one particle's placements ``slots`` (L,) (-1 skipped): a point's value is
    min(``cap2[n]`` (N,), its squared distance to each of them).

    ``out`` None: returns max(``l2``, the largest value), each search stopping at the running max; without
    ``rest``, over the ``TOP`` first points of ``order`` (decreasing ``cap2``: they raise it most), with
    ``rest`` over every other point whose cap exceeds the running max, in tree order (so the hints work).
    ``out`` (N,): every value goes to ``out[n]``, exact where it exceeds ``l2`` (-1: all). ``witness``
    (segments, N) / ``back`` (n_seg,): as in ``_to_tree``; ``hints`` (L,): per slot the last point found.
    Also returns the number of tree searches."""
    searches, num_obs = 0, obs_pts.shape[0]
    head, stop2 = (min(TOP, num_obs) if out is None else 0), l2
    if out is not None:
        first, last = 0, num_obs
    elif not rest:
        first, last = 0, head
    elif head == num_obs or cap2[order[head]] <= l2:
        return l2, 0  # no point outside the head is capped above the running max
    else:
        first, last = head, head + num_obs
    for j in range(first, last):
        n = order[j] if j < head else j - head
        if out is None:
            if cap2[n] <= l2 or (j >= head and cap2[n] > cap2[order[head - 1]]):
                continue  # capped below the running max, or done in the head
            stop2 = l2
        best = cap2[n]
        for s in range(slots.shape[0]):
            i = slots[s]
            if i < 0:
                continue
            k = inst_seg[i]
            q0, q1, q2 = _local(rot, trans, i, obs_pts, n)
            b, bi, w = best, -1, witness[k, n]
            d = _dist2(seg_pts, hints[s], q0, q1, q2)
            if d < b:
                b, bi = d, hints[s]
            d = _dist2(seg_pts, w, q0, q1, q2)
            if d < b:
                b, bi = d, w
            if b > stop2:
                b, bi = nearest(seg_pts, seg_nf, seg_ni, seg_roots[k], q0, q1, q2, b, bi, stop2, stack)
                searches += 1
            if bi >= 0:
                hints[s] = witness[k, n] = bi
                back[bi] = n
            best = b
            if best <= stop2:
                break
        if out is None:
            l2 = max(l2, best)
        else:
            out[n] = best
    return l2, searches


@njit(cache=True, nogil=True)
def shared_to_obs(obs_pts, obs_nf, obs_ni, seg_pts, seg_ni, seg_roots, inst_seg, rot, trans, shared, full):
    """The shared placements ``shared`` (S,) against the observed cloud, once.

    Returns ``max2`` (S,): each one's exact max squared distance to the observed cloud, and ``pred2``
    (S, M): with ``full``, every placed point's squared distance (row ``s`` valid up to its segment's size)."""
    size = 1
    for s in range(shared.shape[0]):
        root = seg_roots[inst_seg[shared[s]]]
        size = max(size, seg_ni[root, 1] - seg_ni[root, 0])
    max2, pred2 = np.zeros(shared.shape[0]), np.empty((shared.shape[0], size if full else 1))
    witness, stack = np.full(seg_pts.shape[0], -1, np.int64), np.empty((STACK, 2))
    back = np.full((seg_roots.shape[0], obs_pts.shape[0]), -1, np.int64)
    for s in range(shared.shape[0]):
        i = shared[s]
        root = seg_roots[inst_seg[i]]
        a, b = seg_ni[root, 0], seg_ni[root, 1]
        if full:
            _to_tree(seg_pts, a, b, rot, trans, i, obs_pts, obs_nf, obs_ni, -1.0, pred2[s], witness, back, inst_seg[i],
                     stack)
        else:
            max2[s] = _to_tree(seg_pts, a, b, rot, trans, i, obs_pts, obs_nf, obs_ni, 0.0, None, witness, back,
                               inst_seg[i], stack)[0]
    return max2, pred2


@njit(cache=True, nogil=True)
def shared_from_obs(obs_pts, seg_pts, seg_nf, seg_ni, seg_roots, inst_seg, rot, trans, shared, floor2):
    """(S, N) squared distance of each observed point (tree order) to each shared placement: exact where it
    exceeds ``floor2`` (m^2; -1: everywhere), else some value ``<= floor2`` (enough for a point that no
    particle's running max, never below ``floor2``, can be raised by)."""
    num_obs = obs_pts.shape[0]
    obs2, cap2, order = np.empty((shared.shape[0], num_obs)), np.full(num_obs, np.inf), np.arange(num_obs)
    witness, stack = np.full((seg_roots.shape[0], num_obs), -1, np.int64), np.empty((STACK, 2))
    back = np.full(seg_pts.shape[0], -1, np.int64)
    for s in range(shared.shape[0]):
        _from_tree(obs_pts, seg_pts, seg_nf, seg_ni, seg_roots, inst_seg, rot, trans, shared[s:s + 1], cap2, order,
                   floor2, obs2[s], False, witness, back, np.full(1, -1, np.int64), stack)
    return obs2


@njit(cache=True, nogil=True)
def hausdorff_pass(obs_pts, obs_nf, obs_ni, seg_pts, seg_nf, seg_ni, seg_roots, inst_seg, rot, trans, own, lower2,
                   cap2, order, group, sequence):
    """(P,) exact symmetric Hausdorff distance (metres) per particle, and (P, 2) tree-search counts.

    own (P, L): each particle's own placements (-1: none); lower2 (P,): max squared distance of its shared
    placements to the observed cloud; cap2 (G, N): squared distance of each observed point (tree order) to
    the shared placements of particle group ``g``; order (G, N): observed points by decreasing ``cap2``;
    group (P,): each particle's group; sequence (P,): the order to visit particles in (similar placements
    next to each other make the witness tables work). Per particle: the largest-cap observed points, then
    its own placements' points (which certify many observed points on the way), then the other observed
    points."""
    num_particles, num_obs = own.shape[0], obs_pts.shape[0]
    out, counts = np.empty(num_particles), np.zeros((num_particles, 2), np.int64)
    obs_witness = np.full((seg_roots.shape[0], num_obs), -1, np.int64)
    pred_witness = np.full(seg_pts.shape[0], -1, np.int64)
    stack, hints = np.empty((STACK, 2)), np.empty(own.shape[1], np.int64)
    for t in range(num_particles):
        p = sequence[t]
        g, l2 = group[p], lower2[p]
        hints[:] = -1
        for rest in (False, True):
            l2, searches = _from_tree(obs_pts, seg_pts, seg_nf, seg_ni, seg_roots, inst_seg, rot, trans, own[p],
                                      cap2[g], order[g], l2, None, rest, obs_witness, pred_witness, hints, stack)
            counts[p, 0] += searches
            for s in range(own.shape[1] if not rest else 0):
                i = own[p, s]
                if i >= 0:
                    root = seg_roots[inst_seg[i]]
                    l2, searches = _to_tree(seg_pts, seg_ni[root, 0], seg_ni[root, 1], rot, trans, i, obs_pts,
                                            obs_nf, obs_ni, l2, None, pred_witness, obs_witness, inst_seg[i], stack)
                    counts[p, 1] += searches
        out[p] = np.sqrt(l2)
    return out, counts


@njit(cache=True, nogil=True)
def _percentile2(values2, q):
    """numpy's default (linear) ``percentile(sqrt(values2), 100 q)`` (metres) of squared distances."""
    virtual = (values2.shape[0] - 1) * q
    if virtual >= values2.shape[0] - 1:
        return np.sqrt(values2.max())
    prev = int(np.floor(virtual))
    part = np.partition(values2, prev)
    a, b = np.sqrt(part[prev]), np.sqrt(part[prev + 1:].min())
    gamma = virtual - prev
    diff = b - a
    return b - diff * (1.0 - gamma) if gamma >= 0.5 else a + diff * gamma


@njit(cache=True, nogil=True)
def percentile_pass(obs_pts, obs_nf, obs_ni, seg_pts, seg_nf, seg_ni, seg_roots, inst_seg, rot, trans, own, cap2,
                    group, shared2, shared_count, sequence, q):
    """(P,) larger of the two directed ``100 q``-th percentiles (metres) per particle.

    own, cap2, group, sequence as in ``hausdorff_pass``; shared2 (G, M): sorted squared distances of group
    ``g``'s shared placements' points to the observed cloud (the first ``shared_count[g]``). Predicted side:
    with r the lower interpolation rank and n_o own points, the r-th value is at least the (r - n_o)-th
    shared one, so own points below that floor only need a search that stops there, and every value raised
    to the floor leaves the percentile unchanged."""
    num_particles, num_obs = own.shape[0], obs_pts.shape[0]
    out = np.empty(num_particles)
    obs_witness = np.full((seg_roots.shape[0], num_obs), -1, np.int64)
    pred_witness = np.full(seg_pts.shape[0], -1, np.int64)
    order, stack, hints = np.arange(num_obs), np.empty((STACK, 2)), np.empty(own.shape[1], np.int64)
    obs_side = np.empty(num_obs)
    for t in range(num_particles):
        p = sequence[t]
        g, num_own, hints[:] = group[p], 0, -1
        _from_tree(obs_pts, seg_pts, seg_nf, seg_ni, seg_roots, inst_seg, rot, trans, own[p], cap2[g], order, -1.0,
                   obs_side, False, obs_witness, pred_witness, hints, stack)
        for s in range(own.shape[1]):
            if own[p, s] >= 0:
                root = seg_roots[inst_seg[own[p, s]]]
                num_own += seg_ni[root, 1] - seg_ni[root, 0]
        total = shared_count[g] + num_own
        low = min(int(np.floor((total - 1) * q)), total - 1) - num_own
        floor2 = shared2[g, low] if low >= 0 else -1.0
        pred_side = np.empty(total)
        for j in range(shared_count[g]):
            pred_side[j] = max(shared2[g, j], floor2)
        at = shared_count[g]
        for s in range(own.shape[1]):
            i = own[p, s]
            if i >= 0:
                root = seg_roots[inst_seg[i]]
                a, b = seg_ni[root, 0], seg_ni[root, 1]
                _to_tree(seg_pts, a, b, rot, trans, i, obs_pts, obs_nf, obs_ni, floor2, pred_side[at:at + b - a],
                         pred_witness, obs_witness, inst_seg[i], stack)
                at += b - a
        out[p] = max(_percentile2(obs_side, q), _percentile2(pred_side, q))
    return out
