"""The planning-side view of a ``KinematicBelief``: joints per particle and link, grasp points, keypoints.

Everything is precomputed once per belief so that a generative step only indexes arrays. World frame,
metres and radians throughout.
"""
from __future__ import annotations

import numpy as np

from perception.belief.particles import KinematicBelief
from planning.domains.manipulation.kinematics import FIXED, PRISMATIC, REVOLUTE, Joint

GRASP_GRID = 8
"""A pull's grasp parameters (u, v) in [0, 1]^2 pick one of GRASP_GRID^2 cells over a link's front face."""


def _frame(points: np.ndarray, viewer: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(3, 3) principal axes of ``points`` (rows: two in-plane, then the normal towards ``viewer``) and
    the (3,) centroid."""
    centre = points.mean(axis=0)
    _, _, vt = np.linalg.svd(points - centre, full_matrices=False)
    axes = vt.copy()
    if (viewer - centre) @ axes[2] < 0:
        axes[2] = -axes[2]
    return axes, centre


class ArticulatedModel:
    """Joint hypotheses ``joints[i][k]`` of particle i and candidate link k, plus per-link geometry.

    belief: the particles. ``current[i, k]`` is the observed joint value of the hypothesis.
    """

    def __init__(self, belief: KinematicBelief):
        self.belief = belief
        m, k = belief.num_particles, belief.num_links
        self.num_particles, self.num_links = m, k
        self.joints = [[Joint(int(belief.joint_type[i, j]), belief.axis[i, j], belief.origin[i, j],
                              float(belief.lower[i, j]), float(belief.upper[i, j])) for j in range(k)]
                       for i in range(m)]
        self.current = belief.current.copy()
        viewer = np.linalg.inv(belief.extrinsics)[:, :3, 3].mean(axis=0)
        self.keypoints, self.normals, self.grasp_cells, self.default_grasp = [], [], [], []
        for j in range(k):
            pts = belief.points[belief.segments[j]]
            axes, centre = _frame(pts, viewer)
            local = (pts - centre) @ axes.T
            lo, hi = local.min(axis=0), local.max(axis=0)
            corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
            self.keypoints.append(corners @ axes + centre)
            self.normals.append(axes[2])
            self.grasp_cells.append(self._cells(pts, local, lo, hi))
            self.default_grasp.append(pts[np.argmin(np.linalg.norm(local[:, :2], axis=1))])
        self.by_kind = {kind: [[i for i in range(m) if self.joints[i][j].kind == kind] for j in range(k)]
                        for kind in (PRISMATIC, REVOLUTE)}

    @staticmethod
    def _cells(points: np.ndarray, local: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """(G, G, 3) the link point nearest the centre of each grasp cell of the front face."""
        g = (np.arange(GRASP_GRID) + 0.5) / GRASP_GRID
        centres = lo[:2] + np.stack(np.meshgrid(g, g, indexing="ij"), axis=-1) * (hi[:2] - lo[:2])
        d = np.linalg.norm(centres.reshape(-1, 1, 2) - local[None, :, :2], axis=2)
        return points[d.argmin(axis=1)].reshape(GRASP_GRID, GRASP_GRID, 3)

    def grasp_point(self, link: int, u: float, v: float) -> np.ndarray:
        """(3,) observed position of the grasp point at face coordinates (u, v) in [0, 1]^2 of ``link``."""
        a = min(int(u * GRASP_GRID), GRASP_GRID - 1)
        b = min(int(v * GRASP_GRID), GRASP_GRID - 1)
        return self.grasp_cells[link][a, b]

    def controller_joint(self, kind: int, link: int, u: float) -> tuple[int, Joint]:
        """The hypothesis an Open controller executes for parameter ``u`` in [0, 1): (particle id, joint)
        among the particles giving ``link`` a joint of ``kind``; (-1, a default) when none does:
        prismatic along the face normal, or revolute about the face's left vertical edge."""
        ids = self.by_kind[kind][link]
        if ids:
            i = ids[min(int(u * len(ids)), len(ids) - 1)]
            return i, self.joints[i][link]
        normal = self.normals[link]
        if kind == PRISMATIC:
            return -1, Joint(PRISMATIC, normal, self.default_grasp[link], 0.0, 0.3)
        corners = self.keypoints[link]
        edge = corners[np.argsort(corners @ np.cross([0.0, 0.0, 1.0], normal))[:2]].mean(axis=0)
        return -1, Joint(REVOLUTE, np.array([0.0, 0.0, 1.0]), edge, 0.0, np.pi / 2)

    def controller_param(self, kind: int, link: int, particle: int) -> float:
        """The ``u`` for which ``controller_joint`` returns ``particle``'s own hypothesis of ``link``."""
        ids = self.by_kind[kind][link]
        return (ids.index(particle) + 0.5) / len(ids)

    def is_fixed(self, particle: int, link: int) -> bool:
        return self.joints[particle][link].kind == FIXED
