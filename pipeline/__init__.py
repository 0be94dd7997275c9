"""Hydra stages: one module per stage, each a plain ``run(cfg)`` plus a thin ``@hydra.main``.

Only this package touches Hydra. Importing it registers the OmegaConf resolvers the configs use.
"""
from pipeline.hydra_setup import register_resolvers

register_resolvers()
