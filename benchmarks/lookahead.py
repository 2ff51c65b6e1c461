"""Greedy decisions per second on the hill car, against the raw mj_step bound.

    python benchmarks/lookahead.py [--decisions 5000]

A decision at depth 1 applies each of the 3 actions for one control step (15 physics steps)
from the current state and restores it: 45 `mj_step`s. The bound is the time of 45 raw
`mj_step` calls; the ratio is decision time / bound. Prints one JSON object.
"""

import argparse
import json
import platform
import time

import mujoco

import diva
from diva import tasks


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--decisions", type=int, default=5000)
    parser.add_argument("--friction", type=float, default=0.01)
    args = parser.parse_args()

    env = tasks.load("hill_car", "reach_top", {"friction": args.friction, "random": 0})
    env.reset()
    ranker = diva.RankSVM(gamma=1.0, C=10.0).fit(diva.murphy_sequences(env, n=1, length=1000))
    policy = diva.GreedyPolicy(env, ranker)
    sim = policy.simulator
    n_steps = sim.n_actions * sim.n_sub_steps

    # Decisions from a spread of states along a real trajectory.
    (episode,) = diva.evaluate(env, policy, episodes=1, seed=0, record=True)
    states = episode["states"]

    model, data = env.physics.model.ptr, env.physics.data.ptr
    start = time.perf_counter()
    for i in range(args.decisions):
        env.task.set_state(env.physics, states[i % len(states)])
        policy(None)
    total = time.perf_counter() - start
    set_cost_start = time.perf_counter()
    for i in range(args.decisions):
        env.task.set_state(env.physics, states[i % len(states)])
    set_cost = time.perf_counter() - set_cost_start
    decision = (total - set_cost) / args.decisions

    # Parts of a decision: the tree walk without scoring, and the utility on 3 leaves.
    lookahead = policy.lookahead
    start = time.perf_counter()
    for _ in range(args.decisions):
        leaves = lookahead.leaf_states()
    walk = (time.perf_counter() - start) / args.decisions
    start = time.perf_counter()
    for _ in range(args.decisions):
        ranker.decision_function(leaves)
    score = (time.perf_counter() - start) / args.decisions

    buffer = sim.new_buffer()
    sim.save(buffer)
    start = time.perf_counter()
    for _ in range(args.decisions):
        mujoco.mj_step(model, data, n_steps)
    raw = (time.perf_counter() - start) / args.decisions
    sim.restore(buffer)

    print(json.dumps({
        "benchmark": "hill_car greedy depth 1",
        "machine": f"{platform.machine()}, {platform.python_implementation()} "
                   f"{platform.python_version()}, mujoco {mujoco.__version__}",
        "decisions": args.decisions,
        "support_states": len(ranker.dual_coef_),
        "physics_steps_per_decision": n_steps,
        "decisions_per_s": 1.0 / decision,
        "decision_us": 1e6 * decision,
        "tree_walk_us": 1e6 * walk,
        "utility_us": 1e6 * score,
        "raw_mj_step_us": 1e6 * raw,
        "ratio_to_raw_mj_step": decision / raw,
        "ratio_walk_to_raw_mj_step": walk / raw,
    }, indent=1))


if __name__ == "__main__":
    main()
