"""The render stage's shards as detector samples (images, Mask R-CNN targets, motion targets).

A dataset directory holds ``manifest.json`` and ``shards/shard_XXXXX/{frames.npz, annotations.json}``
(``perception.dataset``). Per part (a movable link with at least ``min_pixels`` visible pixels):
``boxes`` (N, 4) xyxy pixels, ``labels`` (N,) category + 1, ``masks`` (N, H, W) uint8,
``motion_type`` (N,) index into ``MOTION_TYPES``, ``axis`` (N, 3) unit, camera frame,
``origin`` (N, 3) camera frame, metres: the point of the joint axis line closest to the part's visible
centroid (any point of the line is a valid origin; this one is canonical and near the part).
Per image: ``intrinsics`` (3, 3), ``diagonal``, the world-AABB diagonal of the object's visible points
(metres; OPD's origin threshold is a fraction of it), and ``semantic`` (H, W) int64, the per-pixel class
of the auxiliary segmentation loss: 0 not the object, 1 the object's body, 2 + category index on every
movable link's pixels (``SEMANTIC_CLASSES``; small parts included), and ``boundary`` (H, W) uint8, the
pixels next to another link or the background (``link_boundary``).

``TrainingSet`` concatenates several such directories into one training set (``dataset=[a,b]`` of
``pipeline.train_detector``); they must agree on the camera optics (``CAMERA_OPTICS``).
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np
import torch

from perception.dataset.annotate import CATEGORIES
from perception.detector.config import MOTION_TYPES

SEMANTIC_CLASSES = ("background", "body", *CATEGORIES)
"""Classes of the ``semantic`` target (``DetectorConfig.semantic_head``)."""

_TYPE_INDEX = {"prismatic": 0, "revolute": 1, "continuous": 1, "fixed": 2}

CAMERA_OPTICS = ("width", "height", "fovy_deg", "near", "far")
"""``CameraConfig`` fields the datasets of one training set must share: the image and its intrinsics, and
what the checkpoint's recorded camera tells later stages (``training_camera``); pose ranges may differ."""


class DatasetError(ValueError):
    """A dataset directory that is not a render-stage dataset (the message names the path)."""


def read_manifest(root: Path, command: str = "pipeline.render") -> dict:
    """``manifest.json`` of ``root``, or ``DatasetError`` saying what is missing; ``command``: the stage
    that writes such a dataset (named in the message)."""
    root = Path(root)
    path = root / "manifest.json"
    if not root.is_dir():
        raise DatasetError(f"dataset={root}: no such directory (make one with `python -m {command}`)")
    if not path.is_file():
        raise DatasetError(f"dataset={root}: no manifest.json there; expected a `python -m {command}` "
                           "output directory (manifest.json + shards/)")
    manifest = json.loads(path.read_text())
    if not manifest.get("shards"):
        raise DatasetError(f"{path}: lists no complete shard; rerun `python -m {command}` to finish it")
    if manifest.get("frames") == 0:
        raise DatasetError(f"{path}: its complete shards hold 0 frames; make a dataset with frames "
                           f"(`python -m {command}` into another out_dir)")
    return manifest


def back_project(depth: np.ndarray, rows: np.ndarray, cols: np.ndarray, k: np.ndarray) -> np.ndarray:
    """(N, 3) OpenCV-camera points of pixels (rows, cols) with ``depth`` (H, W) metres (as ``Frame``)."""
    z = depth[rows, cols]
    return np.stack([(cols + 0.5 - k[0, 2]) * z / k[0, 0], (rows + 0.5 - k[1, 2]) * z / k[1, 1], z], axis=1)


def closest_point_on_line(origin: np.ndarray, axis: np.ndarray, point: np.ndarray) -> np.ndarray:
    """(3,) point of the line ``origin + t * axis`` closest to ``point``."""
    axis = axis / np.linalg.norm(axis)
    return origin + ((point - origin) @ axis) * axis


@dataclass
class Sample:
    image: torch.Tensor
    """(C, H, W) float32: RGB in [0, 1], then depth * depth_scale when C == 4."""
    target: dict
    """Mask R-CNN + motion targets (module docstring)."""
    image_id: int
    object: str


