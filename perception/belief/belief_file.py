"""The belief file: one object's ``KinematicBelief`` with the object and views it was built for.

A ``.npz`` (numpy, no pickles; ``KinematicBelief.save`` writes it, format ``particles.FORMAT_VERSION``):
the fused cloud ``points`` (N, 3) and candidate links ``segments`` (K, N) / ``labels`` (K,); the M particles
``joint_type``, ``axis``, ``origin``, ``lower``, ``upper``, ``current`` (M, K[, 3]) and ``log_weights`` (M,);
the V views ``intrinsics`` (V, 3, 3), ``extrinsics`` (V, 4, 4, world -> OpenCV camera) and ``image_size``;
and ``meta``, a JSON string with ``format_version``, ``object`` {name, source, seed, folder: the
PartNet-Mobility folder the belief is of}, ``camera`` (the views' ``CameraConfig`` fields) and provenance
(detector checkpoint, config hash, seconds). View 0 is where the robot's head stood: the plan stage executes
from there. World frame, metres, radians.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from perception.belief.particles import KinematicBelief

REQUIRED_META = ("object", "camera")
"""The ``meta`` entries a plan-ready belief file must hold (``object`` with its ``folder``)."""


@dataclass(frozen=True)
class BeliefFile:
    """A loaded belief file: the belief, its object's folder and the file it came from."""

    belief: KinematicBelief
    object_folder: Path
    path: Path


def load_belief_file(path: str | Path) -> BeliefFile:
    """Read a belief file; an unknown ``format_version`` or a missing entry is a ValueError naming it."""
    path = Path(path)
    belief = KinematicBelief.load(path)
    missing = [k for k in REQUIRED_META if k not in belief.meta]
    if not missing and "folder" not in belief.meta["object"]:
        missing = ["object.folder"]
    if missing:
        raise ValueError(f"{path}: meta has no {missing}; not a belief file of `python -m pipeline.belief`")
    folder = Path(belief.meta["object"]["folder"])
    if not (folder / "mobility.urdf").is_file():
        raise FileNotFoundError(f"{path}: its object folder {folder} has no mobility.urdf (rebuild the belief "
                                "where the object is)")
    return BeliefFile(belief, folder, path)


def belief_files(path: str | Path | list) -> list[Path]:
    """``[path]`` for a belief file, a folder's ``*.npz`` in name order for a folder (at least one); a list of
    files and folders gives theirs, in list order."""
    if isinstance(path, (list, tuple)):
        if not path:
            raise FileNotFoundError("belief=[]: give a belief file or folder (or a list of them)")
        return [f for p in path for f in belief_files(p)]
    path = Path(path)
    if path.is_file():
        return [path]
    if path.is_dir():
        files = sorted(path.glob("*.npz"))
        if files:
            return files
        raise FileNotFoundError(f"belief={path}: a folder without belief files (*.npz)")
    raise FileNotFoundError(f"belief={path}: expected oracle, detector, a belief file or a folder of them")
