"""Murphy State Sequences (MSS): runs of easy, bad behaviour whose states get worse.

The paper's two recipes are `behaviour` + `start` choices:
- hill car: the constant ``"neutral"`` action from the ``"target"`` state (the car rolls
  down from the goal and, with friction, loses energy forever);
- bicycle: ``"random"`` actions from ``"random"`` states.

Each sequence is an ``(length, d)`` array of state vectors, earlier = better.
"""

from collections.abc import Callable

import numpy as np

from diva.actions import action_table
from diva.checks import check_int
from diva.errors import InvalidInputError
from diva.hooks import hook
from diva.simulator import MuJoCoSimulator, preserved


def set_start(env, start, rng: np.random.Generator) -> None:
    """Puts `env`'s physics at `start` (see `murphy_sequences`), drawing from `rng`."""
    task, physics = env.task, env.physics
    if isinstance(start, str) and start == "reset":
        # The environment's own start distribution, seeded from `rng`.
        task.random.seed(int(rng.integers(2**31)))
        env.reset()
        return
    set_state = hook(task, "set_state", needed_for=f"start={start!r} (else use 'reset')")
    if callable(start):
        state = start(rng)
    elif isinstance(start, str):
        if start == "target":
            state = hook(task, "target_state", needed_for="start='target'")
        elif start == "random":
            state = hook(task, "random_state", needed_for="start='random'")(rng)
        else:
            raise InvalidInputError(
                f"start must be 'target', 'random', 'reset' or a state vector, got {start!r}")
    else:
        state = np.asarray(start, dtype=float)
    with physics.reset_context():
        set_state(physics, state)


def murphy_sequences(env, n: int = 1, length: int = 1000, behaviour: str | int = "neutral",
                     start="target", seed: int | np.random.Generator | None = 0,
                     stride: int = 1, stop_on_termination: bool = False,
                     simulator: MuJoCoSimulator | None = None) -> list[np.ndarray]:
    """Generates `n` Murphy State Sequences on `env`'s physics.

    The actions go through the task's `before_step` (so task noise, e.g. the bicycle's
    noise on the rider's displacement, applies as in real episodes).

    Args:
      env: a dm_control `Environment` with a discrete action table (`diva.action_table`).
      n: number of sequences.
      length: states per sequence (>= 2), the start state included.
      behaviour: an action name or index held constant, or ``"random"`` (uniform).
      start: ``"target"`` (the task's `target_state`), ``"random"`` (the task's
        `random_state(rng)`), ``"reset"`` (the environment's own reset), a state vector,
        or a callable ``rng -> state vector``.
      seed: seed or `numpy.random.Generator` for random starts and actions.
      stride: control steps between recorded states.
      stop_on_termination: end a sequence early when the task terminates (e.g. a fall);
        such a sequence keeps its terminal state and may be shorter than `length`.
      simulator: the environment's simulator, built with ``through_task=True``, if the
        caller already has one (else one is built here).

    Returns:
      A list of ``(length, d)`` arrays of state vectors, earlier = better. The
      environment's physics is restored to its state before the call.
    """
    names, _ = action_table(env)
    action = behaviour_index(behaviour, names)
    rng = np.random.default_rng(seed)  # passes a Generator through
    sim = MuJoCoSimulator.from_env(env, through_task=True) if simulator is None else simulator
    terminated = None
    if stop_on_termination:
        def terminated():
            return env.task.get_termination(env.physics) is not None
    with preserved(sim):
        return simulate_sequences(sim, lambda rng: set_start(env, start, rng), n, length,
                                  action, rng, stride=stride, terminated=terminated)


def behaviour_index(behaviour, names) -> int | None:
    """The constant action's index, or None for uniformly random actions."""
    if isinstance(behaviour, str):
        if behaviour == "random":
            return None
        if behaviour not in names:
            raise InvalidInputError(
                f"behaviour must be 'random' or an action of {list(names)}, got {behaviour!r}")
        return names.index(behaviour)
    return check_int("behaviour index", behaviour, 0, len(names) - 1)


def simulate_sequences(sim, reset: Callable, n: int, length: int, action: int | None,
                       rng: np.random.Generator, stride: int = 1,
                       terminated: Callable | None = None,
                       step: Callable | None = None) -> list[np.ndarray]:
    """The MSS loop on any simulator: ``reset(rng)`` puts `sim` at a start, then `action`
    (or uniformly random actions if None) is applied with ``step(action)`` (default
    ``sim.step``), recording every `stride`-th state until `length` states or
    ``terminated()``."""
    n = check_int("n", n, 1)
    length = check_int("length", length, 2)
    stride = check_int("stride", stride, 1)
    step = sim.step if step is None else step
    sequences = []
    for _ in range(n):
        reset(rng)
        states = [sim.state_vector()]
        ended = False
        for _ in range(length - 1):
            for _ in range(stride):
                step(int(rng.integers(sim.n_actions)) if action is None else action)
                ended = terminated is not None and terminated()
                if ended:
                    break
            states.append(sim.state_vector())
            if ended:
                break
        sequences.append(np.array(states))
    return sequences