class ShardDataset(torch.utils.data.Dataset):
    """Every frame of a render-stage dataset, held in memory (128 px: ~150 kB a frame)."""

    def __init__(self, root: str | Path, image_size: int, in_channels: int = 3, depth_scale: float = 0.5,
                 min_pixels: int = 16):
        self.root = Path(root)
        self.manifest = read_manifest(self.root)
        self.in_channels, self.depth_scale, self.min_pixels = in_channels, depth_scale, min_pixels
        rgb, depth, mask, frames = [], [], [], []
        for shard in self.manifest["shards"]:
            folder = self.root / shard["path"]
            with np.load(folder / "frames.npz") as data:
                rgb.append(data["rgb"])
                depth.append(data["depth"])
                mask.append(data["mask"])
            frames += json.loads((folder / "annotations.json").read_text())["frames"]
        self.rgb, self.depth, self.mask = np.concatenate(rgb), np.concatenate(depth), np.concatenate(mask)
        self.frames = frames
        h, w = self.rgb.shape[1:3]
        if (h, w) != (image_size, image_size):
            raise DatasetError(f"dataset={self.root}: images are {h}x{w}, the model expects "
                               f"{image_size}x{image_size} (model.image_size); render with camera.width="
                               f"{image_size} camera.height={image_size} or pick a matching model")

    def __len__(self) -> int:
        return len(self.frames)

    def type_counts(self) -> torch.Tensor:
        """(len(CATEGORIES) + 1, len(MOTION_TYPES)) counts of (category + 1, motion type) over the annotated
        parts of every frame (row 0, the background, stays zero): ``PartDetector.type_counts``."""
        counts = torch.zeros(len(CATEGORIES) + 1, len(MOTION_TYPES))
        for frame in self.frames:
            for ann in frame["links"]:
                counts[CATEGORIES.index(ann["category"]) + 1, _TYPE_INDEX[ann["joint_type"]]] += 1
        return counts

    def image(self, i: int) -> torch.Tensor:
        img = torch.from_numpy(self.rgb[i]).permute(2, 0, 1).float() / 255.0
        if self.in_channels == 4:
            img = torch.cat([img, torch.from_numpy(self.depth[i])[None] * self.depth_scale])
        return img

    def target(self, i: int) -> dict:
        frame, mask, depth = self.frames[i], self.mask[i], self.depth[i]
        k = np.asarray(frame["intrinsics"], dtype=np.float64)
        ext = np.asarray(frame["extrinsics"])
        rows, cols = np.nonzero(mask >= 0)
        diagonal = 0.0
        if len(rows):
            pts = back_project(depth, rows, cols, k)
            world = (pts - ext[:3, 3]) @ ext[:3, :3]  # camera -> world: R^T (p - t)
            diagonal = float(np.linalg.norm(world.max(0) - world.min(0)))
        boxes, labels, masks, types, axes, origins = [], [], [], [], [], []
        semantic = (mask >= 0).astype(np.int64)
        for ann in frame["links"]:
            part = mask == ann["link_index"]
            semantic[part] = 2 + CATEGORIES.index(ann["category"])
            if part.sum() < self.min_pixels:
                continue
            r, c = np.nonzero(part)
            centroid = back_project(depth, r, c, k).mean(0)
            axis = np.asarray(ann["axis_camera"])
            boxes.append([c.min(), r.min(), c.max() + 1, r.max() + 1])
            labels.append(CATEGORIES.index(ann["category"]) + 1)
            masks.append(part)
            types.append(_TYPE_INDEX[ann["joint_type"]])
            axes.append(axis / np.linalg.norm(axis))
            origins.append(closest_point_on_line(np.asarray(ann["origin_camera"]), axis, centroid))
        h, w = mask.shape
        return {
            "boxes": torch.tensor(np.array(boxes, dtype=np.float32).reshape(-1, 4)),
            "labels": torch.tensor(labels, dtype=torch.int64),
            "masks": torch.from_numpy(np.array(masks, dtype=np.uint8).reshape(-1, h, w)),
            "motion_type": torch.tensor(types, dtype=torch.int64),
            "axis": torch.tensor(np.array(axes, dtype=np.float32).reshape(-1, 3)),
            "origin": torch.tensor(np.array(origins, dtype=np.float32).reshape(-1, 3)),
            "intrinsics": torch.tensor(k, dtype=torch.float32),
            "diagonal": torch.tensor(diagonal, dtype=torch.float32),
            "semantic": torch.from_numpy(semantic),
            "boundary": torch.from_numpy(link_boundary(mask)),
        }

    def __getitem__(self, i: int) -> Sample:
        return Sample(self.image(i), self.target(i), int(self.frames[i]["image_id"]), self.frames[i]["object"])


