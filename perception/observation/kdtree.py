"""A flat KD-tree compiled with numba, for exact nearest-neighbour searches that may stop early.

scipy's cKDTree cannot be called from compiled code, and the early-break Hausdorff search (``kernels``)
needs a query that stops as soon as *some* point lies within a given distance. A forest holds one tree per
point set (the observed cloud, or every segment of a ``PredictedScene``) in shared flat arrays:

``(pts, perm, nodef, nodei, roots)``: ``pts`` (n, 3) the points in tree order (each set's points stay inside
its own ``offsets`` range), ``perm`` (n,) the input index of each, ``nodef`` (m, 7) per node the bounding box
(lo xyz, hi xyz) and the splitting coordinate, ``nodei`` (m, 5) per node the point range (start, end), the
children (left, right; -1 for a leaf) and the splitting axis (left child ``<=`` split, right ``>=``), and
``roots`` (sets,) the root node of each set. Distances are metres, squared distances m^2.

Few, packed arrays on purpose: numba reference-counts every array a compiled call receives (two atomic
operations each), which with a dozen arrays cost more than the whole early-break query.
"""
from __future__ import annotations

import numpy as np
from numba import njit

LEAF_SIZE = 8
"""Points per leaf (at most, unless they coincide): small leaves keep an early-break query short."""
STACK = 128
"""Depth of the query stack (``(STACK, 2)`` float64: node, lower bound on the squared distance). Every split
leaves each child at most 3/4 of its parent, so a tree's depth stays under 2.41 log2(n) + 1."""


