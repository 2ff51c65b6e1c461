"""The task hooks the method uses, declared once (the task-side companion of `Simulator`).

A dm_control task works with diva as it is: every hook below is optional, and the method
falls back where one is missing (the flattened observation for `state_vector`, ``{-1, 0,
+1}`` per actuator for `actions`, "terminated" for `success`). A task gains a capability
by defining a hook: `set_state` makes chosen starts possible, `target_state` the MSS from
the goal, `symmetry` mirrored rankers. `hook` is the one place that looks them up.
"""

from collections.abc import Mapping
from typing import Protocol

import numpy as np

from diva.errors import InvalidInputError


class TaskHooks(Protocol):
    """What diva reads from a dm_control task, beyond dm_control's own `Task` API."""

    actions: Mapping[str, np.ndarray]  # name -> control vector of each discrete action
    target_state: np.ndarray  # the goal state, where a "target" MSS starts
    state_names: tuple[str, ...]  # names of the state vector's components
    symmetry: tuple[float, ...]  # signs g with V(g s) = V(s)

    def state_vector(self, physics) -> np.ndarray:
        """The state vector, from qpos/qvel/act only (valid right after a raw mj_step)."""

    def set_state(self, physics, state) -> None:
        """Puts the physics in state vector `state`."""

    def random_state(self, rng: np.random.Generator) -> np.ndarray:
        """A random start state (for MSS under random behaviour)."""

    def state_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper bounds of the state vector."""

    def success(self, physics) -> bool:
        """Whether the episode met the task's goal."""


HOOKS = ("actions", "target_state", "state_names", "symmetry", "state_vector", "set_state",
         "random_state", "state_bounds", "success")


def hook(task, name: str, needed_for: str | None = None):
    """The task's hook `name` (a `TaskHooks` member), or None if it has none; with
    `needed_for`, a missing hook raises `InvalidInputError` saying what needed it."""
    if name not in HOOKS:
        raise AssertionError(f"{name!r} is not a TaskHooks member")
    value = getattr(task, name, None)
    if value is None and needed_for is not None:
        raise InvalidInputError(f"{needed_for} needs a task with {name} (see "
                                f"diva.hooks.TaskHooks); {type(task).__name__} has none")
    return value
