# A real PartNet-Mobility folder (a user's own copy, or one under ${paths.assets_dir}).
name: ${basename:${object.path}}
source: partnet_mobility
path: ${paths.assets_dir}/41083
density: 100.0  # the real meshes' convex hulls overfill: density 100 gives 41083 about 18 kg (docs/platform.md)