@njit(cache=True, nogil=True)
def _select(points, perm, a, b, kth, dim):
    """Reorder ``perm[a:b + 1]`` so that ``perm[kth]`` holds the point of rank ``kth - a`` along ``dim``,
    with no smaller coordinate after it and no larger one before it (Hoare's selection, in place)."""
    lo, hi = a, b
    while lo < hi:
        pivot = points[perm[(lo + hi) // 2], dim]
        i, j = lo, hi
        while i <= j:
            while points[perm[i], dim] < pivot:
                i += 1
            while points[perm[j], dim] > pivot:
                j -= 1
            if i <= j:
                perm[i], perm[j] = perm[j], perm[i]
                i += 1
                j -= 1
        if kth <= j:
            hi = j
        elif kth >= i:
            lo = i
        else:
            return


@njit(cache=True, nogil=True)
def build_forest(points, offsets, leaf_size=LEAF_SIZE):
    """One KD-tree per point set ``points[offsets[s]:offsets[s + 1]]`` ((n, 3) metres; every
    set non-empty); returns the forest tuple described in the module docstring."""
    n, sets = points.shape[0], offsets.shape[0] - 1
    perm = np.arange(n)
    cap = n + sets  # children keep >= 1/4 of a node of > leaf_size points: leaves hold >= 3, nodes < 2n/3 + 1
    nodef, nodei = np.zeros((cap, 7)), np.full((cap, 5), -1, np.int64)
    roots, stack = np.empty(sets, np.int64), np.empty(STACK, np.int64)
    count = 0
    for s in range(sets):
        roots[s], nodei[count, 0], nodei[count, 1] = count, offsets[s], offsets[s + 1]
        stack[0], top, count = count, 1, count + 1
        while top > 0:
            top -= 1
            node = stack[top]
            a, b = nodei[node, 0], nodei[node, 1]
            lo0 = lo1 = lo2 = np.inf
            hi0 = hi1 = hi2 = -np.inf
            for k in range(a, b):
                x, y, z = points[perm[k], 0], points[perm[k], 1], points[perm[k], 2]
                lo0, lo1, lo2 = min(lo0, x), min(lo1, y), min(lo2, z)
                hi0, hi1, hi2 = max(hi0, x), max(hi1, y), max(hi2, z)
            nodef[node, 0], nodef[node, 1], nodef[node, 2] = lo0, lo1, lo2
            nodef[node, 3], nodef[node, 4], nodef[node, 5] = hi0, hi1, hi2
            if b - a <= leaf_size:
                continue
            e0, e1, e2 = hi0 - lo0, hi1 - lo1, hi2 - lo2
            dim = 0 if e0 >= e1 and e0 >= e2 else (1 if e1 >= e2 else 2)
            if max(e0, e1, e2) <= 0.0:
                continue  # coincident points: one leaf
            split = 0.5 * (nodef[node, dim] + nodef[node, 3 + dim])  # midpoint split: one partition pass
            i, j = a, b - 1
            while i <= j:
                if points[perm[i], dim] < split:
                    i += 1
                else:
                    perm[i], perm[j] = perm[j], perm[i]
                    j -= 1
            mid = i
            if 4 * min(mid - a, b - mid) < b - a:  # too lopsided: the median keeps the depth logarithmic
                mid = (a + b) // 2
                _select(points, perm, a, b - 1, mid, dim)
                split = points[perm[mid], dim]
            nodef[node, 6], nodei[node, 4] = split, dim
            nodei[node, 2], nodei[node, 3] = count, count + 1
            nodei[count, 0], nodei[count, 1], nodei[count + 1, 0], nodei[count + 1, 1] = a, mid, mid, b
            stack[top], stack[top + 1] = count, count + 1
            top, count = top + 2, count + 2
    pts = np.empty((n, 3))
    for k in range(n):
        pts[k, 0], pts[k, 1], pts[k, 2] = points[perm[k], 0], points[perm[k], 1], points[perm[k], 2]
    return pts, perm, nodef[:count].copy(), nodei[:count].copy(), roots


@njit(cache=True, nogil=True, inline="always")
def _box2(nodef, node, q0, q1, q2):
    """Squared distance (m^2) from (q0, q1, q2) to the bounding box of ``node``."""
    d0 = max(nodef[node, 0] - q0, 0.0, q0 - nodef[node, 3])
    d1 = max(nodef[node, 1] - q1, 0.0, q1 - nodef[node, 4])
    d2 = max(nodef[node, 2] - q2, 0.0, q2 - nodef[node, 5])
    return d0 * d0 + d1 * d1 + d2 * d2


@njit(cache=True, nogil=True)
def nearest(pts, nodef, nodei, root, q0, q1, q2, best2, best, stop2, stack):
    """Nearest point to (q0, q1, q2) in the tree under ``root`` closer than ``sqrt(best2)`` (m).

    ``best`` is the tree-order index that achieves ``best2`` (-1: none, e.g. a bound from elsewhere). The
    search returns ``(best2, best)`` as soon as ``best2 <= stop2`` (some point within that distance: pass
    -1 for an exact search); otherwise ``best2`` is exactly min(initial ``best2``, squared nearest distance).
    ``stack`` is scratch, (STACK, 2) float64. The leaf that holds the query comes first (it usually settles
    an early-break search); then depth first, nearer child first, each descent leaving the farther children
    on the stack with their splitting-plane distance, a lower bound checked (then the exact box distance)
    when they come up.
    """
    if _box2(nodef, root, q0, q1, q2) >= best2:
        return best2, best  # the whole tree is farther than the bound
    leaf = root  # first straight to the leaf that holds the query: it usually settles an early break
    while nodei[leaf, 2] >= 0:
        d = nodei[leaf, 4]
        q = q0 if d == 0 else (q1 if d == 1 else q2)
        leaf = nodei[leaf, 2] if q < nodef[leaf, 6] else nodei[leaf, 3]
    for k in range(nodei[leaf, 0], nodei[leaf, 1]):  # all of it: its closest point makes the best next hint
        e0, e1, e2 = pts[k, 0] - q0, pts[k, 1] - q1, pts[k, 2] - q2
        d2 = e0 * e0 + e1 * e1 + e2 * e2
        if d2 < best2:
            best2, best = d2, k
    if best2 <= stop2:
        return best2, best
    node, top = root, 0
    while True:
        while nodei[node, 2] >= 0:
            d = nodei[node, 4]
            diff = (q0 if d == 0 else (q1 if d == 1 else q2)) - nodef[node, 6]
            if diff < 0.0:
                stack[top, 0], stack[top, 1], node = nodei[node, 3], diff * diff, nodei[node, 2]
            else:
                stack[top, 0], stack[top, 1], node = nodei[node, 2], diff * diff, nodei[node, 3]
            top += 1
        if node != leaf:
            for k in range(nodei[node, 0], nodei[node, 1]):
                e0, e1, e2 = pts[k, 0] - q0, pts[k, 1] - q1, pts[k, 2] - q2
                d2 = e0 * e0 + e1 * e1 + e2 * e2
                if d2 < best2:
                    best2, best = d2, k
                    if best2 <= stop2:
                        return best2, best
        while True:
            if top == 0:
                return best2, best
            top -= 1
            node = int(stack[top, 0])
            if stack[top, 1] < best2 and _box2(nodef, node, q0, q1, q2) < best2:
                break
