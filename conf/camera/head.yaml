# A robot head camera looking at the object on its table (azimuth 0 = facing the object's front).
# Fields and defaults: perception.world.camera.CameraConfig (width/height 128, fovy_deg 60,
# distance [1.3, 2.0] m, azimuth_deg [-45, 45], elevation_deg [10, 40], target_jitter 0.05 m).
{}
