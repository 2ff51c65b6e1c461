"""Greedy decisions per second on the hill car, against the raw mj_step bound.

    python benchmarks/lookahead.py [--decisions 5000] [--states 50] [--plain | --lockstep N]

A depth-1 decision applies each of the 3 actions for one control step (15 physics steps)
from the current state, scores the 3 leaves and restores the state: 45 `mj_step`s. The
bound is the time of those 45 physics steps as one raw `mj_step(m, d, 45)` call from the
same states; the ratio is decision time / bound. `--plain`: the Python tree walk instead
of the leaves batched in one `mujoco.rollout` call (the same decisions). Prints one JSON
object. `--lockstep N`: N episodes' decisions made together (`diva.lockstep`: every
episode's leaves in one rollout, one utility call), timed per episode-decision from N of
the same states.
"""

import argparse
import json
import platform
import time

import mujoco
import numpy as np

import diva
from diva import lockstep, tasks
from diva.simulator import LeafRollout


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--decisions", type=int, default=5000)
    parser.add_argument("--states", type=int, default=50, help="trajectory states to time from")
    parser.add_argument("--friction", type=float, default=0.01)
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--plain", action="store_true", help="the tree walk, not batched")
    mode.add_argument("--lockstep", type=int, default=0, metavar="N",
                      help="N episodes' decisions together (default 0: one at a time)")
    args = parser.parse_args()
    if not 0 <= args.lockstep <= args.states:
        parser.error(f"--lockstep must be in [0, --states {args.states}]")

    env = tasks.load("hill_car", "reach_top", {"friction": args.friction, "random": 0})
    ranker = diva.RankSVM(gamma=1.0, C=10.0).fit(diva.murphy_sequences(env, n=1, length=1000))
    policy = diva.GreedyPolicy(env, ranker, batched=not args.plain)
    sim, lookahead = policy.simulator, policy.lookahead
    n_steps = sim.n_actions * sim.n_sub_steps
    (episode,) = diva.evaluate(env, policy, episodes=1, seed=0, record=True)
    picks = episode["states"][np.linspace(0, episode["steps"], args.states).astype(int)]

    # For each state along a real trajectory: `repeat` decisions (each ends where it began),
    # the tree walk and the scoring alone, then `repeat` x (restore + mj_step(45)) with the
    # restore's own cost subtracted.
    model, data = env.physics.model.ptr, env.physics.data.ptr
    repeat = max(1, args.decisions // args.states)
    buffer = sim.new_buffer()
    timings = dict.fromkeys(("decision", "walk", "score", "raw", "restore"), 0.0)

    def timed(key, body):
        start = time.perf_counter()
        for _ in range(repeat):
            body()
        timings[key] += time.perf_counter() - start

    if args.lockstep:
        # N copies, each in one of the picked states; one batched decision step at a time.
        copies = [lockstep.copy_environment(env) for _ in range(args.lockstep)]
        sims = [diva.MuJoCoSimulator.from_env(c) for c in copies]
        leaves = LeafRollout(sims[0], 1, capacity=len(sims))
        score = lockstep.grouped_scorer(ranker)

        def together():
            score(leaves(sims), sim.n_actions).reshape(len(sims), -1).argmax(axis=1)

        for start in range(0, len(picks) - args.lockstep + 1, args.lockstep):
            for c, state in zip(copies, picks[start:start + args.lockstep], strict=True):
                c.task.set_state(c.physics, state)
            timed("decision", together)
        # Counted per episode-decision below, over all picks: the batches covered fewer
        # when N does not divide them.
        timings["decision"] *= len(picks) / (len(picks) // args.lockstep * args.lockstep)

    for state in picks:
        env.task.set_state(env.physics, state)
        sim.save(buffer)
        if not args.lockstep:
            timed("decision", policy)
        leaves = lookahead.leaf_states().copy()
        timed("walk", lookahead.leaf_states)
        timed("score", lambda leaves=leaves: ranker.decision_function(leaves))
        timed("raw", lambda: (sim.restore(buffer), mujoco.mj_step(model, data, n_steps)))
        timed("restore", lambda: sim.restore(buffer))
    count = repeat * len(picks)
    decision = timings["decision"] / count
    raw = (timings["raw"] - timings["restore"]) / count
    print(json.dumps({
        "benchmark": "hill_car greedy depth 1",
        "path": "tree walk" if args.plain else (
            f"lockstep of {args.lockstep} episodes" if args.lockstep else "batched rollout"),
        "command": "python benchmarks/lookahead.py",
        "machine": f"{platform.machine()}, {platform.python_implementation()} "
                   f"{platform.python_version()}, mujoco {mujoco.__version__}",
        "decisions": count,
        "support_states": len(ranker.dual_coef_),
        "physics_steps_per_decision": n_steps,
        "decisions_per_s": 1.0 / decision,
        "decision_us": 1e6 * decision,
        "tree_walk_us": 1e6 * timings["walk"] / count,
        "utility_us": 1e6 * timings["score"] / count,
        "raw_mj_step_us": 1e6 * raw,
        "ratio_to_raw_mj_step": decision / raw,
    }, indent=1))


if __name__ == "__main__":
    main()
