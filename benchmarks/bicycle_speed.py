"""Speed of the default bicycle look-ahead on the MuJoCo model (one core).

    python benchmarks/bicycle_speed.py [--steps 30000]

Runs `--steps` control steps, each a depth-2 greedy decision (5 + 25 look-ahead control
steps = 150 physics steps) plus the real step; a fall resets the episode, so the count is
exact whatever the utility (the default variant's, learned on run seed 0). The bound is
the raw `mj_step` time of the same physics steps. Prints one JSON object.
"""

import argparse
import json
import platform
import time

import mujoco
import numpy as np

import diva
from diva import tasks
from diva.study.bicycle import BicycleConfig, bicycle_ranker, sample_sequences


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=30000)
    args = parser.parse_args()
    # The 4-D depth-2 variant (the paper's data every 10th state, mirrored) these
    # timings were first taken with; the MuJoCo default holds each action 5 steps.
    config = BicycleConfig(model="mujoco", stride=10, mirror=True)
    env = tasks.load("bicycle", "balance", {"random": 0, "time_limit": 1e9})
    ranker = bicycle_ranker(config, 0).fit(sample_sequences(config, np.random.default_rng(0), env))
    policy = diva.GreedyPolicy(env, ranker, depth=config.depth, hold=config.hold)
    _, controls = diva.action_table(env)
    time_step = env.reset()
    falls = 0
    decide = step = 0.0
    start = time.perf_counter()
    for _ in range(args.steps):
        t0 = time.perf_counter()
        action = policy(time_step)
        t1 = time.perf_counter()
        time_step = env.step(controls[action])
        step += time.perf_counter() - t1
        decide += t1 - t0
        if time_step.last():
            falls += 1
            time_step = env.reset()
    total = time.perf_counter() - start
    sim = policy.simulator
    physics_steps = (5 + 25) * sim.n_sub_steps
    buffer = sim.new_buffer()
    sim.save(buffer)
    model, data = env.physics.model.ptr, env.physics.data.ptr
    t0 = time.perf_counter()
    for _ in range(2000):
        sim.restore(buffer)
        mujoco.mj_step(model, data, physics_steps)
    raw = (time.perf_counter() - t0) / 2000
    print(json.dumps({
        "benchmark": "bicycle (MuJoCo) greedy depth 2, 5 actions",
        "command": "python benchmarks/bicycle_speed.py",
        "machine": f"{platform.machine()}, CPython {platform.python_version()}, "
                   f"mujoco {mujoco.__version__}",
        "control_steps": args.steps, "falls_reset": falls, "episode_s": total,
        "decision_us": 1e6 * decide / args.steps, "env_step_us": 1e6 * step / args.steps,
        "decisions_per_s": args.steps / decide,
        "physics_steps_per_decision": physics_steps,
        "raw_mj_step_us_same_steps": 1e6 * raw,
        "ratio_to_raw_mj_step": decide / args.steps / raw,
        "support_states": len(ranker.dual_coef_),
    }, indent=1))


if __name__ == "__main__":
    main()
