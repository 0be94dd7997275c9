"""pomdpplanners 0.6.0's POMCPOW on LightDark1D; prints one JSON line (run by ``planner_speed.py``).

Runs in its own venv (``benchmarks/.venv-pomdpplanners``, made by ``planner_speed.py --setup``), never in
the project's: pomdpplanners is a point of comparison, not a dependency, and this imports nothing of the
project.

The model is the project's ``planning/domains/lightdark1d.py`` written in pomdpplanners' ``Environment``
API (pomdpplanners' own light-dark environments are 2-D grids, a different problem): state (y, done),
actions -1 / 0 / +1 (unit moves; 0 stops and ends the episode with +10 if |y| < 1, else -10), observation
y' + N(0, s(y')^2) with s(y) = |y - 5| / sqrt(2) + 0.01, discount 0.9, at most 100 steps, y0 ~ N(2, 3^2).
Belief between steps: 1000 particles, likelihood weighting with systematic resampling when ESS < 500, and
the project's reinvigoration (y ~ N(o, s(o)^2)) when no particle explains the observation.

Hyperparameters against ours (``LIGHTDARK_POMCPOW`` in planner_speed.py):
- match: 1000 simulations a decision; UCB c = 10; observation widening k_o = 2, alpha_o = 0.05 (same test:
  a new observation child while children <= k_o N(ha)^alpha_o, else an existing one drawn by its count);
  depth: a simulation takes at most min(50, steps left) steps (``depth`` = that - 1: pomdpplanners stops
  at depth > ``depth``); rollout: the same heuristic (round(|y|) unit moves toward 0, then stop; only moves
  if the goal is out of reach), run through the environment's ``sample_next_step``, discounted, for the
  steps left below the leaf; final action: highest Q.
- cannot match exactly: actions. Ours tries all 3 actions at every node; pomdpplanners only has action
  progressive widening, so k_a = 2.5, alpha_a = 0 draws actions (``DiscreteActionSampler``) until the node
  holds all 3, then picks by UCB (a draw of an action it already has spends that simulation on it). Random
  streams: pomdpplanners draws from Python's global ``random`` (seeded per episode), so no episode is the
  same draw as ours.

The observation-weighting bug of 0.6.0: ``POMCPOW._simulate_state_path`` weights the particle it appends
to the chosen observation node by Z(o_generated | s'), the observation this simulation generated, also
when widening is closed and it picked an existing node with another observation. The fix (the default
here; ``--unfixed`` runs it as shipped) is a subclass whose ``_simulate_state_path`` is the shipped one
with that one argument changed to the node's own observation ``tree.observation[node]``, plus the
heuristic rollout in place of the shipped random rollout (``--rollout random`` keeps the shipped one:
uniform actions to depth 10).

sims/s = total simulations / total seconds inside ``planner.action``; mean +- standard error of the
discounted return over episodes.
"""
from __future__ import annotations

import argparse
import json
import math
import random
import statistics
import time

import numpy as np
from POMDPPlanners.core.belief import WeightedParticleBeliefStateUpdate
from POMDPPlanners.core.distributions import Distribution
from POMDPPlanners.core.environment.environment import DiscreteActionsEnvironment, SpaceInfo, SpaceType
from POMDPPlanners.planners.mcts_planners.pomcpow import POMCPOW
from POMDPPlanners.planners.planners_utils.dpw import action_progressive_widening_arena
from POMDPPlanners.planners.planners_utils.rollout import random_rollout_action_sampler
from POMDPPlanners.utils.action_samplers import DiscreteActionSampler

LIGHT_POSITION = 5.0
GOAL_RADIUS = 1.0
CORRECT_REWARD = 10.0
INCORRECT_REWARD = -10.0
DISCOUNT = 0.9
MAX_STEPS = 100
INITIAL_MEAN, INITIAL_STD = 2.0, 3.0
INV_SQRT2 = 1.0 / math.sqrt(2.0)
HALF_LOG_2PI = 0.5 * math.log(2.0 * math.pi)


