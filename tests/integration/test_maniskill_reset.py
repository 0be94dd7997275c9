"""ArticulatedCabinet-v0 resets its whole state: seeded rollouts in one process repeat bit for bit, and
Gymnasium's env checker passes as far as it passes on ManiSkill's own PushCube-v1."""
from __future__ import annotations

import warnings

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

pytestmark = pytest.mark.render


def _make(env_id: str):
    """The env; ManiSkill needs a render device even with obs_mode="state": the tests ask for one."""
    import mani_skill.envs  # noqa: F401  (registers PushCube-v1)

    import perception.world.maniskill_env  # noqa: F401  (registers ArticulatedCabinet-v0)

    return gym.make(env_id, obs_mode="state")


def _rollout(env, actions: list) -> np.ndarray:
    obs, _ = env.reset(seed=1)
    out = [obs.numpy().copy()]
    for action in actions:
        obs, *_ = env.step(action)
        out.append(obs.numpy().copy())
    return np.concatenate(out)


def test_seeded_rollouts_in_one_process_are_bit_identical(renderer):
    """Regression: the robot's root pose was read back from the simulation (it drifts ~1e-8 m per
    episode) and the drives kept the last episode's targets, so a second ``reset(seed=1)`` with the same
    actions gave observations 1e-5 to 1e-3 apart from the first step on."""
    env = _make("ArticulatedCabinet-v0")
    try:
        rng = np.random.default_rng(0)
        actions = [None, None] + [rng.uniform(-1, 1, env.action_space.shape).astype(np.float32) for _ in range(14)]
        first, second = _rollout(env, actions), _rollout(env, actions)
    finally:
        env.close()
    differ = [i for i in range(len(first)) if not np.array_equal(first[i], second[i])]
    assert not differ, f"observations differ from step {differ[0]}: max {np.abs(first - second).max():.3g}"


# ManiSkill seeds its own generators, never Gymnasium's ``np_random``, so these two checks fail on its own
# envs too (they assert ``env.unwrapped._np_random`` is set); the bit-identical rollouts above stand in.
NP_RANDOM_CHECKS = ("check_reset_seed_determinism", "check_step_determinism")


def _checker_warnings(env) -> set[str]:
    """Run ``check_env``'s checks one by one (all but ``NP_RANDOM_CHECKS``); the set of warnings raised."""
    from gymnasium.utils import env_checker as ec

    env = env.unwrapped
    checks = [lambda: ec.check_action_space(env.action_space), lambda: ec.check_space_limit(env.action_space, "action"),
              lambda: ec.check_observation_space(env.observation_space),
              lambda: ec.check_space_limit(env.observation_space, "observation"),
              *(lambda f=f: f(env) for f in (ec.check_seed_deprecation, ec.check_reset_return_info_deprecation,
                                             ec.check_reset_return_type, ec.check_reset_options,
                                             ec.env_reset_passive_checker)),
              lambda: ec.env_step_passive_checker(env, env.action_space.sample()),
              lambda: ec.check_returned_data_not_reused(env)]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for check in checks:
            check()
        for name in NP_RANDOM_CHECKS:
            with pytest.raises(AssertionError, match="random number generator|_np_random"):
                getattr(ec, name)(env)
    return {str(w.message) for w in caught}


@pytest.mark.slow
def test_env_checker_passes_as_on_maniskills_own_env(renderer):
    reference, env = _make("PushCube-v1"), _make("ArticulatedCabinet-v0")
    try:
        expected, found = _checker_warnings(reference), _checker_warnings(env)
    finally:
        reference.close()
        env.close()
    assert found <= expected, f"warnings PushCube-v1 does not raise: {sorted(found - expected)}"
