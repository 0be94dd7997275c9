# Preview stage: contact sheet of a render stage output folder.
defaults:
  - preview_schema
  - _self_
  - paths: default
  - hydra: default

dataset: ???
out: null
max_frames: 16
columns: 4
