"""COCO-style export (instance masks as RLE via pycocotools) with OPD-style motion fields per instance."""
from __future__ import annotations

import numpy as np
from pycocotools import mask as mask_utils

from perception.dataset.annotate import CATEGORIES


def coco_document(frames: list[dict], masks: np.ndarray, image_names: list[str]) -> dict:
    """COCO dict for the frames of one shard.

    frames: per frame ``{"image_id", "links": [movable_link_annotations ...], "intrinsics", "extrinsics"}``;
    masks: (F, H, W) int16 link-index masks; image_names: file reference per frame.
    """
    images, annotations = [], []
    height, width = masks.shape[1:]
    for frame, mask, name in zip(frames, masks, image_names):
        images.append({"id": frame["image_id"], "file_name": name, "width": int(width), "height": int(height),
                       "intrinsics": frame["intrinsics"], "extrinsics": frame["extrinsics"]})
        for k, ann in enumerate(frame["links"]):
            binary = np.asfortranarray((mask == ann["link_index"]).view(np.uint8))  # bool is 0/1 bytes
            rle = mask_utils.encode(binary)
            rle["counts"] = rle["counts"].decode("ascii")
            annotations.append({
                "id": frame["image_id"] * 1000 + k + 1,  # unique while an image has < 1000 parts
                "image_id": frame["image_id"],
                "category_id": CATEGORIES.index(ann["category"]) + 1,
                "segmentation": rle,
                "area": float(ann["pixels"]),  # = mask_utils.area(rle): the pixels of the link
                "bbox": ann["bbox_xywh"],
                "iscrowd": 0,
                "motion": {  # OPD's fields, camera frame
                    "type": "translation" if ann["joint_type"] == "prismatic" else "rotation",
                    "axis": ann["axis_camera"],
                    "origin": ann["origin_camera"],
                    "state": ann["value"],
                    "range": [ann["lower"], ann["upper"]],
                    "part": ann["link"],
                },
            })
    categories = [{"id": i + 1, "name": name, "supercategory": "movable_part"} for i, name in enumerate(CATEGORIES)]
    return {"images": images, "annotations": annotations, "categories": categories}
