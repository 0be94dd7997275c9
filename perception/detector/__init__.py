"""OPD-style link/joint detector: Mask R-CNN plus per-part motion heads (type, axis, origin), camera frame."""
