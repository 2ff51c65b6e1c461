"""Evaluation episodes of a discrete-action policy on a dm_control environment."""

from collections.abc import Callable

import dm_env
import numpy as np
from tqdm.auto import tqdm

from diva.actions import action_table, as_environment, state_vector
from diva.checks import check_int
from diva.errors import InvalidInputError
from diva.hooks import hook
from diva.mss import set_start


def _success_hook(env) -> Callable | None:
    success = hook(env.task, "success")
    return None if success is None else (lambda: bool(success(env.physics)))


def policy_step(env, policy, controls: np.ndarray, time_step):
    """One control step of `policy` on `env`: ``(action, next time step)``, the action an
    index into `controls` (the action table), or the control vector itself for a policy
    with ``continuous = True``."""
    if getattr(policy, "continuous", False):
        action = np.array(policy(time_step), dtype=float)
        return action, env.step(action)
    action = int(policy(time_step))
    return action, env.step(controls[action])


def evaluate(env, policy: Callable, episodes: int = 1, seed: int = 0,
             record: bool = False, progress: bool = False, starts=None) -> list[dict]:
    """Runs `episodes` episodes of ``policy(time_step) -> action index`` on `env` (or of
    a policy with ``continuous = True``, e.g. `diva.planning.SamplingPlanner`, returning
    the control vector itself).

    Episode ``i`` reseeds the task's RNG with ``seed + i`` before ``env.reset()``, so each
    episode can be rerun on its own.

    Args:
      env: a dm_control `Environment` with a discrete action table.
      policy: ``time_step -> action index``.
      episodes: number of episodes.
      seed: seed of the first episode.
      record: keep each episode's states and actions.
      progress: a progress bar on stderr.
      starts: None for the environment's own (seeded) starts; else a sequence of
        `episodes` starts or one callable ``rng -> state``, each set after the seeded
        reset as `murphy_sequences` sets its starts (state vectors through the task's
        `set_state`, or ``"target"``, ``"random"``...), the callable drawing from
        ``numpy.random.default_rng(seed + i)``.

    Returns:
      One dict per episode: ``seed``, ``steps`` (control steps run: to the goal, a fall or
      the time limit), ``success`` (the goal met at the end: the task's
      `success(physics)`, else "terminated"), ``reached`` (the goal met at some step) and
      ``first_success`` (the first such step, or None), ``return`` (the sum of the
      task's rewards: the suite's episode return) and, if `record`, ``states``
      ``(steps + 1, d)`` and ``actions`` ``(steps,)``.
    """
    env = as_environment(env)
    episodes = check_int("episodes", episodes)
    if starts is not None and not callable(starts) and not isinstance(starts, str):
        starts = list(starts)
        if len(starts) != episodes:
            raise InvalidInputError(f"starts must give one start per episode ({episodes}), "
                                    f"got {len(starts)}")
    continuous = bool(getattr(policy, "continuous", False))
    _, controls = action_table(env)
    success = _success_hook(env)
    results = []
    for i in tqdm(range(episodes), desc="episodes", disable=not progress, leave=False):
        episode_seed = int(seed) + i
        env.task.random.seed(episode_seed)
        time_step = env.reset()
        if starts is not None:
            start = starts if callable(starts) or isinstance(starts, str) else starts[i]
            set_start(env, start, np.random.default_rng(episode_seed))
            time_step = dm_env.restart(env.task.get_observation(env.physics))
        states = [state_vector(env)] if record else None
        actions = []
        total = 0.0
        steps = 0
        first_success = None
        while not time_step.last():
            action, time_step = policy_step(env, policy, controls, time_step)
            total += float(time_step.reward or 0.0)
            steps += 1
            if first_success is None and success is not None and success():
                first_success = steps
            if record:
                actions.append(action)
                states.append(state_vector(env))
        # A goal task without `success`: ended by termination (discount 0), not the limit.
        held = success() if success is not None else time_step.discount == 0.0
        if first_success is None and held:
            first_success = steps
        result = {"seed": episode_seed, "steps": steps, "success": held,
                  "reached": first_success is not None, "first_success": first_success,
                  "return": total}
        if record:
            result["states"] = np.array(states)
            result["actions"] = np.array(actions, dtype=float if continuous else int)
        results.append(result)
    return results


def summarize(episodes: list[dict]) -> dict:
    """Success rate and median/mean steps of the successful episodes (None if none)."""
    steps = [e["steps"] for e in episodes if e["success"]]
    return {
        "episodes": len(episodes),
        "success_rate": float(np.mean([e["success"] for e in episodes])) if episodes else 0.0,
        "median_steps": float(np.median(steps)) if steps else None,
        "mean_steps": float(np.mean(steps)) if steps else None,
    }
