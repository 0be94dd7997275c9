# Generated storage furniture, family "doors"; object i of a job uses generator seed object.seed + i.
name: doors
source: generated
generator:
  family: doors
