"""Greedy look-ahead decisions against the raw mj_step bound (the hill car or the MuJoCo bicycle).

    python benchmarks/lookahead.py [--task hill_car|bicycle] [--steps N]
                                   [--plain | --lockstep N] [--timestep DT]

hill_car: the utility of `diva demo` (one 1,000-state MSS at friction 0.01), depth 1: each
of the 3 actions for one control step of 15 physics steps, 45 a decision. bicycle: the
MuJoCo default (`default_variant("mujoco")`, its utility learned on run seed 0), depth 1,
each of the 5 actions held 5 control steps, 125 physics steps a decision. Runs `--steps`
control steps (default 5,000 on the hill car, 30,000 on the bicycle), each a greedy
decision and the real step; an episode's end (the goal, a fall) resets it, so the count
is exact whatever the utility. From 50 states along the way: the bound (the decision's
physics steps as one raw `mj_step(m, d, n)`, a restore's own cost subtracted) and the
utility's scoring of the decision's leaves. `--plain`: the Python tree walk instead of the
leaves batched in one `mujoco.rollout` call (the same decisions, tests/test_speed.py).
`--lockstep N` (hill car): N copies decide together (`diva.lockstep`: every copy's leaves
in one rollout, one utility call), timed per copy-decision from the same states.
`--timestep` (bicycle): the physics timestep instead of the model's 2 ms (its fidelity:
benchmarks/bicycle_timestep.py). Prints one JSON object.
"""

import argparse
import json
import sys
import time

import mujoco
import numpy as np

import diva
from diva import lockstep, tasks
from diva.simulator import LeafRollout

SAMPLES = 50  # states the bound and the scoring are timed from
REPEAT = 40  # timings per sampled state


def learned(args):
    """(env, utility, ranker, hold) of `args.task`."""
    if args.task == "hill_car":
        env = tasks.load("hill_car", "reach_top", {"friction": 0.01, "random": 0})
        ranker = diva.RankSVM(gamma=1.0, C=10.0).fit(diva.murphy_sequences(env, length=1000))
        return env, ranker, ranker, 1
    from diva.study.bicycle import MAX_STEPS, default_variant, learn

    config = default_variant("mujoco", steps=MAX_STEPS)  # no time limit: falls reset
    found = learn(config, 0)  # the utility is learned at the model's own timestep
    env = found.task.env
    if args.timestep is not None:
        env = tasks.load("bicycle", "balance", {"random": 0, "timestep": args.timestep,
                                                "time_limit": MAX_STEPS * 0.01})
    return env, found.utility, found.ranker, config.hold


def timed(call, repeat: int = REPEAT) -> float:
    start = time.perf_counter()
    for _ in range(repeat):
        call()
    return time.perf_counter() - start


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", choices=("hill_car", "bicycle"), default="hill_car")
    parser.add_argument("--steps", type=int, help="control steps (default 5,000 / 30,000)")
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--plain", action="store_true", help="the tree walk, not batched")
    mode.add_argument("--lockstep", type=int, default=0, metavar="N",
                      help="hill car: N copies' decisions together (default 0: one at a time)")
    parser.add_argument("--timestep", type=float, help="bicycle: physics timestep (s)")
    args = parser.parse_args()
    if not 0 <= args.lockstep <= SAMPLES or (args.lockstep and args.task != "hill_car"):
        parser.error(f"--lockstep is the hill car's, in [0, {SAMPLES}]")
    if args.timestep is not None and args.task != "bicycle":
        parser.error("--timestep is the bicycle's")
    steps = args.steps or (5000 if args.task == "hill_car" else 30000)

    env, utility, ranker, hold = learned(args)
    policy = diva.GreedyPolicy(env, utility, depth=1, hold=hold, batched=not args.plain)
    _, controls = diva.action_table(env)
    sim, lookahead = policy.simulator, policy.lookahead
    time_step, resets, decide, samples = env.reset(), 0, 0.0, []
    start = time.perf_counter()
    for index in range(steps):
        t0 = time.perf_counter()
        action = policy(time_step)
        decide += time.perf_counter() - t0
        if index % max(1, steps // SAMPLES) == 0 and len(samples) < SAMPLES:
            buffer = sim.new_buffer()
            sim.save(buffer)
            samples.append((buffer, diva.state_vector(env)))
        time_step = env.step(controls[action])
        if time_step.last():
            resets += 1
            time_step = env.reset()
    total = time.perf_counter() - start
    physics_steps = sim.n_actions * hold * sim.n_sub_steps
    model, data = env.physics.model.ptr, env.physics.data.ptr
    raw = restore = score = 0.0
    for buffer, _ in samples:
        sim.restore(buffer)
        leaves = lookahead.leaf_states().copy()
        raw += timed(lambda b=buffer: (sim.restore(b), mujoco.mj_step(model, data,
                                                                      physics_steps)))
        restore += timed(lambda b=buffer: sim.restore(b))
        score += timed(lambda leaves=leaves: lookahead.utility(leaves))
    count = REPEAT * len(samples)
    bound = (raw - restore) / count
    decision = decide / steps
    if args.lockstep:  # N copies, each in one of the sampled states, one decision together
        copies = [lockstep.copy_environment(env) for _ in range(args.lockstep)]
        sims = [diva.MuJoCoSimulator.from_env(c) for c in copies]
        leaves = LeafRollout(sims[0], 1, capacity=len(sims))
        grouped = lockstep.grouped_scorer(ranker)
        together = 0.0
        batches = range(0, len(samples) - args.lockstep + 1, args.lockstep)
        for first in batches:
            for c, (_, state) in zip(copies, samples[first:first + args.lockstep], strict=True):
                c.task.set_state(c.physics, state)
            together += timed(lambda: grouped(leaves(sims), sim.n_actions)
                              .reshape(len(sims), -1).argmax(axis=1))
        decision = together / (REPEAT * len(batches) * args.lockstep)
    flags = " ".join(sys.argv[1:])
    print(json.dumps({
        "benchmark": f"{args.task} greedy depth 1, hold {hold}",
        "command": "python benchmarks/lookahead.py" + (f" {flags}" if flags else ""),
        "path": "tree walk" if args.plain else (
            f"lockstep of {args.lockstep}" if args.lockstep else "batched rollout"),
        "timestep_s": float(env.physics.model.opt.timestep),
        "control_steps": steps, "resets": resets, "episode_s": total,
        "support_states": len(np.atleast_1d(ranker.dual_coef_)),
        "physics_steps_per_decision": physics_steps,
        "decision_us": 1e6 * decision, "decisions_per_s": 1.0 / decision,
        "raw_mj_step_us": 1e6 * bound, "ratio_to_raw_mj_step": decision / bound,
        "utility_us": 1e6 * score / count,
        "utility_share_of_physics": score / count / bound,
    }, indent=1))


if __name__ == "__main__":
    main()
