"""Why the paper's bicycle recipe fails: label truthfulness and look-ahead visibility.

    python benchmarks/bicycle_visibility.py > docs/bicycle_visibility.md

1. Label truthfulness: in MSS of the paper's recipe, the fraction of within-sequence
   pairs (earlier, later) in which |tilt| grew, against the spacing of the states.
2. Look-ahead visibility: from states of a balanced trajectory (near upright), the spread
   of tilt and tilt rate across the 5 first actions after the look-ahead horizon.
3. The look-ahead with a hand-made utility `-|ω + ω̇/2.15| - 0.01|θ|` (not DIVA: a check
   that the look-ahead itself can balance): steps balanced (of 2,000) against depth/hold.
4. On MuJoCo at depth 1, hold 5 (where the hand-made utility balances): the first actions
   chosen by a learned utility (the default variant's, run seed 0) against the hand-made
   utility's, over the near-upright states of section 2.
"""

import sys

import numpy as np

import diva
from diva import tasks
from diva.study.bicycle import BicycleConfig, label_truthfulness, sample_sequences
from diva.tasks.randlov import RandlovBicycle


def hand(states):
    return -np.abs(states[:, 1] + states[:, 3] / 2.15) - 0.01 * np.abs(states[:, 0])


def spread(sim, states, set_state, depth_hold):
    depth, hold = depth_hold
    lookahead = diva.LookAhead(sim, hand, depth=depth, hold=hold)
    tilt, rate = [], []
    for state in states:
        set_state(state)
        leaves = lookahead.leaf_states().reshape(sim.n_actions, -1, 4)
        first = leaves[:, 0]  # the first action followed by action 0 (nothing)
        tilt.append(np.ptp(first[:, 1]))
        rate.append(np.ptp(first[:, 3]))
    return float(np.median(tilt)), float(np.median(rate))


def main():
    out = sys.stdout.write
    out("# Bicycle: label truthfulness and look-ahead visibility\n\n"
        "Made by `python benchmarks/bicycle_visibility.py > docs/bicycle_visibility.md`.\n\n"
        "## 1. Label truthfulness of the paper's MSS (20 MSS x 5 states, 10 seeds)\n\n"
        "| spacing of states | Randløv | MuJoCo |\n|---|---|---|\n")
    env = tasks.load("bicycle", "balance", {"random": 0})
    for stride in (1, 2, 5, 10, 20):
        cells = []
        for model in ("randlov", "mujoco"):
            config = BicycleConfig(model=model, stride=stride)
            values = [label_truthfulness(sample_sequences(config, np.random.default_rng(s), env))
                      for s in range(10)]
            cells.append(f"{np.mean(values):.2f}")
        out(f"| {stride} step(s) = {0.01 * stride:g} s | " + " | ".join(cells) + " |\n")

    # A near-upright trajectory: the hand-made utility, depth 1 hold 5, on MuJoCo.
    policy = diva.GreedyPolicy(env, hand, depth=1, hold=5)
    (episode,) = diva.evaluate(env, policy, episodes=1, seed=0, record=True)
    states = episode["states"][::20][:50]
    mj_sim = diva.MuJoCoSimulator.from_env(env)
    bike = RandlovBicycle(noise=0.0)

    def set_mujoco(state):
        env.task.set_state(env.physics, state)

    def set_randlov(state):
        bike.state[:] = state

    out("\n## 2. Look-ahead visibility: spread across the 5 first actions (median over 50 "
        "near-upright states)\n\n| horizon | MuJoCo tilt spread (rad) | MuJoCo tilt-rate "
        "spread (rad/s) | Randløv tilt spread | Randløv tilt-rate spread |\n"
        "|---|---|---|---|---|\n")
    for depth_hold in ((1, 1), (2, 1), (1, 5), (2, 3), (2, 5)):
        mj = spread(mj_sim, states, set_mujoco, depth_hold)
        rl = spread(bike, states, set_randlov, depth_hold)
        depth, hold = depth_hold
        out(f"| depth {depth}, hold {hold} ({0.01 * depth * hold:g} s) | {mj[0]:.5f} | "
            f"{mj[1]:.4f} | {rl[0]:.5f} | {rl[1]:.4f} |\n")

    out("\n## 3. The look-ahead with a hand-made utility (MuJoCo, 3 seeds, 2,000 steps)\n\n"
        "| depth, hold | steps balanced per run |\n|---|---|\n")
    for depth, hold in ((1, 1), (2, 1), (1, 5), (2, 3), (1, 10)):
        steps = []
        for seed in range(3):
            run_env = tasks.load("bicycle", "balance", {"random": seed, "time_limit": 20.0})
            (result,) = diva.evaluate(run_env, diva.GreedyPolicy(run_env, hand, depth=depth,
                                                                 hold=hold),
                                      episodes=1, seed=seed)
            steps.append(result["steps"])
        out(f"| {depth}, {hold} | {', '.join(map(str, steps))} |\n")

    config = BicycleConfig(model="mujoco", stride=10, mirror=True)  # the 4-D variant
    ranker = diva.RankSVM(gamma=config.gamma, C=config.C, constraints=config.constraints,
                          symmetry=RandlovBicycle.symmetry)
    ranker.fit(sample_sequences(config, np.random.default_rng(0), env))
    by_hand = diva.LookAhead(mj_sim, hand, depth=1, hold=5)
    learned = diva.LookAhead(mj_sim, ranker, depth=1, hold=5)
    names = diva.action_table(env)[0]
    table = np.zeros((len(names), len(names)), dtype=int)
    for state in states:
        set_mujoco(state)
        table[by_hand.best_action(), learned.best_action()] += 1
    out("\n## 4. First actions at depth 1, hold 5 on MuJoCo: hand-made (rows) against the "
        "learned utility of the default variant (columns), 50 near-upright states\n\n"
        "| hand \\ learned | " + " | ".join(names) + " |\n|---|" + "---|" * len(names) + "\n")
    for name, row in zip(names, table, strict=True):
        out(f"| {name} | " + " | ".join(map(str, row)) + " |\n")
    out(f"\nAgreement: {np.trace(table)} of {table.sum()}.\n")


if __name__ == "__main__":
    main()
