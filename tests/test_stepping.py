"""Raw steps (`diva.stepping`) against dm_control's own `Environment.step`."""

import mujoco
import numpy as np
import pytest

from diva import tasks
from diva.errors import InvalidInputError
from diva.stepping import RawSteps, raw_steppable


def _full_state(env):
    physics = env.physics
    out = np.empty(mujoco.mj_stateSize(physics.model.ptr, mujoco.mjtState.mjSTATE_INTEGRATION))
    mujoco.mj_getState(physics.model.ptr, physics.data.ptr, out,
                       mujoco.mjtState.mjSTATE_INTEGRATION)
    return out


@pytest.mark.parametrize("time_limit", [3.0, 30.0])  # 100 steps: the limit; 1,000: the goal
def test_raw_steps_equal_the_environment_step_observation_for_observation(time_limit):
    plain, raw = (tasks.load("hill_car", "reach_top", {"friction": 0.01,
                                                      "time_limit": time_limit})
                  for _ in range(2))
    stepper = RawSteps(raw)
    rng = np.random.default_rng(0)
    endings = set()
    for episode in range(3):
        for env in (plain, raw):
            env.task.random.seed(episode)
        first = plain.reset()
        assert first.observation == stepper.reset().observation
        while True:
            # Pumping energy (push along the speed), with random slips: the goal is
            # reached within 1,000 steps, not within 100.
            pump = 2 if plain.physics.data.qvel[0] >= 0 else 0
            action = pump if rng.random() < 0.8 else int(rng.integers(3))
            time_step = plain.step(stepper.controls[action])
            reward, discount = stepper.step(action)
            assert (reward, discount) == (time_step.reward,
                                          None if time_step.mid() else time_step.discount)
            np.testing.assert_array_equal(_full_state(raw), _full_state(plain))
            observation = raw.task.get_observation(raw.physics)
            for key, value in time_step.observation.items():
                np.testing.assert_array_equal(observation[key], value)
            if time_step.last():
                endings.add(time_step.discount)
                break
    assert endings == ({1.0} if time_limit == 3.0 else {0.0})


def test_raw_steps_refuse_a_task_whose_actions_do_more_than_set_controls():
    bicycle = tasks.load("bicycle", "balance")  # its before_step adds the rider's noise
    assert not raw_steppable(bicycle)
    with pytest.raises(InvalidInputError, match="before_step"):
        RawSteps(bicycle)
    assert raw_steppable(tasks.load("hill_car", "reach_top"))
