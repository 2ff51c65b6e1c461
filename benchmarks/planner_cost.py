"""What a planning step of the sampling planner costs beside its own rollout.

    python benchmarks/planner_cost.py > docs/planner_cost.md

Cartpole swingup, 32 plans x 50 control steps scored by U at the end, the falls recipe's
utility learned at seed 100: one planning step's wall time beside the raw cost of its
samples x horizon physics steps through `mujoco.rollout` alone, split into rollout, state
vectors and utility, for 0 (the calling thread), 1 and 2 rollout threads.
"""

import sys
import time

import mujoco
import numpy as np
from page import header  # benchmarks/: the import path

from diva.planning import SamplingPlanner
from diva.study import pipeline
from diva.study.suite import SuiteTask, make_suite_env, paper_config


def _timed(call, repeats: int) -> float:
    call()  # warm: pools and buffers built
    start = time.perf_counter()
    for _ in range(repeats):
        call()
    return (time.perf_counter() - start) / repeats


def main() -> None:
    config = paper_config(domain="cartpole", task="swingup", seed=100)
    env = make_suite_env(config)
    utility = pipeline.learn(SuiteTask(config, env), config.ranking).utility
    env.reset()
    rows = []
    for threads in (0, 1, 2):
        planner = SamplingPlanner(env, utility, nthread=threads, seed=0)
        plans = np.clip(planner.nominal + np.random.default_rng(0).normal(
            0, 0.5, (planner.samples, *planner.nominal.shape)), planner.low, planner.high)
        repeats = 30
        decision = _timed(planner.plan, repeats)
        physics = _timed(lambda p=planner, x=plans: p.rollout(x), repeats)
        finals = planner.rollout(plans)[:, -1]
        vectors = _timed(lambda p=planner, x=finals: p.state_vectors(x), repeats)
        states = planner.state_vectors(finals)
        scoring = _timed(lambda x=states: utility.decision_function(x), repeats)
        steps = planner.samples * planner.horizon * planner.n_sub_steps
        model, data = env.physics.model.ptr, mujoco.MjData(env.physics.model.ptr)
        raw = _timed(lambda m=model, d=data, n=steps: mujoco.mj_step(m, d, n), 5)
        rows.append(f"| {threads} | {steps:,} | {decision * 1e3:.2f} | {physics * 1e3:.2f} | "
                    f"{vectors * 1e3:.2f} | {scoring * 1e3:.2f} | {raw * 1e3:.2f} | "
                    f"{decision / physics:.2f} | {1 / decision:.0f} |\n")
        planner.close()
    sys.stdout.write(
        header("What a planning step costs", "docs/planner_cost.md")
        + "Cartpole swingup, the "
        f"planner's default sizes ({planner.samples} plans x {planner.horizon} control "
        "steps, scored by U at the end), the falls recipe's utility learned at seed 100 "
        "(its support vectors scored on the leaves). *Rollout*: the one `mujoco.rollout` "
        "call of the plans (inputs built, states read back); *raw physics*: the same "
        "number of `mj_step`s in one C call on one `MjData`; *decision ÷ rollout* is the "
        "planner's overhead over its physics. Mean of 30 decisions after one warm-up, "
        "milliseconds.\n\n"
        "| rollout threads | physics steps per decision | decision ms | rollout ms | state "
        "vectors ms | utility ms | raw physics ms (one thread) | decision ÷ rollout | "
        "decisions per s |\n|---|---|---|---|---|---|---|---|---|\n" + "".join(rows))


if __name__ == "__main__":
    main()
