"""A particle belief over kinematic models of one object: the file the belief stage writes and planning reads.

Every particle is a complete hypothesis of the object's movable links. The link *segments* (which observed
points belong to which candidate movable link) come from detections associated across views and are
shared by all particles; what differs per particle is each link's joint: type, axis, origin, limits and
current value. Type ``fixed`` means "this segment does not move" (a false detection, or a shelf's panel).
All geometry is world frame (z up), metres and radians.
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from perception.config_checks import strict_dumps
from perception.observation.prediction import JointHypothesis, LinkHypothesis
from perception.observation.visibility import PinholeCamera

JOINT_TYPES = ("prismatic", "revolute", "fixed")
"""Index order of ``KinematicBelief.joint_type`` (the detector's ``MOTION_TYPES``)."""
PRISMATIC, REVOLUTE, FIXED = range(3)
FORMAT_VERSION = 2
"""Version of the file ``save`` writes and ``load`` reads (``perception.belief.belief_file`` describes it);
2: ``meta`` holds the ``object`` and ``camera`` the belief was built for."""


@dataclass(frozen=True)
class KinematicBelief:
    """M weighted particles over K candidate movable links of one observed object.

    points: (N, 3) float64 fused observed cloud (world). segments: (K, N) bool membership of each candidate
    link. labels: (K,) int64 semantic class (``perception.detector`` categories: 0 drawer, 1 door, 2 lid).
    joint_type: (M, K) int64 index into ``JOINT_TYPES``. axis: (M, K, 3) unit. origin: (M, K, 3) a point on
    the axis (revolute; for prismatic the segment centroid). lower / upper / current: (M, K) joint limits
    and value in the observed state (metres or radians; current lies in [lower, upper]). log_weights: (M,).
    intrinsics (V, 3, 3) / extrinsics (V, 4, 4) world -> OpenCV camera / image_size (H, W) of the views.
    meta: JSON-serialisable provenance (object, config hash, detector checkpoint, ...).
    """

    points: np.ndarray
    segments: np.ndarray
    labels: np.ndarray
    joint_type: np.ndarray
    axis: np.ndarray
    origin: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    current: np.ndarray
    log_weights: np.ndarray
    intrinsics: np.ndarray
    extrinsics: np.ndarray
    image_size: tuple[int, int]
    meta: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        points = np.asarray(self.points, np.float64)
        if points.ndim != 2 or points.shape[1] != 3 or len(points) == 0:
            raise ValueError(f"KinematicBelief.points has shape {points.shape}, expected (N >= 1, 3)")
        segments = np.asarray(self.segments, bool)
        if segments.ndim != 2 or segments.shape[1] != len(points) or segments.shape[0] == 0:
            raise ValueError(f"KinematicBelief.segments has shape {segments.shape}, expected (K >= 1, {len(points)})")
        empty = np.nonzero(~segments.any(axis=1))[0]
        if len(empty):
            raise ValueError(f"KinematicBelief: candidate links {empty.tolist()} have no points")
        m, k = np.asarray(self.joint_type).shape if np.ndim(self.joint_type) == 2 else (-1, -1)
        if m <= 0 or k != segments.shape[0]:
            raise ValueError(f"KinematicBelief.joint_type has shape {np.shape(self.joint_type)}, "
                             f"expected (M >= 1, {segments.shape[0]})")
        shapes = {"axis": (m, k, 3), "origin": (m, k, 3), "lower": (m, k), "upper": (m, k), "current": (m, k),
                  "log_weights": (m,), "labels": (k,)}
        for name, shape in shapes.items():
            if np.shape(getattr(self, name)) != shape:
                raise ValueError(f"KinematicBelief.{name} has shape {np.shape(getattr(self, name))}, expected {shape}")
        joint_type = np.asarray(self.joint_type, np.int64)
        if joint_type.min() < 0 or joint_type.max() >= len(JOINT_TYPES):
            raise ValueError(f"KinematicBelief.joint_type values must index {JOINT_TYPES}")
        axis = np.asarray(self.axis, np.float64)
        norm = np.linalg.norm(axis, axis=-1, keepdims=True)
        if not (norm > 1e-9).all():
            raise ValueError("KinematicBelief.axis has zero-length axes")
        lower, upper = np.asarray(self.lower, np.float64), np.asarray(self.upper, np.float64)
        if (lower > upper).any():
            raise ValueError("KinematicBelief: some lower limits exceed their upper limits")
        if not np.isfinite(self.log_weights).any():
            raise ValueError("KinematicBelief.log_weights: no particle has a finite weight")
        v = np.shape(self.extrinsics)[0] if np.ndim(self.extrinsics) == 3 else -1
        if np.shape(self.intrinsics) != (v, 3, 3) or np.shape(self.extrinsics) != (v, 4, 4) or v < 1:
            raise ValueError(f"KinematicBelief: intrinsics {np.shape(self.intrinsics)} / extrinsics "
                             f"{np.shape(self.extrinsics)} must be (V >= 1, 3, 3) / (V, 4, 4)")
        for name, value in [("points", points), ("segments", segments), ("joint_type", joint_type),
                            ("axis", axis / norm), ("origin", np.asarray(self.origin, np.float64)),
                            ("lower", lower), ("upper", upper),
                            ("current", np.clip(np.asarray(self.current, np.float64), lower, upper)),
                            ("labels", np.asarray(self.labels, np.int64)),
                            ("log_weights", np.asarray(self.log_weights, np.float64)),
                            ("intrinsics", np.asarray(self.intrinsics, np.float64)),
                            ("extrinsics", np.asarray(self.extrinsics, np.float64)),
                            ("image_size", tuple(int(s) for s in self.image_size))]:
            object.__setattr__(self, name, value)

    @property
    def num_particles(self) -> int:
        return self.joint_type.shape[0]

    @property
    def num_links(self) -> int:
        return self.segments.shape[0]

    def weights(self) -> np.ndarray:
        """(M,) normalised particle weights."""
        w = np.exp(self.log_weights - self.log_weights.max())
        return w / w.sum()

    def joint(self, p: int, k: int) -> JointHypothesis | None:
        """Particle ``p``'s joint of candidate link ``k``; None when it hypothesises the link fixed."""
        kind = int(self.joint_type[p, k])
        if kind == FIXED:
            return None
        return JointHypothesis(JOINT_TYPES[kind], self.axis[p, k], self.origin[p, k], float(self.lower[p, k]),
                               float(self.upper[p, k]), float(self.current[p, k]))

    def link(self, p: int, k: int) -> LinkHypothesis | None:
        """Particle ``p``'s hypothesis of link ``k`` as the observation model takes it (None if fixed)."""
        joint = self.joint(p, k)
        return None if joint is None else LinkHypothesis(self.segments[k], joint)

    def camera(self, v: int = 0) -> PinholeCamera:
        """View ``v``'s pinhole camera."""
        return PinholeCamera(self.intrinsics[v], self.extrinsics[v], self.image_size[1], self.image_size[0])

    def subset(self, particles: np.ndarray) -> "KinematicBelief":
        """A belief holding only ``particles`` (indices, M'), same segments and views."""
        idx = np.asarray(particles, np.int64)
        return KinematicBelief(self.points, self.segments, self.labels, self.joint_type[idx], self.axis[idx],
                               self.origin[idx], self.lower[idx], self.upper[idx], self.current[idx],
                               self.log_weights[idx], self.intrinsics, self.extrinsics, self.image_size, self.meta)

    # --- files ---------------------------------------------------------------------------------------
    def save(self, path: str | Path) -> Path:
        """Write ``path`` (.npz) atomically (temporary file, then rename)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.name + ".tmp.npz")
        arrays = {name: getattr(self, name) for name in ARRAY_FIELDS}
        np.savez_compressed(tmp, **arrays, image_size=np.array(self.image_size),
                            meta=np.array(strict_dumps({"format_version": FORMAT_VERSION, **self.meta})))
        tmp.replace(path)
        return path

    @classmethod
    def load(cls, path: str | Path) -> "KinematicBelief":
        """Read a file written by ``save``; a missing file or field is a ValueError naming it."""
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"belief file {path} does not exist (run `python -m pipeline.belief` first)")
        with np.load(path, allow_pickle=False) as data:
            missing = [n for n in ARRAY_FIELDS + ("image_size", "meta") if n not in data.files]
            if missing:
                raise ValueError(f"{path}: not a belief file, missing fields {missing}")
            meta = json.loads(str(data["meta"]))
            if meta.get("format_version") != FORMAT_VERSION:
                raise ValueError(f"{path}: belief format_version {meta.get('format_version')} is not supported (this "
                                 f"code reads {FORMAT_VERSION}); rebuild it with `python -m pipeline.belief`")
            return cls(**{n: data[n] for n in ARRAY_FIELDS}, image_size=tuple(data["image_size"].tolist()), meta=meta)


ARRAY_FIELDS = ("points", "segments", "labels", "joint_type", "axis", "origin", "lower", "upper", "current",
                "log_weights", "intrinsics", "extrinsics")
