# Generated storage furniture, family "shelf"; object i of a job uses generator seed object.seed + i.
name: shelf
source: generated
generator:
  family: shelf
  rows: [2, 4]
