# Every path a stage reads or writes derives from here, never from the working directory.
root: ${repo_root:}
data_dir: ${paths.root}/data
# Real PartNet-Mobility folders (tests, real-asset evaluation); a user's own copy works the same way.
assets_dir: ${oc.env:STRUG_ASSETS,${paths.root}/../shared/assets/partnet_mobility}