def observation_std(y: float) -> float:
    """s(y) = |y - 5| / sqrt(2) + 0.01, the observation noise standard deviation at ``y``."""
    return abs(y - LIGHT_POSITION) * INV_SQRT2 + 0.01


def step_reward(state: tuple, action: int) -> float:
    """Stop pays +10 inside the goal, -10 outside; moves and steps after the end pay 0."""
    if state[1] or action != 0:
        return 0.0
    return CORRECT_REWARD if abs(state[0]) < GOAL_RADIUS else INCORRECT_REWARD


def next_state(state: tuple, action: int) -> tuple:
    """Deterministic dynamics: a move shifts y by one unit, stop marks the state done."""
    y, done = state
    if done:
        return state
    return (y, True) if action == 0 else (y + action, False)


def log_likelihood(obs: float, state: tuple) -> float:
    """log N(obs; y, s(y)^2)."""
    sigma = observation_std(state[0])
    z = (obs - state[0]) / sigma
    return -0.5 * z * z - math.log(sigma) - HALF_LOG_2PI


class InitialStates(Distribution):
    """y ~ N(2, 3^2), not done."""

    def sample(self, n_samples: int = 1) -> list:
        return [(random.gauss(INITIAL_MEAN, INITIAL_STD), False) for _ in range(n_samples)]


class LightDark1D(DiscreteActionsEnvironment):
    """The project's LightDark1D (module docstring) in pomdpplanners' Environment API."""

    def __init__(self) -> None:
        super().__init__(discount_factor=DISCOUNT, name="LightDark1D",
                         space_info=SpaceInfo(action_space=SpaceType.DISCRETE,
                                              observation_space=SpaceType.CONTINUOUS),
                         reward_range=(INCORRECT_REWARD, CORRECT_REWARD))

    def get_actions(self) -> list:
        return [-1, 0, 1]

    def reward(self, state, action, next_state=None) -> float:
        return step_reward(state, action)

    def is_terminal(self, state) -> bool:
        return state[1]

    def initial_state_dist(self) -> Distribution:
        return InitialStates()

    def initial_observation_dist(self) -> Distribution:
        return InitialStates()

    def is_equal_observation(self, observation1, observation2) -> bool:
        return observation1 == observation2

    def hash_action(self, action):
        return action

    def sample_next_state(self, state, action, n_samples: int = 1):
        return next_state(state, action)

    def sample_observation(self, next_state, action, n_samples: int = 1):
        return next_state[0] + observation_std(next_state[0]) * random.gauss(0.0, 1.0)

    def sample_next_step(self, state, action):
        """(s', o, r) in one call with the helpers inlined, as the project's ``step`` is written."""
        y, done = state
        reward = 0.0
        if not done:
            if action == 0:
                done = True
                reward = CORRECT_REWARD if abs(y) < GOAL_RADIUS else INCORRECT_REWARD
            else:
                y = y + action
        obs = y + (abs(y - LIGHT_POSITION) * INV_SQRT2 + 0.01) * random.gauss(0.0, 1.0)
        return (y, done), obs, reward

    def transition_log_probability(self, state, action, next_states) -> np.ndarray:
        target = next_state(state, action)
        return np.array([0.0 if s == target else -np.inf for s in next_states])

    def observation_log_probability(self, next_state, action, observations) -> np.ndarray:
        return np.array([log_likelihood(o, next_state) for o in observations])

    def observation_log_probability_single(self, next_state, action, observation) -> float:
        y = next_state[0]  # log_likelihood, inlined
        sigma = abs(y - LIGHT_POSITION) * INV_SQRT2 + 0.01
        z = (observation - y) / sigma
        return -0.5 * z * z - math.log(sigma) - HALF_LOG_2PI


def heuristic_plan(state: tuple, steps: int) -> list:
    """round(|y|) unit moves toward 0, then stop; only moves if the goal is out of reach in ``steps``."""
    y, done = state
    if done or steps < 1:
        return []
    moves = int(math.floor(abs(y) + 0.5))
    toward = -1 if y > 0 else 1
    if moves + 1 > steps:
        return [toward] * steps
    return [toward] * moves + [0]


