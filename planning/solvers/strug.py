"""STRUG: Search with Task-Relevant Uncertainty Guidance (Curtis, Kaelbling & Jain, ICRA 2023).

Each decision (Algorithm 2):
1. draw M particles from the belief and find a max-reward open-loop plan on each, the particle taken as
   the true state with its noise fixed (``determinize``: the domain's heuristic planner, else generic UCT);
2. build the plan compatibility matrix S (M x M, Algorithm 1) with K rollouts per entry;
3. run a POMCPOW-style belief-tree search with Hierarchical Progressive Widening (Algorithm 3) whose
   reward is the domain reward plus beta * (TRU(b) - TRU(b')), TRU taken from the cached S (eq. 8) with the
   M root particles weighted by prior times the likelihood of each node's observation history.

Stated limits (as in the paper): eq. 8 needs the uncertain (latent) parameters static during an episode,
since the root particles are carried along histories by their own transitions and only reweighted; and
information-gathering actions must be reversible, since S is computed once at the root. Where a domain
declares ``static_latent = False`` (its state moves, and belief changes through the dynamics too),
``tru_estimator='auto'`` uses eq. 7 instead: S rebuilt on each node's own particles (``NodeTRUBonus``).
STRUG checks that the domain offers the ``obs_log_likelihood`` the particle weighting needs.
"""
from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass
from typing import ClassVar


from planning.core.belief import ParticleBelief
from planning.core.belief_reward import sample_root_particles
from planning.core.pomdp import POMDP, declares_static_latent, has_obs_likelihood
from planning.solvers.determinize import DeterminizedPlannerConfig, determinized_plan
from planning.solvers.pomcpow import POMCPOW, POMCPOWConfig
from planning.solvers.tru import NodeTRUBonus, TRUBonus, compatibility_matrix, task_relevant_uncertainty


@dataclass(frozen=True)
class STRUGConfig(POMCPOWConfig):
    """STRUG hyperparameters (also the Hydra schema of ``solver=strug``); search fields as POMCPOW's."""

    solver_name: ClassVar[str] = "strug"

    hpw: bool = True
    """Hierarchical Progressive Widening (Algorithm 3)."""
    beta: float = 0.1
    """Weight of the TRU-reduction bonus (TRU averaged over plans, reward^2 units). The paper's beta = 10
    rests on a TRU scale it does not state and over-gathers here; 0.1 comes from a sweep on the tiger
    domains (docs/results.md, "Choices that these numbers depend on")."""
    num_plan_particles: int = 20
    """M: particles that get their own determinized plan; S is M x M."""
    rollouts: int = 5
    """K: rollouts per entry of S."""
    plan_horizon: int | None = None
    """Longest per-particle plan; None uses the search's max_depth (either capped by ``steps_left``)."""
    use_domain_planner: bool = True
    """Use the domain's heuristic_plan where it has one (else the generic determinized UCT)."""
    planner_sims: int = 300
    """Simulations of the generic determinized planner per particle."""
    tru_mean_over_plans: bool = True
    """Divide eq. 6's sum over the M plans by M (the bonus weight becomes beta / M), so that beta means the
    same whatever M is; False keeps eq. 6's plain sum, whose bonus grows linearly with M."""
    tru_unbiased: bool | None = None
    """Correct TRU for the number of effective particles (see task_relevant_uncertainty), so a split that
    carries no task information earns no bonus on average; None: on under the node estimator, off under
    the root one (the setting of the Table I runs so far)."""
    min_ess_fraction: float = 0.0
    """Temper observation likelihoods so this fraction of the M root particles stays effective (0: exact)."""
    tru_estimator: str = "auto"
    """``root``: eq. 8, the root's S over reweighted root particles (exact only for a static latent; kept
    selectable as the ablation); ``node``: eq. 7, S rebuilt on each node's carried particles (needs the
    domain's heuristic_plan); ``auto``: ``node`` where the domain declares ``static_latent = False``,
    else ``root``."""
    node_plans: int = 4
    """Plans sampled per node matrix under ``tru_estimator=node`` (S is node_plans x M)."""
    bonus_realized: bool | None = None
    """As POMCPOW's (the realized, telescoping bonus); None: on under the node estimator (whose eq. 7
    estimates are noisy and re-drawn per child), off under the root one."""
    tru_common_noise: bool = True
    """Under ``tru_estimator=node``, execute plans with the same noise at every node of a decision (common
    random numbers), so a move that teaches nothing earns no bonus from estimation noise."""

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.beta < 0:
            raise ValueError(f"strug.beta must be >= 0, got {self.beta}")
        if self.num_plan_particles < 1:
            raise ValueError(f"strug.num_plan_particles must be >= 1, got {self.num_plan_particles}")
        if self.rollouts < 1:
            raise ValueError(f"strug.rollouts must be >= 1, got {self.rollouts}")
        if not 0.0 <= self.min_ess_fraction <= 1.0:
            raise ValueError(f"strug.min_ess_fraction must be in [0, 1], got {self.min_ess_fraction}")
        if self.plan_horizon is not None and self.plan_horizon < 1:
            raise ValueError(f"strug.plan_horizon must be >= 1, got {self.plan_horizon}")
        if self.tru_estimator not in ("auto", "root", "node"):
            raise ValueError(f"strug.tru_estimator={self.tru_estimator!r}, expected auto, root or node")
        if self.node_plans < 1:
            raise ValueError(f"strug.node_plans must be >= 1, got {self.node_plans}")


