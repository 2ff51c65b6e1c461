"""Choosing the hill-car ranker by measurement: constraint set, gamma and C.

    python benchmarks/hill_car_ranker.py > docs/hill_car_ranker.md

One 1,000-state neutral MSS from the goal per friction; each ranker setting is fitted to
it and its greedy depth-1 policy evaluated from 20 seeded valley starts (seeds 0-19).
Prints a markdown table: success rate and median steps to the goal per friction.
"""

import itertools
import sys
import time

import numpy as np

import diva
from diva import tasks

FRICTIONS = (0.0, 0.01, 0.02)
EPISODES = 20
CONSTRAINTS = (  # (label, constraints, n_pairs, stride of the MSS states used)
    ("consecutive (999)", "consecutive", 0, 1),
    ("all, every 10th state (4,950)", "all", 0, 10),
    ("sampled 500", "sampled", 500, 1),
    ("sampled 2,000", "sampled", 2000, 1),
    ("sampled 5,000", "sampled", 5000, 1),
)
GAMMAS = (0.2, 1.0, 5.0, 20.0)
CS = (1.0, 10.0, 100.0)


def main():
    rows = []
    sequences, envs = {}, {}
    for friction in FRICTIONS:
        envs[friction] = tasks.load("hill_car", "reach_top", {"friction": friction})
        sequences[friction] = diva.murphy_sequences(envs[friction], n=1, length=1000)
    settings = list(itertools.product(CONSTRAINTS, GAMMAS, CS))
    start = time.perf_counter()
    for k, ((label, constraints, n_pairs, stride), gamma, c) in enumerate(settings):
        cells, fits = [], []
        for friction in FRICTIONS:
            seqs = [s[::stride] for s in sequences[friction]]
            ranker = diva.RankSVM(gamma=gamma, C=c, constraints=constraints,
                                  n_pairs=max(n_pairs, 1), random_state=0)
            t = time.perf_counter()
            ranker.fit(seqs)
            fits.append(time.perf_counter() - t)
            episodes = diva.evaluate(envs[friction], diva.GreedyPolicy(envs[friction], ranker),
                                     episodes=EPISODES, seed=0)
            summary = diva.summarize(episodes)
            cells.append(summary)
        rows.append((label, gamma, c, cells, float(np.mean(fits))))
        print(f"[{k + 1}/{len(settings)}] {label} gamma={gamma} C={c} "
              f"{[s['success_rate'] for s in cells]} ({time.perf_counter() - start:.0f} s)",
              file=sys.stderr)

    out = sys.stdout.write
    out("# Hill car: ranker settings measured\n\n")
    out("Made by `python benchmarks/hill_car_ranker.py > docs/hill_car_ranker.md`. One "
        "1,000-state MSS from the goal with the neutral action; RankSVM on states scaled to "
        f"[0, 1]; greedy depth-1 policy; {EPISODES} episodes from seeded valley starts "
        "(seeds 0-19). Cells: goals reached / episodes, median steps of those that did.\n\n")
    out("| constraints (pairs) | gamma | C | fit s | "
        + " | ".join(f"f = {f}" for f in FRICTIONS) + " |\n")
    out("|---|---|---|---|" + "---|" * len(FRICTIONS) + "\n")
    for label, gamma, c, cells, fit in rows:
        text = []
        for s in cells:
            median = "-" if s["median_steps"] is None else f"{s['median_steps']:g}"
            text.append(f"{round(s['success_rate'] * s['episodes'])}/{s['episodes']}, {median}")
        out(f"| {label} | {gamma:g} | {c:g} | {fit:.2f} | " + " | ".join(text) + " |\n")


if __name__ == "__main__":
    main()
