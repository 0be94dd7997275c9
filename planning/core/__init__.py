"""The generative POMDP interface, particle beliefs, updaters and episode simulation."""
from planning.core.belief import ParticleBelief
from planning.core.pomdp import POMDP, StepResult
from planning.core.random_source import FastRandom
from planning.core.spaces import ActionSchema, ContinuousParam, DiscreteChoice

__all__ = [
    "ActionSchema",
    "ContinuousParam",
    "DiscreteChoice",
    "FastRandom",
    "POMDP",
    "ParticleBelief",
    "StepResult",
]
