"""The planning-side view of a ``KinematicBelief``: joints per particle and link, grasp points, keypoints.

Everything is precomputed once per belief so that a generative step only indexes arrays. World frame,
metres and radians throughout.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from perception.belief.particles import KinematicBelief
from robot.kinematics import FIXED, PRISMATIC, REVOLUTE, Joint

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
        self.viewer = np.linalg.inv(belief.extrinsics)[:, :3, 3].mean(axis=0)
        """(3,) world position the views were taken from, on average (orients each face's normal)."""
        self.keypoints, self.normals, self.grasp_cells, self.default_grasp = [], [], [], []
        self.point_cells: list[np.ndarray] = []
        """Per link, the flat grasp cell (a * GRASP_GRID + b) of each of its points (belief order)."""
        self.face_areas, self.face_centres = [], []
        """Per link, the area (m^2) and world centre (3,) of its front face's box (the points' extent in the
        face plane), for its mass and weight (``link_inertial``)."""
        for j in range(k):
            for store, value in zip(self._per_link, self._link_geometry(j)):
                store.append(value)
        self._index_kinds()

    @property
    def _per_link(self) -> tuple[list, ...]:
        return (self.keypoints, self.face_areas, self.face_centres, self.normals, self.grasp_cells,
                self.point_cells, self.default_grasp)

    def _link_geometry(self, j: int) -> tuple:
        """Link ``j``'s entries of ``_per_link``, from its segment's points."""
        pts = self.belief.points[self.belief.segments[j]]
        axes, centre = _frame(pts, self.viewer)
        local = (pts - centre) @ axes.T
        lo, hi = local.min(axis=0), local.max(axis=0)
        corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
        cell = np.clip(((local[:, :2] - lo[:2]) / np.maximum(hi[:2] - lo[:2], 1e-9) * GRASP_GRID).astype(int),
                       0, GRASP_GRID - 1)
        return (corners @ axes + centre, float((hi[0] - lo[0]) * (hi[1] - lo[1])),
                centre + (0.5 * (lo[:2] + hi[:2])) @ axes[:2], axes[2], self._cells(pts, local, lo, hi),
                cell[:, 0] * GRASP_GRID + cell[:, 1], pts[np.argmin(np.linalg.norm(local[:, :2], axis=1))])

    def set_segment(self, link: int, mask: np.ndarray) -> None:
        """Replace ``link``'s segment by ``mask`` (N,) bool over the belief's points, in a copy of the belief
        (the episode's own stays as observed), and that link's geometry."""
        segments = self.belief.segments.copy()
        segments[link] = np.asarray(mask, bool)
        self.belief = dataclasses.replace(self.belief, segments=segments)
        for store, value in zip(self._per_link, self._link_geometry(link)):
            store[link] = value

    def _index_kinds(self) -> None:
        m, k = self.num_particles, self.num_links
        self.by_kind = {kind: [[i for i in range(m) if self.joints[i][j].kind == kind] for j in range(k)]
                        for kind in (PRISMATIC, REVOLUTE)}

    def set_joint(self, particle: int, link: int, joint: Joint, current: float) -> None:
        """Replace hypothesis ``particle``'s joint of ``link``; ``current``: its value at the observed pose."""
        self.joints[particle][link] = joint
        self.current[particle, link] = current
        self._index_kinds()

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

    def link_inertial(self, link: int, density: float, thickness: float) -> tuple[float, np.ndarray]:
        """(mass kg, world centre of mass (3,)) of ``link`` as a slab of its front face's box, ``thickness`` m
        deep behind the face, of ``density`` kg/m^3 (what the points say, at the belief's joint values)."""
        mass = density * self.face_areas[link] * thickness
        return mass, self.face_centres[link] - 0.5 * thickness * self.normals[link]

    def is_fixed(self, particle: int, link: int) -> bool:
        return self.joints[particle][link].kind == FIXED


class ActionSampler:
    """The action schema's sampler of controller parameters.

    Pulls: the grasp (u, v) comes, with probability ``mix``, from a grasp cell drawn in proportion to the
    affordance scores of the link's points in it (Where2Act's bias, the paper's Sec. V-A), else uniformly.
    ``point_scores``: (N,) actionability in [0, 1] of every belief point, or None (uniform grasps).
    Opens: the hypothesis the controller executes is drawn from ``open_weights`` (particle weights, set by
    the episode to the current belief: the controller is parameterised by what the robot believes), or
    uniformly over the initial particles when unset.
    """

    def __init__(self, model: ArticulatedModel, point_scores: np.ndarray | None = None, mix: float = 0.7):
        if not 0 <= mix <= 1:
            raise ValueError(f"ActionSampler.mix={mix} must be in [0, 1]")
        self.model, self.mix = model, mix
        self.open_cumulative: dict[tuple[int, int], tuple[list[int], np.ndarray]] = {}
        self.scores = None if point_scores is None else np.asarray(point_scores, np.float64)
        if self.scores is not None and self.scores.shape != (len(model.belief.points),):
            raise ValueError(f"ActionSampler: {self.scores.shape} scores for {len(model.belief.points)} belief points")
        self.cumulative = [self._grasp_cumulative(k) for k in range(model.num_links)]

    def _grasp_cumulative(self, k: int) -> np.ndarray | None:
        """Link ``k``'s cumulative grasp-cell distribution from the scores (None: uniform grasps)."""
        if self.scores is None:
            return None
        cells = self.model.point_cells[k]
        total = np.bincount(cells, self.scores[self.model.belief.segments[k]], minlength=GRASP_GRID ** 2)
        count = np.bincount(cells, minlength=GRASP_GRID ** 2)
        mean = np.where(count > 0, total / np.maximum(count, 1), 0.0)
        return np.cumsum(mean) / mean.sum() if mean.sum() > 0 else None

    def refresh_link(self, k: int) -> None:
        """Rebuild link ``k``'s grasp distribution after its segment changed (``ArticulatedModel.set_segment``)."""
        self.cumulative[k] = self._grasp_cumulative(k)

    def set_open_weights(self, weights: np.ndarray | None) -> None:
        """(M,) weights of the particles (None: uniform) for the Open controllers' hypothesis draws."""
        self.open_cumulative = {}
        if weights is None:
            return
        weights = np.asarray(weights, np.float64)
        for kind, per_link in self.model.by_kind.items():
            for link, ids in enumerate(per_link):
                w = weights[ids] if ids else np.zeros(0)
                if len(ids) and w.sum() > 0:
                    self.open_cumulative[(kind, link)] = (ids, np.cumsum(w) / w.sum())

    def __call__(self, prefix: tuple, rng) -> tuple[float, ...]:
        controller, link = prefix[0].split(":")
        link = int(link)
        if controller.startswith("Open"):
            kind = PRISMATIC if controller == "OpenDrawer" else REVOLUTE
            found = self.open_cumulative.get((kind, link))
            if found is None:
                return (rng.random() * (1.0 - 1e-9),)
            ids, cumulative = found
            pick = ids[min(int(np.searchsorted(cumulative, rng.random())), len(ids) - 1)]
            return (self.model.controller_param(kind, link, pick),)
        cumulative = self.cumulative[link]
        if cumulative is None or rng.random() >= self.mix:
            return (rng.random(), rng.random())
        cell = min(int(np.searchsorted(cumulative, rng.random())), GRASP_GRID ** 2 - 1)
        a, b = divmod(cell, GRASP_GRID)
        return ((a + rng.random()) / GRASP_GRID, (b + rng.random()) / GRASP_GRID)
