"""The bicycle figures: data needed (from docs/bicycle_results.md) and one trajectory.

    python benchmarks/bicycle_figures.py [docs/bicycle_results.md] [--out docs/figures]

`bicycle_data.png` plots the "Data needed" table of `benchmarks/bicycle_results.py`
(runs balanced against the number and length of the MSS); `bicycle_trajectory.png` is the
first 30 s of run seed 0 of the default variant on Randløv's model.
"""

import argparse
import re
from pathlib import Path

import numpy as np

from diva.lookahead import LookAhead
from diva.ranking import RankSVM
from diva.study.bicycle import default_variant, sample_sequences
from diva.tasks.randlov import DT, RandlovBicycle
from diva.viz import figures

ROW = re.compile(r"\| `diva bicycle --model randlov --mss (\d+) --length (\d+) --runs \d+` \| "
                 r"(\d+)/(\d+) \|")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("table", nargs="?", default="docs/bicycle_results.md")
    parser.add_argument("--out", default="docs/figures")
    args = parser.parse_args()
    rows = [{"mss": int(m), "length": int(n), "balanced_fraction": int(b) / int(r)}
            for m, n, b, r in ROW.findall(Path(args.table).read_text())]
    if not rows:
        raise SystemExit(f"no 'Data needed' rows in {args.table}")
    print(figures.bicycle_data(rows, Path(args.out) / "bicycle_data.png"))

    config = default_variant(model="randlov")
    rng = np.random.default_rng(0)
    ranker = RankSVM(gamma=config.gamma, C=config.C, constraints=config.constraints,
                     symmetry=RandlovBicycle.symmetry).fit(sample_sequences(config, rng))
    real, planner = RandlovBicycle(seed=0), RandlovBicycle(noise=0.0)
    lookahead = LookAhead(planner, ranker, depth=config.depth)
    states = [real.state_vector()]
    for _ in range(3000):
        planner.state[:] = real.state
        real.act(lookahead.best_action())
        states.append(real.state_vector())
    print(figures.bicycle_trajectory(
        np.array(states), DT, Path(args.out) / "bicycle_trajectory.png",
        "Randløv's bicycle, default DIVA variant (run seed 0), first 30 s"))


if __name__ == "__main__":
    main()
