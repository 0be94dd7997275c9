"""Per-frame annotations: link masks and, per visible movable link, its class and joint (OPD-style).

Frames: ``*_world`` in the z-up world; ``*_camera`` in the OpenCV camera frame of the frame's extrinsics.
Units: metres and radians (joint values/limits as in the URDF).
"""
from __future__ import annotations

import numpy as np

from perception.assets.description import Joint, ObjectDescription
from perception.assets.kinematics import joint_axes
from perception.world.camera import Frame

CATEGORIES = ("drawer", "door", "lid")  # OPD's part classes; COCO ids are index + 1


def category_of(semantic: str | None, joint: Joint) -> str:
    """OPD class of a movable link from its PartNet semantic, falling back on the joint type."""
    text = (semantic or "").lower()
    for name in ("drawer", "door", "lid"):
        if name in text:
            return name
    return "drawer" if joint.type == "prismatic" else "door"


def link_index_lut(desc: ObjectDescription, seg_ids: dict[int, str]) -> np.ndarray:
    """(max_id + 1,) int16 lookup: segmentation entity id -> index into ``desc.links``, -1 elsewhere."""
    names = [link.name for link in desc.links]
    lut = np.full(max(seg_ids) + 1, -1, dtype=np.int16)
    for sid, name in seg_ids.items():
        lut[sid] = names.index(name)
    return lut


def link_mask(entity_ids: np.ndarray, lut: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """(H, W) int16 link index per pixel (-1: background, floor, table), written to ``out`` if given."""
    # One clipped gather through the lut with a trailing -1: ids past the lut land on it (background),
    # negative ids on entry 0, exactly as clip-then-mask would do, in one pass instead of four.
    padded = np.append(lut, np.int16(-1)).astype(np.int16, copy=False)
    return np.take(padded, entity_ids, mode="clip", out=out)


def movable_link_annotations(desc: ObjectDescription, frame: Frame, mask: np.ndarray, qpos: np.ndarray,
                             base_pose: np.ndarray, min_pixels: int = 1,
                             axes: dict[str, tuple[np.ndarray, np.ndarray]] | None = None) -> list[dict]:
    """One dict per movable link with at least ``min_pixels`` pixels in ``mask``.

    qpos: (J,) joint values in ``desc.movable_joints`` order; base_pose: (4, 4) world pose of the root;
    axes: ``joint_axes(desc, qpos, base_pose)`` where the caller already has it (one per joint configuration).
    """
    axes = joint_axes(desc, qpos, base_pose) if axes is None else axes
    rot, trans = frame.extrinsics[:3, :3], frame.extrinsics[:3, 3]
    counts = np.bincount(mask[mask >= 0].ravel(), minlength=len(desc.links))
    index = {link.name: i for i, link in enumerate(desc.links)}
    out = []
    for joint, value in zip(desc.movable_joints, qpos):
        li = index[joint.child]
        if counts[li] < min_pixels:
            continue
        hit = mask == li
        rows, cols = np.flatnonzero(hit.any(axis=1)), np.flatnonzero(hit.any(axis=0))  # sorted
        origin, axis = axes[joint.name]
        link = desc.links[li]
        out.append({
            "link": link.name,
            "link_index": li,
            "semantic": link.semantic,
            "category": category_of(link.semantic, joint),
            "joint": joint.name,
            "joint_type": joint.type,
            "origin_world": origin.tolist(),
            "axis_world": axis.tolist(),
            "origin_camera": (rot @ origin + trans).tolist(),
            "axis_camera": (rot @ axis).tolist(),
            "lower": joint.lower,
            "upper": joint.upper,
            "value": float(value),
            "pixels": int(counts[li]),
            "bbox_xywh": [int(cols[0]), int(rows[0]), int(cols[-1] - cols[0] + 1), int(rows[-1] - rows[0] + 1)],
        })
    return out
