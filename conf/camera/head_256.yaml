# The head camera at 256 x 256 (other fields: perception.world.camera.CameraConfig).
width: 256
height: 256