def heuristic_rollout(env: LightDark1D, state: tuple, steps: int, discount: float) -> float:
    """Discounted return of ``heuristic_plan`` executed through ``env.sample_next_step``."""
    total, weight = 0.0, 1.0
    for action in heuristic_plan(state, steps):
        state, _, reward = env.sample_next_step(state=state, action=action)
        total += weight * reward
        if state[1]:
            break
        weight *= discount
    return total


class FixedPOMCPOW(POMCPOW):
    """pomdpplanners' POMCPOW with the node's own observation weighting its new particle (``fixed``) and
    the rollout chosen by ``rollout``; otherwise the shipped ``_simulate_state_path`` line for line."""

    def __init__(self, *args, fixed: bool = True, rollout: str = "heuristic", **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.fixed = fixed
        self.rollout = rollout

    def _leaf_value(self, state, depth: int) -> float:
        if self.rollout == "random":  # shipped: uniform actions, to its default max_depth 10
            return random_rollout_action_sampler(state=state, depth=depth + 1, action_sampler=self.action_sampler,
                                                 environment=self.environment, discount_factor=self.discount_factor)
        return heuristic_rollout(self.environment, state, self.depth - depth, self.discount_factor)

    def _simulate_state_path(self, tree, state, belief_id: int, depth: int) -> float:
        if depth > self.depth:
            return 0.0
        if self.environment.is_terminal(state=state):
            tree.increment_visit_count(belief_id)
            return 0.0
        action_id = action_progressive_widening_arena(
            tree=tree, belief_id=belief_id, alpha_a=self.alpha_a, action_sampler=self.action_sampler,
            exploration_constant=self.exploration_constant, k_a=self.k_a,
            min_visit_count_per_action=self.min_visit_count_per_action, environment=self.environment)
        action = tree.get_action(action_id)
        next_state_, next_observation, reward = self.environment.sample_next_step(state=state, action=action)
        next_belief_id = self._observation_widening(tree, action_id, next_observation)
        weighting_obs = tree.observation[next_belief_id] if self.fixed else next_observation  # the fix
        tree.get_belief(next_belief_id).inplace_update(
            action=action, observation=weighting_obs, pomdp=self.environment, state=next_state_)
        if tree.get_visit_count(next_belief_id) == 0:
            tree.increment_visit_count(next_belief_id)
            total = reward + self.discount_factor * self._leaf_value(next_state_, depth)
        else:
            next_state_ = tree.get_belief(next_belief_id).sample()
            total = reward + self.discount_factor * self._simulate_state_path(
                tree=tree, state=next_state_, belief_id=next_belief_id, depth=depth + 1)
        tree.increment_visit_count(belief_id)
        tree.update_action_q_with_return(action_id, total)
        children = tree.get_children_ids(belief_id)
        if children:
            tree.v_value[belief_id] = float(max(tree.get_q_value(cid) for cid in children))
        return total


def update_belief(particles: list, weights: np.ndarray, action: int, obs: float, n: int,
                  rng: np.random.Generator) -> tuple[list, np.ndarray]:
    """Likelihood-weighting particle filter with systematic resampling (ESS < n/2) and reinvigoration."""
    p = weights / weights.sum()
    if 1.0 / float(p @ p) < 0.5 * n or len(particles) != n:
        idx = np.searchsorted(np.cumsum(p), (rng.random() + np.arange(n)) / n, side="right").clip(0, len(p) - 1)
        particles, p = [particles[i] for i in idx], np.full(n, 1.0 / n)
    states = [next_state(s, action) for s in particles]
    with np.errstate(divide="ignore"):
        log_w = np.log(p) + np.array([log_likelihood(obs, s) for s in states])
    top = float(np.max(log_w))
    if math.isfinite(top):
        w = np.exp(log_w - top)
        if w.sum() ** 2 / float(w @ w) >= 1.0 + 1e-9:
            return states, w
    sigma = observation_std(obs)  # depleted: y ~ N(o, s(o)^2), as the project's reinvigorate
    return [(obs + sigma * rng.standard_normal(), action == 0) for _ in range(n)], np.ones(n)


def make_planner(env: LightDark1D, args) -> FixedPOMCPOW:
    return FixedPOMCPOW(
        environment=env, discount_factor=DISCOUNT, depth=args.max_depth - 1, exploration_constant=args.ucb_c,
        k_o=args.k_obs, alpha_o=args.alpha_obs, k_a=2.5, alpha_a=0.0, name="POMCPOW",
        action_sampler=DiscreteActionSampler(env.get_actions()), n_simulations=args.num_sims,
        fixed=not args.unfixed, rollout=args.rollout)


def run_episode(env: LightDark1D, planner: FixedPOMCPOW, args, episode: int) -> tuple[float, float, int]:
    """One episode: (discounted return, seconds inside ``planner.action``, steps)."""
    seed = args.seed * 100003 + episode
    random.seed(seed)  # the planner's stream (pomdpplanners draws from the global random / numpy)
    np.random.seed(seed % (1 << 32))
    world = random.Random(seed + 7919)
    agent = np.random.default_rng(seed)
    state = (world.gauss(INITIAL_MEAN, INITIAL_STD), False)
    particles = [(y, False) for y in INITIAL_MEAN + INITIAL_STD * agent.standard_normal(args.particles)]
    weights = np.ones(args.particles)
    total, discount, seconds = 0.0, 1.0, 0.0
    for t in range(MAX_STEPS):
        planner.depth = min(args.max_depth, MAX_STEPS - t) - 1
        belief = WeightedParticleBeliefStateUpdate(particles=particles, weights=list(weights))
        t0 = time.perf_counter()
        actions, _ = planner.action(belief)
        seconds += time.perf_counter() - t0
        action = int(actions[0])
        reward = step_reward(state, action)
        state = next_state(state, action)
        obs = state[0] + observation_std(state[0]) * world.gauss(0.0, 1.0)
        total += discount * reward
        discount *= DISCOUNT
        if state[1]:
            return total, seconds, t + 1
        particles, weights = update_belief(particles, weights, action, obs, args.particles, agent)
    return total, seconds, MAX_STEPS


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description="pomdpplanners POMCPOW on LightDark1D; one JSON line")
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--num-sims", type=int, default=1000)
    parser.add_argument("--ucb-c", type=float, default=10.0)
    parser.add_argument("--k-obs", type=float, default=2.0)
    parser.add_argument("--alpha-obs", type=float, default=0.05)
    parser.add_argument("--max-depth", type=int, default=50)
    parser.add_argument("--particles", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--rollout", choices=("heuristic", "random"), default="heuristic")
    parser.add_argument("--unfixed", action="store_true", help="the shipped observation weighting (the bug)")
    args = parser.parse_args(argv)
    env = LightDark1D()
    planner = make_planner(env, args)
    returns, seconds, steps, t0 = [], 0.0, 0, time.perf_counter()
    for i in range(args.episodes):
        ret, sec, n = run_episode(env, planner, args, i)
        returns.append(ret)
        seconds += sec
        steps += n
    sims = steps * args.num_sims
    se = statistics.stdev(returns) / math.sqrt(len(returns)) if len(returns) > 1 else 0.0
    import POMDPPlanners  # noqa: PLC0415 - only for its version
    print(json.dumps({
        "planner": "pomdpplanners POMCPOW", "version": getattr(POMDPPlanners, "__version__", "0.6.0"),
        "domain": "lightdark1d", "episodes": args.episodes, "seed": args.seed,
        "weighting": "as shipped (generated observation)" if args.unfixed else "fixed (node's own observation)",
        "config": {"num_sims": args.num_sims, "ucb_c": args.ucb_c, "k_obs": args.k_obs, "alpha_obs": args.alpha_obs,
                   "k_action": 2.5, "alpha_action": 0.0, "max_depth": args.max_depth, "rollout": args.rollout,
                   "n_particles": args.particles},
        "mean": statistics.fmean(returns), "stderr": se, "mean_steps": steps / args.episodes,
        "total_simulations": sims, "total_planning_seconds": seconds,
        "sims_per_second": sims / seconds if seconds > 0 else 0.0, "wall_seconds": time.perf_counter() - t0,
    }))


if __name__ == "__main__":
    main()
