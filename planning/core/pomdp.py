"""The generative POMDP interface every solver sees (as POMDPs.jl's generative model).

A domain implements ``POMDP``. Solvers call only these members; domains never call solvers.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Hashable, NamedTuple, Protocol, runtime_checkable

from planning.core.spaces import Action, ActionSchema

State = Any
Observation = Hashable


class StepResult(NamedTuple):
    """What ``POMDP.step`` returns."""

    next_state: State
    observation: Observation
    reward: float
    done: bool


@dataclass(frozen=True)
class DomainInfo:
    """Static facts about a domain that solvers and the evaluate stage read."""

    name: str
    discount: float
    max_steps: int
    reward_range: tuple[float, float]
    continuous_observations: bool

    def __post_init__(self) -> None:
        validate_horizon(self.name, self.discount, self.max_steps)
        lo, hi = self.reward_range
        if not lo <= hi:
            raise ValueError(f"{self.name}: reward_range {self.reward_range} must have low <= high")


def validate_horizon(name: str, discount: float, max_steps: int) -> None:
    """Raise ValueError naming the field if ``discount`` is outside (0, 1] or ``max_steps`` < 1."""
    if not 0.0 < discount <= 1.0:
        raise ValueError(f"{name}: discount (gamma) must be in (0, 1], got {discount}")
    if int(max_steps) != max_steps or max_steps < 1:
        raise ValueError(f"{name}: max_steps must be an integer >= 1, got {max_steps}")


@runtime_checkable
class POMDP(Protocol):
    """A generative POMDP.

    ``rng`` arguments are ``numpy.random.Generator`` or the buffered ``FastRandom`` over one; domains use
    only ``random()``, ``normal(loc, scale)``, ``standard_normal()`` and ``integers(n)`` on it.
    """

    info: DomainInfo
    action_schema: ActionSchema

    def sample_initial_state(self, rng) -> State:
        """One draw from the initial state distribution b0."""
        ...

    def step(self, state: State, action: Action, rng) -> StepResult:
        """Sample (s', o, r, done) from the generative model G(s, a)."""
        ...

    def is_terminal(self, state: State) -> bool:
        """True once an episode has ended in ``state`` (no further reward is possible)."""
        ...


def obs_log_likelihood(domain: POMDP, obs: Observation, next_state: State, action: Action) -> float | None:
    """The domain's explicit log Z(o | s', a) if it offers one, else None (use exact matching)."""
    fn = getattr(domain, "obs_log_likelihood", None)
    return None if fn is None else fn(obs, next_state, action)


def declares_static_latent(domain: POMDP) -> bool | None:
    """The domain's optional ``static_latent`` declaration: True if its hidden state never changes during an
    episode except as a known function of the actions taken (so a particle carried along a history keeps
    its identity), False if it moves (noise, clipping), None if the domain does not say."""
    value = getattr(domain, "static_latent", None)
    if value is not None and not isinstance(value, bool):
        raise TypeError(f"{domain.info.name}.static_latent must be a bool, got {value!r}")
    return value


def has_obs_likelihood(domain: POMDP) -> bool:
    """True when the domain supplies ``obs_log_likelihood`` (continuous observations)."""
    return callable(getattr(domain, "obs_log_likelihood", None))
