"""Perception: object assets, the SAPIEN world, datasets and (later) models and beliefs.

Never imports ``planning`` and never imports Hydra; everything takes plain arguments or dataclasses.
"""
