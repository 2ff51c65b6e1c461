"""Speed of the default bicycle look-ahead on the MuJoCo model (one core).

    python benchmarks/bicycle_speed.py [--steps 30000] [--plain] [--timestep DT]

The MuJoCo default (`default_variant("mujoco")`, its utility learned on run seed 0):
depth 1, each of the 5 actions held 5 control steps = 125 physics steps per decision.
Runs `--steps` control steps, each a greedy decision plus the real step; a fall resets
the episode, so the count is exact whatever the utility. The bound is the raw `mj_step`
time of the same physics steps from the same states; the utility's share is its scoring
of the decisions' leaves. `--plain`: the Python tree walk instead of the leaves batched in
one `mujoco.rollout` call (the same decisions, tests/test_speed.py). `--timestep`: the
physics timestep instead of the model's 2 ms (fewer physics steps per decision; its
fidelity: benchmarks/bicycle_timestep.py). Prints one JSON object.
"""

import argparse
import json
import platform
import time

import mujoco
import numpy as np

import diva
from diva import tasks
from diva.study.bicycle import MAX_STEPS, default_variant, learn


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=30000)
    parser.add_argument("--plain", action="store_true", help="the tree walk, not batched")
    parser.add_argument("--timestep", type=float, help="physics timestep (s)")
    args = parser.parse_args()
    config = default_variant("mujoco", steps=MAX_STEPS)  # no time limit: falls reset
    learned = learn(config, 0)  # the utility is learned at the model's own timestep
    env = learned.env
    if args.timestep is not None:
        env = tasks.load("bicycle", "balance", {"random": 0, "timestep": args.timestep,
                                                "time_limit": MAX_STEPS * 0.01})
    policy = diva.GreedyPolicy(env, learned.utility, depth=config.depth, hold=config.hold,
                               batched=not args.plain)
    _, controls = diva.action_table(env)
    sim, lookahead = policy.simulator, policy.lookahead
    time_step = env.reset()
    falls = 0
    decide = step = 0.0
    samples = []  # full states to time the bound and the scoring from
    start = time.perf_counter()
    for index in range(args.steps):
        t0 = time.perf_counter()
        action = policy(time_step)
        t1 = time.perf_counter()
        time_step = env.step(controls[action])
        step += time.perf_counter() - t1
        decide += t1 - t0
        if index % max(1, args.steps // 50) == 0:
            buffer = sim.new_buffer()
            sim.save(buffer)
            samples.append(buffer)
        if time_step.last():
            falls += 1
            time_step = env.reset()
    total = time.perf_counter() - start
    physics_steps = sim.n_actions * config.hold * sim.n_sub_steps
    model, data = env.physics.model.ptr, env.physics.data.ptr
    repeat = 40
    raw = restore = score = 0.0
    for buffer in samples:
        sim.restore(buffer)
        leaves = lookahead.leaf_states().copy()
        t0 = time.perf_counter()
        for _ in range(repeat):
            sim.restore(buffer)
            mujoco.mj_step(model, data, physics_steps)
        t1 = time.perf_counter()
        for _ in range(repeat):
            sim.restore(buffer)
        t2 = time.perf_counter()
        for _ in range(repeat):
            lookahead.utility(leaves)
        t3 = time.perf_counter()
        raw, restore, score = raw + t1 - t0, restore + t2 - t1, score + t3 - t2
    count = repeat * len(samples)
    bound = (raw - restore) / count
    print(json.dumps({
        "benchmark": "bicycle (MuJoCo) default look-ahead: depth 1, hold 5, 5 actions",
        "command": "python benchmarks/bicycle_speed.py" + (" --plain" if args.plain else "")
                   + (f" --timestep {args.timestep:g}" if args.timestep else ""),
        "timestep_s": float(env.physics.model.opt.timestep),
        "path": "tree walk" if args.plain else "batched rollout",
        "machine": f"{platform.machine()}, CPython {platform.python_version()}, "
                   f"mujoco {mujoco.__version__}",
        "control_steps": args.steps, "falls_reset": falls, "episode_s": total,
        "decision_us": 1e6 * decide / args.steps, "env_step_us": 1e6 * step / args.steps,
        "decisions_per_s": args.steps / decide,
        "physics_steps_per_decision": physics_steps,
        "raw_mj_step_us_same_steps": 1e6 * bound,
        "ratio_to_raw_mj_step": decide / args.steps / bound,
        "utility_us": 1e6 * score / count,
        "utility_share_of_physics": score / count / bound,
        "support_states": len(np.atleast_1d(learned.ranker.dual_coef_)),
    }, indent=1))


if __name__ == "__main__":
    main()
