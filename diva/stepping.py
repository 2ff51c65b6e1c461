"""A dm_control environment's step without its per-step Python: raw `mj_step` calls.

`control.Environment.step` spends about a third of a hill-car step in Python (the task's
hooks, the observation dict, the `TimeStep`) around ~43 µs of physics. A learner that
reads the state from the physics and needs only the reward and the discount (SARSA(λ))
can step through `RawSteps` instead: the same controls, physics steps, reward, discount
and step limit, bit for bit (tests/test_stepping.py), for tasks whose actions only set
the controls.
"""

import numpy as np
from dm_control.suite import base

from diva.actions import as_environment
from diva.errors import InvalidInputError
from diva.simulator import MuJoCoSimulator


def raw_steppable(env) -> bool:
    """Whether `RawSteps` reproduces `env.step`: a plain `mj_step` per step (no legacy
    step), and a task whose `before_step` only sets the controls and whose `after_step`
    does nothing (dm_control's `base.Task` hooks, no reward colouring)."""
    env = as_environment(env)
    task = env.task
    return (not getattr(env.physics, "legacy_step", True)
            and isinstance(task, base.Task)
            and type(task).before_step is base.Task.before_step
            and type(task).after_step is base.Task.after_step
            and not task.visualize_reward)


class RawSteps:
    """Episodes of `env` stepped by action index through raw `mj_step` calls.

    `reset` is the environment's own (its seeded start); `step` applies one discrete
    action for one control step and returns ``(reward, discount)``, the discount None
    while the episode goes on (as `env.step`'s time step would say: the task's
    termination, or 1.0 at the time limit). The observation is not built; read the state
    from the physics (e.g. the task's `state_vector`).

    Args:
      env: a dm_control `Environment` with a discrete action table, `raw_steppable`.
    """

    def __init__(self, env):
        self.env = env = as_environment(env)
        if not raw_steppable(env):
            raise InvalidInputError(
                f"{type(env.task).__name__}: raw steps need a non-legacy physics step and a "
                "task whose before_step/after_step are dm_control's own")
        self.simulator = MuJoCoSimulator.from_env(env)
        self._task, self._physics = env.task, env.physics
        # dm_control's own step limit (time limit / control step, a float), read rather
        # than recomputed so that the last step is the one `env.step` would end on.
        self._limit = env._step_limit
        self._count = 0

    def reset(self):
        """`env.reset()` (its time step), and the step count from zero."""
        self._count = 0
        return self.env.reset()

    def step(self, action: int) -> tuple[float, float | None]:
        """Applies action `action` for one control step: ``(reward, discount)``."""
        self.simulator.step(action)
        self._count += 1
        reward = self._task.get_reward(self._physics)
        if self._count >= self._limit:
            return reward, 1.0
        return reward, self._task.get_termination(self._physics)

    @property
    def controls(self) -> np.ndarray:
        """The control vector of each action index."""
        return self.simulator.controls
