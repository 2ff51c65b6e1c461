"""Why model-free DIVA fails on the bicycle: Proposition 2 and the Qutility's choices.

    python benchmarks/bicycle_qutility.py > docs/bicycle_qutility.md

On Randløv's model, with the default variant's utility (run seed 0): over 200 states near
upright (the MSS start box scaled by 0.3), the fraction where `argmax_a Q_U(s, a)` equals
the model-based depth-2 choice, and how often each policy picks each action.
"""

import sys

import numpy as np

from diva.lookahead import LookAhead
from diva.ranking import RankSVM
from diva.study.bicycle import default_variant, fit_qutility, sample_sequences, start_sampler
from diva.tasks.randlov import RandlovBicycle


def main():
    out = sys.stdout.write
    base = default_variant(model="randlov", method="diva-mf")
    rng = np.random.default_rng(0)
    ranker = RankSVM(gamma=base.gamma, C=base.C, constraints=base.constraints,
                     symmetry=RandlovBicycle.symmetry).fit(sample_sequences(base, rng))
    planner = RandlovBicycle(noise=0.0)
    lookahead = LookAhead(planner, ranker, depth=base.depth)
    start = start_sampler(base)
    states = np.array([0.3 * start(rng) for _ in range(200)])
    model_based = []
    for state in states:
        planner.state[:] = state
        model_based.append(lookahead.best_action())
    model_based = np.array(model_based)
    names = planner.action_names
    out("# Bicycle: the Qutility against the model-based choice (Randløv's model)\n\n"
        "Made by `python benchmarks/bicycle_qutility.py > docs/bicycle_qutility.md`.\n\n"
        "| policy | agreement with model-based | " + " | ".join(names) + " |\n"
        "|---|---|" + "---|" * len(names) + "\n")
    counts = np.bincount(model_based, minlength=len(names))
    out("| model-based depth 2 | 100 % | " + " | ".join(map(str, counts)) + " |\n")
    for pairs, kappa, q_gamma in ((5000, 0.01, 10.0), (2000, 0.01, 1.0), (2000, 0.05, 10.0)):
        config = default_variant(model="randlov", method="diva-mf", pairs=pairs,
                                 kappa=kappa, q_gamma=q_gamma)
        qutility = fit_qutility(config, ranker, np.random.default_rng(1))
        chosen = qutility.best_actions(states)
        counts = np.bincount(chosen, minlength=len(names))
        out(f"| Qutility: {pairs} pairs, κ {kappa}, γ {q_gamma} | "
            f"{100 * np.mean(chosen == model_based):.0f} % | "
            + " | ".join(map(str, counts)) + " |\n")


if __name__ == "__main__":
    main()
