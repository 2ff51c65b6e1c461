"""Exact RankSVM against the linear-time FastRankSVM on the hill-car MSS.

    python benchmarks/ranker_scaling.py > docs/ranker_scaling.md

Friction 0.01; the one neutral MSS from the goal (1,000 states; 1,415 for 10^6 pairs, all
pairs of it). Kendall τ against the exact ranker fitted on 2,000 pairs (the default),
over a 30 x 30 (position, speed) grid; policy: greedy depth 1, 20 valley starts.
"""

import sys
import time

import numpy as np
from page import header  # benchmarks/: the import path

import diva
from diva import tasks
from diva.fast_ranking import FastRankSVM
from diva.metrics import kendall_tau


def main():
    env = tasks.load("hill_car", "reach_top", {"friction": 0.01})
    mss = diva.murphy_sequences(env, length=1000)
    long_mss = diva.murphy_sequences(env, length=1415)
    grid = np.stack(np.meshgrid(np.linspace(-1.2, 0.5, 30), np.linspace(-2.1, 2.1, 30)),
                    axis=-1).reshape(-1, 2)
    reference = diva.RankSVM(gamma=1.0, C=10.0, n_pairs=2000).fit(mss)
    u_ref = reference.decision_function(grid)
    rows = []
    settings = [("exact", 1000, "sampled", mss), ("exact", 2000, "sampled", mss),
                ("exact", 5000, "sampled", mss), ("fast", 1000, "sampled", mss),
                ("fast", 2000, "sampled", mss), ("fast", 10_000, "sampled", mss),
                ("fast", 100_000, "sampled", mss), ("fast", 499_500, "all", mss),
                ("fast", 1_000_405, "all", long_mss)]
    for kind, pairs, constraints, sequences in settings:
        cls = diva.RankSVM if kind == "exact" else FastRankSVM
        ranker = cls(gamma=1.0, C=10.0, n_pairs=pairs, constraints=constraints)
        start = time.perf_counter()
        ranker.fit(sequences)
        fit = time.perf_counter() - start
        episodes = diva.evaluate(env, diva.GreedyPolicy(env, ranker), episodes=20, seed=0)
        s = diva.summarize(episodes)
        tau = kendall_tau(ranker.decision_function(grid), u_ref, variant="a")
        rows.append((kind, ranker.n_constraints_, fit, tau, s))
        print(f"{kind} {ranker.n_constraints_}: {fit:.2f} s", file=sys.stderr)
    out = sys.stdout.write
    out(header("Ranker scaling", "docs/ranker_scaling.md",
               "One core used. Both rankers: γ 1, C 10, states scaled to [0, 1]; "
               "FastRankSVM: 300 Nyström components, squared hinge, L-BFGS.")
        + "| ranker | constraints | fit s | Kendall τ vs exact (2,000) | goal (20) | "
        "median steps |\n|---|---|---|---|---|---|\n")
    for kind, count, fit, tau, s in rows:
        median = "-" if s["median_steps"] is None else f"{s['median_steps']:g}"
        out(f"| {kind} | {count:,} | {fit:.2f} | {tau:.3f} | "
            f"{round(s['success_rate'] * 20)}/20 | {median} |\n")
    same = next(tau for kind, count, _, tau, _ in rows if kind == "fast" and count == 2000)
    out("\nThe exact ranker stops at 6,000 constraints (its (2p)² Gram matrix); the fast one "
        "is linear in the constraints: one L-BFGS evaluation costs O(states x components + "
        "constraints).\n\n"
        "(τ falls as the constraints grow partly because the reference itself is fitted on "
        "2,000 pairs: more constraints change the fitted ordering, not only its "
        "approximation. At 2,000 constraints, where both rankers fit the same data, "
        f"τ = {same:.3f}.)\n")


if __name__ == "__main__":
    main()
