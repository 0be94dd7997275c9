# Generated storage furniture, family "drawers"; object i of a job uses generator seed object.seed + i.
name: drawers
source: generated
generator:
  family: drawers
  rows: [1, 4]
