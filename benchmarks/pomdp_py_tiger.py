"""pomdp_py's POMCP on the terminating Tiger; prints one JSON line (run by ``planner_speed.py``).

Runs in its own venv (``benchmarks/.venv-pomdp_py``, made by ``planner_speed.py --setup``), never in the
project's: pomdp_py is a point of comparison, not a dependency, and it imports nothing of this project.

The model is the project's ``planning/domains/tiger.py``: listen -1 (accuracy 0.85), tiger -10, treasure
+10, gamma 0.95, the episode ends when a door opens, at most 50 steps. Written as pomdp_py's explicit
``TransitionModel`` / ``ObservationModel`` / ``RewardModel`` and a ``PolicyModel`` with a uniform rollout.

Terminal handling. pomdp_py 1.3.5.1's POUCT has no terminal test: ``_simulate`` stops at
``depth > max_depth`` or when the generative model reports ``nsteps == 0``, and ``_rollout`` loops
``while depth < max_depth`` adding ``nsteps`` per step (so ``nsteps == 0`` there would loop forever). The
agent's generative model (a ``BlackboxModel`` over the same T/O/R) therefore reports, for a step *from*
the absorbing ``TERMINAL`` state, reward 0 and ``nsteps = max_depth + 1``: the rollout ends at once and
the tree recursion returns 0 at the next level, so no simulation spends steps after a door opened.
Without this a simulation would walk on to depth 50 with zero rewards (same values, ~10x the time).

pomdp_py draws from Python's global ``random``; episode ``i`` seeds it with ``seed * 100003 + i``.
"""
from __future__ import annotations

import argparse
import contextlib
import json
import math
import random
import statistics
import sys
import time

import pomdp_py

LISTEN_ACCURACY = 0.85
LISTEN_REWARD = -1.0
TIGER_REWARD = -10.0
TREASURE_REWARD = 10.0
DISCOUNT = 0.95
MAX_STEPS = 50


class TigerState(pomdp_py.State):
    """'tiger-left', 'tiger-right' or 'terminal' (after a door opened)."""

    def __init__(self, name: str) -> None:
        self.name = name

    def __hash__(self) -> int:
        return hash(self.name)

    def __eq__(self, other) -> bool:
        return isinstance(other, TigerState) and self.name == other.name

    def __repr__(self) -> str:
        return f"TigerState({self.name})"


class TigerAction(pomdp_py.Action):
    def __init__(self, name: str) -> None:
        self.name = name

    def __hash__(self) -> int:
        return hash(self.name)

    def __eq__(self, other) -> bool:
        return isinstance(other, TigerAction) and self.name == other.name

    def __repr__(self) -> str:
        return f"TigerAction({self.name})"


class TigerObservation(pomdp_py.Observation):
    """'tiger-left' / 'tiger-right' after listen, 'none' after a door opened."""

    def __init__(self, name: str) -> None:
        self.name = name

    def __hash__(self) -> int:
        return hash(self.name)

    def __eq__(self, other) -> bool:
        return isinstance(other, TigerObservation) and self.name == other.name

    def __repr__(self) -> str:
        return f"TigerObservation({self.name})"


LEFT, RIGHT, TERMINAL = TigerState("tiger-left"), TigerState("tiger-right"), TigerState("terminal")
LISTEN, OPEN_LEFT, OPEN_RIGHT = TigerAction("listen"), TigerAction("open-left"), TigerAction("open-right")
ACTIONS = [LISTEN, OPEN_LEFT, OPEN_RIGHT]
OBS = {"tiger-left": TigerObservation("tiger-left"), "tiger-right": TigerObservation("tiger-right")}
NO_OBS = TigerObservation("none")
OTHER = {LEFT: RIGHT, RIGHT: LEFT}


class TransitionModel(pomdp_py.TransitionModel):
    """The tiger stays put while listening; opening a door ends the episode (absorbing TERMINAL)."""

    def probability(self, next_state, state, action):
        if state == TERMINAL or action != LISTEN:
            return float(next_state == TERMINAL)
        return float(next_state == state)

    def sample(self, state, action):
        return state if (action == LISTEN and state != TERMINAL) else TERMINAL

    def get_all_states(self):
        return [LEFT, RIGHT, TERMINAL]


class ObservationModel(pomdp_py.ObservationModel):
    def probability(self, observation, next_state, action):
        if action != LISTEN or next_state == TERMINAL:
            return float(observation == NO_OBS)
        if observation == NO_OBS:
            return 0.0
        return LISTEN_ACCURACY if observation.name == next_state.name else 1.0 - LISTEN_ACCURACY

    def sample(self, next_state, action):
        if action != LISTEN or next_state == TERMINAL:
            return NO_OBS
        side = next_state if random.random() < LISTEN_ACCURACY else OTHER[next_state]
        return OBS[side.name]

    def get_all_observations(self):
        return [*OBS.values(), NO_OBS]


