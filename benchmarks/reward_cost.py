"""The reward planner's cost per decision against DIVA's, on the same sampling planner.

    python benchmarks/reward_cost.py > docs/reward_cost.md

For each task of the any-task table with a vectorised reward (`diva.tasks.suite_rewards`):
U learned once with the default (`recipe_config`, seed 100); then, in one process with the
same rollout threads (one per core), DIVA's planner and the reward planner (the same
samples, horizon and knots, scoring the task's reward summed along each plan instead of U
at its end) each decide from the same 200 states of one episode, in turns of 20 decisions
(so that a drift of the machine's speed falls on both alike); the best of 3 rounds per
planner. The goal: the reward planner at most 1.5x DIVA's time per decision.
"""

import sys
import time

import numpy as np
from page import header  # benchmarks/: the import path

from diva.study.suite import learn_suite, recipe_config

TASKS = (("pendulum", "swingup"), ("cartpole", "balance"), ("cartpole", "swingup"),
         ("acrobot", "swingup"), ("point_mass", "easy"), ("reacher", "easy"),
         ("walker", "stand"), ("hopper", "stand"))
DECISIONS, TURN, ROUNDS = 200, 20, 3
GOAL = 1.5


def _states(agent, n: int) -> list[np.ndarray]:
    """The physics states of the first `n` steps of one DIVA episode (seed 100)."""
    env, planner = agent.env, agent.planner()
    planner.reset(100)
    env.task.random.seed(100)
    time_step = env.reset()
    states = []
    for _ in range(n):
        states.append(env.physics.get_state().copy())
        time_step = env.step(planner(time_step))
        if time_step.last():
            time_step = env.reset()
    return states


def _seconds(planner, env, states) -> float:
    """Wall seconds of one decision from each of `states`."""
    start = time.perf_counter()
    for state in states:
        with env.physics.reset_context():
            env.physics.set_state(state)
        planner.plan()
    return time.perf_counter() - start


def measure(domain: str, task: str) -> tuple[float, float]:
    """(DIVA ms, reward planner ms) per decision, best of `ROUNDS`."""
    agent = learn_suite(recipe_config(domain=domain, task=task, seed=100))
    states = _states(agent, DECISIONS)
    planners = {"diva": agent.planner(), "reward": agent.yardstick("reward")}
    for planner in planners.values():
        planner.reset(100)
    best = {name: np.inf for name in planners}
    for _ in range(ROUNDS):
        spent = dict.fromkeys(planners, 0.0)
        for i in range(0, DECISIONS, TURN):
            for name, planner in planners.items():
                spent[name] += _seconds(planner, agent.env, states[i:i + TURN])
        best = {name: min(best[name], spent[name]) for name in planners}
    return 1e3 * best["diva"] / DECISIONS, 1e3 * best["reward"] / DECISIONS


def main() -> None:
    lines = ["| task | horizon | DIVA ms per decision | reward planner ms per decision | "
             "reward ÷ DIVA |", "|---|---|---|---|---|"]
    met = 0
    for domain, task in TASKS:
        print(f"reward_cost: {domain}/{task} ...", file=sys.stderr, flush=True)
        diva_ms, reward_ms = measure(domain, task)
        ratio = reward_ms / diva_ms
        met += ratio <= GOAL
        horizon = recipe_config(domain=domain, task=task).horizon
        lines.append(f"| {domain}/{task} | {horizon} | {diva_ms:.2f} | {reward_ms:.2f} | "
                     f"{ratio:.2f} |")
    sys.stdout.write(
        header("The reward planner's cost per decision, beside DIVA's", "docs/reward_cost.md",
               __doc__.split("\n\n", 2)[2].replace("\n", " "))
        + "\n".join(lines) + f"\n\nAt most {GOAL}x on {met} of {len(TASKS)} tasks.\n")


if __name__ == "__main__":
    main()