class STRUG:
    """``plan(belief, rng) -> (action, info)``; info has S, the root TRU, the chosen bonus and timings."""

    def __init__(self, domain: POMDP, config: STRUGConfig = STRUGConfig()) -> None:
        if not has_obs_likelihood(domain):
            raise ValueError(f"strug needs {domain.info.name}.obs_log_likelihood to weight root particles")
        static = declares_static_latent(domain)
        self.node_tru = config.tru_estimator == "node" or (config.tru_estimator == "auto" and static is False)
        if self.node_tru and not callable(getattr(domain, "heuristic_plan", None)):
            raise ValueError(f"strug.tru_estimator=node plans at every node: {domain.info.name} has no heuristic_plan")
        self.domain = domain
        self.config = config
        realized = self.node_tru if config.bonus_realized is None else config.bonus_realized
        self.search = POMCPOW(domain, dataclasses.replace(config, bonus_realized=realized))
        self.planner_config = DeterminizedPlannerConfig(sims=config.planner_sims)

    def plan(self, belief: ParticleBelief, rng) -> tuple[tuple, dict]:
        cfg = self.config
        horizon = belief.planning_horizon(cfg.plan_horizon or cfg.max_depth)
        t0 = time.perf_counter()
        root = sample_root_particles(belief, cfg.num_plan_particles, rng)
        plans = [
            determinized_plan(self.domain, s, horizon, rng, self.planner_config, cfg.use_domain_planner)
            for s in root.states
        ]
        t1 = time.perf_counter()
        S = compatibility_matrix(self.domain, plans, root.states, cfg.rollouts, rng)
        bonus_weight = cfg.beta / len(plans) if cfg.tru_mean_over_plans else cfg.beta
        t2 = time.perf_counter()
        if self.node_tru:
            bonus = NodeTRUBonus(
                self.search.model,  # the domain, stepping macro actions too when they are on
                beta=cfg.beta / min(cfg.node_plans, len(root.states)) if cfg.tru_mean_over_plans else cfg.beta,
                observation_samples=cfg.observation_samples,
                min_ess_fraction=cfg.min_ess_fraction,
                root=root,
                plan_indices=tuple(int(i) for i in rng.permutation(len(root.states))[: cfg.node_plans]),
                horizon=horizon,
                rng=rng,
                unbiased=cfg.tru_unbiased is not False,
                noise_seed=int(rng.integers(2**63)) if cfg.tru_common_noise else None,
            )
        else:
            bonus = TRUBonus(
                self.search.model,
                beta=bonus_weight,
                observation_samples=cfg.observation_samples,
                min_ess_fraction=cfg.min_ess_fraction,
                S=S,
                root=root,
                unbiased=bool(cfg.tru_unbiased),
            )
        action, info = self.search.search(belief, rng, bonus)
        t3 = time.perf_counter()
        info.update(
            S=S,
            root_tru=task_relevant_uncertainty(S, root.weights),
            tru_estimator="node" if self.node_tru else "root",
            plans=plans,
            seconds_per_particle_planning=t1 - t0,
            seconds_matrix=t2 - t1,
            seconds_search=t3 - t2,
        )
        return action, info