class TrainingSet(torch.utils.data.Dataset):
    """The frames of one or more render-stage datasets as one training set, concatenated in the given order
    (index ``i`` of one dataset is index ``i`` of its ``ShardDataset``). The datasets must agree on the camera
    optics (``CAMERA_OPTICS`` of their manifests' ``camera``, and so the intrinsics) and annotate only
    ``CATEGORIES``; ``DatasetError`` names the one that differs from the first, before any frame is loaded
    (the category check: once its frames are). ``type_counts`` sums over all of them."""

    def __init__(self, roots: str | Path | Sequence[str | Path], image_size: int, in_channels: int = 3,
                 depth_scale: float = 0.5, min_pixels: int = 16):
        self.roots = [Path(roots)] if isinstance(roots, (str, Path)) else [Path(r) for r in roots]
        check_compatible(self.roots)
        self.parts = [ShardDataset(r, image_size, in_channels, depth_scale, min_pixels) for r in self.roots]
        k0 = np.asarray(self.parts[0].frames[0]["intrinsics"])
        for part in self.parts:
            for frame in part.frames:
                unknown = {ann["category"] for ann in frame["links"]} - set(CATEGORIES)
                if unknown:
                    raise DatasetError(f"dataset={part.root}: frame {frame['image_id']} annotates categories "
                                       f"{sorted(unknown)}, not among the detector's {list(CATEGORIES)}")
            k = np.asarray(part.frames[0]["intrinsics"])
            if k.shape != k0.shape or not np.allclose(k, k0):
                raise DatasetError(f"dataset={part.root}: intrinsics {k.tolist()} differ from {k0.tolist()} of the "
                                   f"first dataset {self.roots[0]}; render them with the same camera.*")
        self.offsets = np.cumsum([0] + [len(p) for p in self.parts])

    @property
    def manifests(self) -> list[dict]:
        return [p.manifest for p in self.parts]

    @property
    def camera(self) -> dict | None:
        """The first dataset's render camera (``CameraConfig`` fields; the others share its optics)."""
        return self.parts[0].manifest["config"].get("camera")

    def __len__(self) -> int:
        return int(self.offsets[-1])

    def locate(self, i: int) -> tuple[ShardDataset, int]:
        """The dataset holding frame ``i`` and the frame's index in it."""
        if not 0 <= i < len(self):
            raise IndexError(f"frame {i} of a training set of {len(self)}")
        d = int(np.searchsorted(self.offsets, i, side="right")) - 1
        return self.parts[d], i - int(self.offsets[d])

    def type_counts(self) -> torch.Tensor:
        """``ShardDataset.type_counts`` summed over the datasets (the prior of ``PartDetector.type_counts``)."""
        return sum((p.type_counts() for p in self.parts[1:]), self.parts[0].type_counts())

    def image(self, i: int) -> torch.Tensor:
        part, j = self.locate(i)
        return part.image(j)

    def __getitem__(self, i: int) -> Sample:
        part, j = self.locate(i)
        return part[j]


def check_compatible(roots: Sequence[str | Path], command: str = "pipeline.render") -> list[dict]:
    """The manifests of ``roots`` (``read_manifest``; ``command``: the stage that writes such datasets), or
    ``DatasetError`` naming the first dataset whose camera optics differ from the first one's (one training
    set; cheap: reads the manifests only)."""
    if not roots:
        raise DatasetError("dataset=[]: give a dataset directory (or a list of them)")
    manifests = [read_manifest(r, command) for r in roots]
    first = optics(manifests[0])
    for root, manifest in zip(roots[1:], manifests[1:]):
        if optics(manifest) != first:
            raise DatasetError(f"dataset={root}: camera {optics(manifest)} differs from {first} of the first "
                               f"dataset {roots[0]}; a training set's datasets must share the camera's "
                               f"{', '.join(CAMERA_OPTICS)} (make them with the same camera.*)")
    return manifests


def dataset_hash(manifests: Sequence[dict]) -> str | list[str]:
    """What a checkpoint records of its training set: one dataset's config hash (a string, as checkpoints
    written before dataset lists), or the list of them."""
    hashes = [m["config_hash"] for m in manifests]
    return hashes[0] if len(hashes) == 1 else hashes


def optics(manifest: dict) -> dict | None:
    """The ``CAMERA_OPTICS`` of a manifest's render camera (None where the manifest records no camera)."""
    camera = manifest.get("config", {}).get("camera")
    return None if camera is None else {k: camera.get(k) for k in CAMERA_OPTICS}


def link_boundary(mask: np.ndarray) -> np.ndarray:
    """(H, W) uint8: 1 on pixels with a 4-neighbour of another link (or of the background), else 0."""
    edge = np.zeros(mask.shape, dtype=bool)
    vertical, horizontal = mask[1:] != mask[:-1], mask[:, 1:] != mask[:, :-1]
    edge[1:] |= vertical
    edge[:-1] |= vertical
    edge[:, 1:] |= horizontal
    edge[:, :-1] |= horizontal
    return edge.astype(np.uint8)


def mirror(image: torch.Tensor, target: dict) -> tuple[torch.Tensor, dict]:
    """The left-right mirror image of a sample and its targets (a mirrored cabinet is still a cabinet).

    Exact for a centred principal point (the world's cameras): pixel column ``u -> W - u`` is camera
    ``x -> -x``, so axes and origins negate their x; boxes and masks flip; the intrinsics stay."""
    k = target["intrinsics"]
    width = image.shape[-1]
    if abs(float(k[0, 2]) - width / 2) > 1e-3:
        raise ValueError(f"mirror needs a centred principal point; cx={float(k[0, 2])} for width {width}")
    boxes = target["boxes"].clone()
    boxes[:, [0, 2]] = width - target["boxes"][:, [2, 0]]
    sign = torch.tensor([-1.0, 1.0, 1.0])
    out = target | {"boxes": boxes, "masks": target["masks"].flip(-1),
                    "axis": target["axis"] * sign, "origin": target["origin"] * sign}
    for key in ("semantic", "boundary"):
        if key in target:
            out[key] = target[key].flip(-1)
    return image.flip(-1), out


def collate(samples: list[Sample]) -> tuple[torch.Tensor, list[dict]]:
    """(B, C, H, W) images and the list of targets."""
    return torch.stack([s.image for s in samples]), [s.target for s in samples]


assert len(MOTION_TYPES) == 3 and MOTION_TYPES[_TYPE_INDEX["fixed"]] == "fixed"
