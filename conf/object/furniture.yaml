# Generated furniture with every randomisation on (issue 21): cabinets (mixed), tables with an apron of
# drawers, dressers (shallow drawers over doors); plinths/legs, tops, face frames (inset or overlay),
# panelled fronts, long/edge/cup/T handles, furniture palettes and procedural textures. Object i of a job
# uses generator seed object.seed + i. Render with lighting=random for training sets.
name: furniture
source: generated
generator:
  family: mixed
  families: [mixed, mixed, drawers, table, dresser, dresser]
  rows: [1, 4]
  height: [0.3, 1.0]
  handles: [bar, knob, recessed, long_bar, long_bar, edge_pull, cup, tbar]
  hinges: [left, right, left, right, top, bottom]
  base_probabilities: [0.35, 0.3]
  top_probability: 0.5
  frame_probability: 0.5
  overlay_probability: 0.5
  panel_probability: 0.4
  same_handle_probability: 0.7
  palette_probability: 0.7
  texture_probability: 0.5
