"""The gymnasium environments pass gymnasium's own checker."""

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")
pytest.importorskip("shimmy")

from gymnasium.utils.env_checker import check_env  # noqa: E402

import diva  # noqa: E402
import diva.gym  # noqa: E402  (registers the environments)


@pytest.mark.parametrize("name", ["diva/HillCar-v0", "diva/Bicycle-v0",
                                  "diva/RandlovBicycle-v0"])
def test_make_and_check_env(name):
    env = gymnasium.make(name)
    check_env(env.unwrapped, skip_render_check=True)
    observation, _ = env.reset(seed=0)
    assert env.observation_space.contains(observation)
    env.close()


def test_hill_car_observation_bounds_are_finite_and_kwargs_reach_the_task():
    env = gymnasium.make("diva/HillCar-v0", friction=0.01)
    for space in env.observation_space.spaces.values():
        assert np.all(np.isfinite(space.low)) and np.all(np.isfinite(space.high))
    assert env.unwrapped._env.task.friction == 0.01
    env.close()


def test_randlov_bicycle_falls_under_constant_steering_and_is_seeded():
    def run(seed):
        env = gymnasium.make("diva/RandlovBicycle-v0")
        env.reset(seed=seed)
        rewards = []
        for _ in range(2000):
            _, reward, terminated, truncated, _ = env.step(1)
            rewards.append(reward)
            if terminated or truncated:
                break
        return rewards, terminated

    rewards, terminated = run(0)
    assert terminated and rewards[-1] == -1.0 and sum(rewards) == -1.0
    assert run(0)[0] == rewards


def test_randlov_bicycle_takes_render_mode_as_gymnasium_passes_it():
    from diva.errors import InvalidInputError

    env = gymnasium.make("diva/RandlovBicycle-v0", render_mode=None)
    assert env.unwrapped.render_mode is None
    with pytest.raises(InvalidInputError, match=r"renders nothing.*render_mode='rgb_array'"):
        gymnasium.make("diva/RandlovBicycle-v0", render_mode="rgb_array")


def test_the_method_takes_a_gymnasium_env_of_a_dm_control_task_and_refuses_others():
    env = gymnasium.make("diva/HillCar-v0", friction=0.01)
    from_gym = diva.murphy_sequences(env, n=1, length=30)
    raw = diva.murphy_sequences(diva.tasks.load("hill_car", "reach_top", {"friction": 0.01}),
                                n=1, length=30)
    np.testing.assert_array_equal(from_gym[0], raw[0])
    utility = diva.RankSVM(gamma=1.0, n_pairs=100).fit(from_gym)
    (episode,) = diva.evaluate(env, diva.GreedyPolicy(env, utility), episodes=1)
    assert episode["steps"] > 0
    with pytest.raises(diva.InvalidInputError, match="dm_control Environment"):
        diva.murphy_sequences(gymnasium.make("diva/RandlovBicycle-v0"))