class RewardModel(pomdp_py.RewardModel):
    def sample(self, state, action, next_state):
        if state == TERMINAL:
            return 0.0
        if action == LISTEN:
            return LISTEN_REWARD
        tiger_door = OPEN_LEFT if state == LEFT else OPEN_RIGHT
        return TIGER_REWARD if action == tiger_door else TREASURE_REWARD


class PolicyModel(pomdp_py.RolloutPolicy):
    """Uniform over the three actions (POMCP's rollout policy too)."""

    def sample(self, state):
        return ACTIONS[int(random.random() * 3)]

    def rollout(self, state, history=None):
        return ACTIONS[int(random.random() * 3)]

    def get_all_actions(self, state=None, history=None):
        return ACTIONS


class TerminatingBlackbox(pomdp_py.BlackboxModel):
    """G(s, a) from T, O, R, reporting ``nsteps = stop_steps`` for steps from TERMINAL (see module doc)."""

    def __init__(self, T, O, R, stop_steps: int) -> None:
        self.T, self.O, self.R, self.stop_steps = T, O, R, stop_steps

    def sample(self, state, action):
        if state == TERMINAL:
            return TERMINAL, NO_OBS, 0.0, self.stop_steps
        next_state = self.T.sample(state, action)
        return next_state, self.O.sample(next_state, action), self.R.sample(state, action, next_state), 1


def run_episode(seed: int, episode: int, num_sims: int, ucb_c: float, max_depth: int, n_particles: int) -> dict:
    """One episode: plan, act in the true world (same T/O/R), update the belief through POMCP's tree."""
    random.seed(seed * 100003 + episode)
    T, O, R = TransitionModel(), ObservationModel(), RewardModel()
    true_state = LEFT if random.random() < 0.5 else RIGHT
    belief = pomdp_py.Particles([LEFT if random.random() < 0.5 else RIGHT for _ in range(n_particles)])
    agent = pomdp_py.Agent(belief, PolicyModel(), blackbox_model=TerminatingBlackbox(T, O, R, max_depth + 1))
    planner = pomdp_py.POMCP(
        max_depth=max_depth, discount_factor=DISCOUNT, num_sims=num_sims, exploration_const=ucb_c,
        rollout_policy=agent.policy_model, show_progress=False,
    )
    ret, discount, sims, seconds, steps = 0.0, 1.0, 0, 0.0, 0
    for _ in range(MAX_STEPS):
        t0 = time.perf_counter()
        action = planner.plan(agent)
        seconds += time.perf_counter() - t0
        sims += planner.last_num_sims
        next_state = T.sample(true_state, action)
        reward = R.sample(true_state, action, next_state)
        obs = O.sample(next_state, action)
        ret += discount * reward
        discount *= DISCOUNT
        steps += 1
        true_state = next_state
        if true_state == TERMINAL:
            break
        agent.update_history(action, obs)
        planner.update(agent, action, obs)  # prunes the tree and reinvigorates the particle belief
    return {"discounted_return": ret, "simulations": sims, "planning_seconds": seconds, "steps": steps}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--num-sims", type=int, default=1000)
    parser.add_argument("--ucb-c", type=float, default=20.0, help="exploration constant (ours: reward range)")
    parser.add_argument("--max-depth", type=int, default=50)
    parser.add_argument("--particles", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    # pomdp_py prints "Particle reinvigoration for N particles" on every update: keep stdout for the JSON.
    with contextlib.redirect_stdout(sys.stderr):
        records = [run_episode(args.seed, i, args.num_sims, args.ucb_c, args.max_depth, args.particles)
                   for i in range(args.episodes)]
    returns = [r["discounted_return"] for r in records]
    sims = sum(r["simulations"] for r in records)
    seconds = sum(r["planning_seconds"] for r in records)
    se = statistics.stdev(returns) / math.sqrt(len(returns)) if len(returns) > 1 else 0.0
    print(json.dumps({
        "solver": "pomdp_py.POMCP",
        "pomdp_py_version": getattr(pomdp_py, "__version__", None) or _dist_version(),
        "python": sys.version.split()[0],
        "episodes": args.episodes,
        "num_sims": args.num_sims,
        "ucb_c": args.ucb_c,
        "max_depth": args.max_depth,
        "n_particles": args.particles,
        "rollout": "uniform random; stops at TERMINAL",
        "mean": statistics.fmean(returns),
        "stderr": se,
        "mean_steps": statistics.fmean(r["steps"] for r in records),
        "total_simulations": sims,
        "total_planning_seconds": seconds,
        "sims_per_second": sims / seconds if seconds > 0 else 0.0,
    }))


def _dist_version() -> str | None:
    try:
        from importlib.metadata import version

        return version("pomdp-py")
    except Exception:  # noqa: BLE001 -- the version is informative only
        return None


if __name__ == "__main__":
    main()
