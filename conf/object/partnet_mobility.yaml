# Real PartNet-Mobility objects: one folder (object.path=<folder>) or a set (object.root=<folder>: every
# subfolder holding a mobility.urdf, optionally only object.ids=[...]). Each is used through a real-size copy
# under objects_dir/real (perception/assets/real_size.py): scaled to its category's typical height (or
# object.height / object.scale), standing on the floor, weighing object.mass kg in all.
name: ${basename:${.path},${.root}}
source: partnet_mobility
path: null
root: null
ids: null
height: null
scale: null
mass: 6.5  # kg: the generated cabinets' median (ManipulationConfig.base_mass), so drags mean the same
on_floor: true
density: 100.0  # of an original folder's convex hulls (a real-size copy is weighed by object.mass instead)
