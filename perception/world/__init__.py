"""The SAPIEN world: articulation building, scene (floor, table, free-base object), cameras, ManiSkill env."""
