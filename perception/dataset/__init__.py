"""Datasets made from the SAPIEN world: per-frame annotations, COCO export, atomic shards, the render job."""
