"""Greedy decisions per second on the hill car, against the raw mj_step bound.

    python benchmarks/lookahead.py [--decisions 5000] [--states 50] [--plain]

A depth-1 decision applies each of the 3 actions for one control step (15 physics steps)
from the current state, scores the 3 leaves and restores the state: 45 `mj_step`s. The
bound is the time of those 45 physics steps as one raw `mj_step(m, d, 45)` call from the
same states; the ratio is decision time / bound. `--plain`: the Python tree walk instead
of the leaves batched in one `mujoco.rollout` call (the same decisions). Prints one JSON
object.
"""

import argparse
import json
import platform
import time

import mujoco
import numpy as np

import diva
from diva import tasks


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--decisions", type=int, default=5000)
    parser.add_argument("--states", type=int, default=50, help="trajectory states to time from")
    parser.add_argument("--friction", type=float, default=0.01)
    parser.add_argument("--plain", action="store_true", help="the tree walk, not batched")
    args = parser.parse_args()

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

    for state in picks:
        env.task.set_state(env.physics, state)
        sim.save(buffer)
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
        "path": "tree walk" if args.plain else "batched rollout",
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
