# The head camera as the detector sees objects: zoomed to a 40 degree field of view, so the object fills more
# of the 128 px image (measured: docs/results.md, "Perception models").
# The render stage (the detector's datasets) and the belief stages default to it; the plan stage's execution
# camera stays `head`, and its detector beliefs view through the camera the checkpoint was trained with.
fovy_deg: 40.0
