"""ArticulatedCabinet-v0 through gymnasium.make: state and camera observations, free base at rest."""
from __future__ import annotations

import pytest

gym = pytest.importorskip("gymnasium")


def _make(**kwargs):
    """The env; ManiSkill needs a render device even with obs_mode="state" (docs/platform.md): the tests ask for one."""
    import perception.world.maniskill_env  # noqa: F401  (registers the env)

    return gym.make("ArticulatedCabinet-v0", **kwargs)


@pytest.mark.render
@pytest.mark.slow
def test_state_env_steps_and_the_object_stays_put(renderer):
    env = _make(obs_mode="state", robot_uids="panda")
    try:
        obs, _ = env.reset(seed=0)
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample() * 0)
        assert obs.shape[0] == 1 and not bool(info["fail"])
        for _ in range(60):
            _, _, _, _, info = env.step(None)  # hold the rest pose
        assert float(info["base_displacement"]) < 1e-3
    finally:
        env.close()


@pytest.mark.render
@pytest.mark.slow
def test_fetch_with_a_camera(renderer):
    env = _make(obs_mode="rgbd", robot_uids="fetch", family="doors")
    try:
        obs, _ = env.reset(seed=0)
        obs, *_ = env.step(env.action_space.sample())
        assert obs["sensor_data"]["base_camera"]["rgb"].shape[1:3] == (128, 128)
    finally:
        env.close()
