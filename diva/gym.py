"""Gymnasium environments of diva-rl's tasks: ``import diva.gym`` registers them.

    import gymnasium
    import diva.gym  # noqa: F401
    env = gymnasium.make("diva/HillCar-v0", friction=0.01)

- ``diva/HillCar-v0`` and ``diva/Bicycle-v0``: the dm_control tasks through shimmy's
  `DmControlCompatibilityV0` (continuous actuator controls as the action space, the
  observation dict with the tasks' bounds, dm_control's reward and termination);
  keyword arguments of `gymnasium.make` are the task's ``task_kwargs``.
- ``diva/RandlovBicycle-v0``: Randløv's analytic bicycle (`diva.tasks.randlov`) as a
  `gymnasium.Env`: the paper's 5 discrete actions, observation (θ, ω, dθ/dt, dω/dt),
  reward -1 on the fall (which terminates) and 0 otherwise, like the MuJoCo task.

Needs the ``gym`` extra (``pip install -e ".[gym]"``: gymnasium and shimmy).
"""

import numpy as np

try:
    import gymnasium
    from gymnasium import spaces
except ImportError as error:  # pragma: no cover - the message is the point
    raise ImportError("diva.gym needs gymnasium and shimmy: pip install 'diva-rl[gym]'") \
        from error

from diva import tasks
from diva.checks import check_int
from diva.errors import InvalidInputError
from diva.tasks.bicycle import FALL_TILT
from diva.tasks.randlov import HANDLEBAR_LIMIT, RandlovBicycle

MAX_EPISODE_STEPS = 10_000_000  # steps of 0.01 s before truncation (28 simulated hours)


def make_dm_control(domain: str, task: str, render_mode: str | None = None, **task_kwargs):
    """The gymnasium environment of our dm_control `domain`/`task` (shimmy's wrapper)."""
    from shimmy import DmControlCompatibilityV0

    return DmControlCompatibilityV0(tasks.load(domain, task, task_kwargs or None),
                                    render_mode=render_mode)


class RandlovBicycleEnv(gymnasium.Env):
    """Randløv's bicycle balance task as a gymnasium environment (see the module doc).

    Args:
      noise: half-width (m) of the uniform noise on the rider's displacement.
      max_steps: truncation after this many steps of 0.01 s (the paper's 30,000).
      render_mode: gymnasium's argument; only ``None`` (the equations have no scene to
        draw: ``diva/Bicycle-v0``, the MuJoCo model, is the one to render).
    """

    metadata = {"render_modes": ()}  # noqa: RUF012  (gymnasium's own attribute)

    def __init__(self, noise: float = 0.02, max_steps: int = 30_000,
                 render_mode: str | None = None):
        if render_mode is not None:
            raise InvalidInputError(
                f"diva/RandlovBicycle-v0 renders nothing (render_modes: none), got "
                f"render_mode={render_mode!r}; render diva/Bicycle-v0, the MuJoCo bicycle")
        self.render_mode = render_mode
        self.max_steps = check_int("max_steps", max_steps, 1, MAX_EPISODE_STEPS)
        self.action_space = spaces.Discrete(5)
        high = np.array([HANDLEBAR_LIMIT, np.pi / 2, np.inf, np.inf])
        self.observation_space = spaces.Box(-high, high, dtype=np.float64)
        self._bicycle = RandlovBicycle(noise=noise)  # which checks the noise
        self.noise = self._bicycle.noise
        self._steps = 0

    def reset(self, *, seed=None, options=None):
        """Upright at rest; `seed` seeds the displacement noise."""
        super().reset(seed=seed)
        self._bicycle = RandlovBicycle(noise=self.noise, seed=self.np_random.integers(2**31))
        self._steps = 0
        return self._bicycle.state_vector(), {}

    def step(self, action):
        """One control step with action `action` (0 nothing, 1/2 steer left/right, 3/4 lean
        left/right)."""
        if not self.action_space.contains(action):
            raise ValueError(f"action must be in {self.action_space}, got {action!r}")
        self._bicycle.act(int(action))
        self._steps += 1
        state = self._bicycle.state_vector()
        fallen = abs(state[1]) > FALL_TILT
        state[1] = np.clip(state[1], -np.pi / 2, np.pi / 2)
        return state, -1.0 if fallen else 0.0, fallen, self._steps >= self.max_steps, {}


ENVIRONMENTS = {
    "diva/HillCar-v0": ("diva.gym:make_dm_control", {"domain": "hill_car", "task": "reach_top"}),
    "diva/Bicycle-v0": ("diva.gym:make_dm_control", {"domain": "bicycle", "task": "balance"}),
    "diva/RandlovBicycle-v0": ("diva.gym:RandlovBicycleEnv", {}),
}
for _name, (_entry, _kwargs) in ENVIRONMENTS.items():
    if _name not in gymnasium.registry:
        gymnasium.register(_name, entry_point=_entry, kwargs=_kwargs)
