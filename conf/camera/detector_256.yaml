# The detector camera (conf/camera/detector.yaml: 40 degree field of view) at 256 x 256, for GPU-sized detectors.
fovy_deg: 40.0
width: 256
height: 256
