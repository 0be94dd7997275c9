"""A belief from ground truth plus structured errors: the perception-free ablation and the physics tests.

Segments come from the true segmentation of one view (each movable link's visible points); particle 0
holds every true joint; each other particle, per link, keeps the truth with probability ``keep_true``
and otherwise errs like a confident detector: the axis tilted by an angle drawn from ``axis_error_deg``
(about the vertical, so the error stays in the plane the part moves in), or with probability ``type_flip``
the other joint type (a drawer as a door hinged at a front edge, a door as a drawer along its normal).
World frame, metres, radians.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from perception.assets.kinematics import joint_axes
from perception.belief.particles import PRISMATIC, REVOLUTE, KinematicBelief
from perception.config_checks import check_at_least, check_positive, check_unit_interval
from perception.world.camera import Frame
from perception.world.scene import CabinetWorld


@dataclass(frozen=True)
class OracleConfig:
    """How the oracle's wrong particles err."""

    num_particles: int = 20
    keep_true: float = 0.4
    """Probability a particle's joint of a link is the true one."""
    axis_error_deg: tuple[float, float] = (15.0, 40.0)
    """Range of the tilt of a wrong same-type hypothesis, degrees."""
    type_flip: float = 0.4
    """Probability a wrong hypothesis has the other joint type."""
    voxel: float = 0.01
    """Voxel edge of the observed cloud, metres."""

    def __post_init__(self) -> None:
        check_at_least(self, 1, "num_particles")
        check_unit_interval(self, "keep_true", "type_flip")
        check_positive(self, "voxel")


def _voxel_ids(points: np.ndarray, voxel: float) -> np.ndarray:
    return np.sort(np.unique(np.floor(points / voxel).astype(np.int64), axis=0, return_index=True)[1])


def _tilt(axis: np.ndarray, angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return rot @ axis


def oracle_belief(world: CabinetWorld, frame: Frame, config: OracleConfig, rng: np.random.Generator) -> KinematicBelief:
    """The oracle belief of ``world`` seen in ``frame`` (its joints at their current values)."""
    points, pix = frame.points_world()
    names = world.segmentation_ids()
    label = np.array([names.get(int(i), "") for i in frame.entity_ids[pix[:, 0], pix[:, 1]]])
    keep = (label != "") & (points[:, 2] > world.table_top + 0.005)
    points, label = points[keep].astype(np.float64), label[keep]
    ids = _voxel_ids(points, config.voxel)
    points, label = points[ids], label[ids]
    axes = joint_axes(world.desc, world.get_joint_positions(), world.base_pose())
    q = world.get_joint_positions()
    joints = [(j, jt) for j, jt in enumerate(world.desc.movable_joints) if (label == jt.child).sum() >= 10]
    if not joints:
        raise ValueError(f"{world.desc.name}: no movable link has 10 visible points in the view")
    eye = np.linalg.inv(frame.extrinsics)[:3, 3]
    m, k = config.num_particles, len(joints)
    out = {n: np.zeros((m, k) + s) for n, s in [("axis", (3,)), ("origin", (3,)), ("lower", ()), ("upper", ()),
                                                 ("current", ())]}
    joint_type = np.zeros((m, k), np.int64)
    segments = np.stack([label == jt.child for _, jt in joints])
    for col, (j, jt) in enumerate(joints):
        origin, axis = axes[jt.name]
        seg = points[segments[col]]
        centre = seg.mean(axis=0)
        truth_type = PRISMATIC if jt.type == "prismatic" else REVOLUTE
        for p in range(m):
            kind, a, o, lo, hi, cur = truth_type, axis, origin, jt.lower, jt.upper, q[j]
            if p > 0 and rng.random() >= config.keep_true:
                if rng.random() < config.type_flip:
                    kind, a, o, lo, hi, cur = _flipped(truth_type, seg, centre, eye)
                else:
                    sign = rng.choice([-1.0, 1.0])
                    a = _tilt(axis, sign * np.deg2rad(rng.uniform(*config.axis_error_deg)))
            joint_type[p, col] = kind
            out["axis"][p, col], out["origin"][p, col] = a, o
            out["lower"][p, col], out["upper"][p, col], out["current"][p, col] = lo, hi, cur
    return KinematicBelief(points, segments, np.array([0 if jt.type == "prismatic" else 1 for _, jt in joints]),
                           joint_type, out["axis"], out["origin"], out["lower"], out["upper"], out["current"],
                           np.zeros(m), frame.intrinsics[None], frame.extrinsics[None], frame.depth.shape,
                           {"source": "oracle", "object": world.desc.name,
                            "links": [jt.child for _, jt in joints]})


def _flipped(truth_type: int, seg: np.ndarray, centre: np.ndarray, eye: np.ndarray) -> tuple:
    """The other joint type for a face ``seg`` (n, 3): a hinge on a vertical front edge, or a slide along
    the face normal, both oriented so positive motion comes towards the viewer ``eye`` (3,)."""
    to_eye = eye - centre
    normal = np.array([to_eye[0], to_eye[1], 0.0])
    normal /= max(np.linalg.norm(normal), 1e-9)
    if truth_type == REVOLUTE:
        return PRISMATIC, normal, centre, 0.0, 0.3, 0.0
    side = np.cross([0.0, 0.0, 1.0], normal)
    edge = seg[np.argmin((seg - centre) @ side)]
    origin = np.array([edge[0], edge[1], centre[2]])
    axis = np.array([0.0, 0.0, 1.0])
    if np.cross(axis, centre - origin) @ normal < 0:
        axis = -axis
    return REVOLUTE, axis, origin, 0.0, np.pi / 2, 0.0
