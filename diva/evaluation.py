"""Evaluation episodes of a discrete-action policy on a dm_control environment."""

from collections.abc import Callable

import numpy as np
from tqdm.auto import tqdm

from diva.actions import action_table, state_vector
from diva.checks import check_int
from diva.hooks import hook


def _success(env, time_step) -> bool:
    success = hook(env.task, "success")
    if success is not None:
        return bool(success(env.physics))
    # A goal task without `success`: ended by termination (discount 0), not the time limit.
    return time_step.discount == 0.0


def evaluate(env, policy: Callable, episodes: int = 1, seed: int = 0,
             record: bool = False, progress: bool = False) -> list[dict]:
    """Runs `episodes` episodes of ``policy(time_step) -> action index`` on `env`.

    Episode ``i`` reseeds the task's RNG with ``seed + i`` before ``env.reset()``, so each
    episode can be rerun on its own.

    Returns:
      One dict per episode: ``seed``, ``steps`` (control steps run: to the goal, a fall or
      the time limit), ``success`` (the task's `success(physics)`, else "terminated"),
      ``return`` and, if `record`, ``states`` ``(steps + 1, d)`` and ``actions`` ``(steps,)``.
    """
    episodes = check_int("episodes", episodes)
    _, controls = action_table(env)
    results = []
    for i in tqdm(range(episodes), desc="episodes", disable=not progress, leave=False):
        episode_seed = int(seed) + i
        env.task.random.seed(episode_seed)
        time_step = env.reset()
        states = [state_vector(env)] if record else None
        actions = []
        total = 0.0
        steps = 0
        while not time_step.last():
            action = int(policy(time_step))
            time_step = env.step(controls[action])
            total += float(time_step.reward or 0.0)
            steps += 1
            if record:
                actions.append(action)
                states.append(state_vector(env))
        result = {"seed": episode_seed, "steps": steps,
                  "success": _success(env, time_step), "return": total}
        if record:
            result["states"] = np.array(states)
            result["actions"] = np.array(actions, dtype=int)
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
