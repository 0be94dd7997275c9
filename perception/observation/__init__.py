"""The point-cloud observation model (eq. 11) and visibility-aware prediction of what the camera sees."""
