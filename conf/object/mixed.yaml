# Generated storage furniture, family "mixed"; object i of a job uses generator seed object.seed + i.
name: mixed
source: generated
generator:
  family: mixed
