"""The hill-car oracle: convergence, optimality ratios and rank agreement with V*.

    python benchmarks/oracle.py > docs/oracle.md
"""

import os
import platform
import sys

import numpy as np

from diva.baselines import SarsaConfig, SarsaLambda
from diva.evaluation import evaluate
from diva.metrics import kendall_tau
from diva.study import oracle
from diva.study.hill_car import HillCarConfig, hill_car_run

COARSE, FINE = (341, 281), (681, 561)


def ratio(episodes, optimum):
    pairs = [(e["steps"], o["steps"]) for e, o in zip(episodes, optimum, strict=True)
             if e["success"] and o["success"]]
    return (np.mean([a / b for a, b in pairs]) if pairs else float("nan")), len(pairs)


def main():
    out = sys.stdout.write
    out("# Hill car: the optimal-control oracle\n\n"
        f"Made by `python benchmarks/oracle.py > docs/oracle.md` ({platform.machine()}, "
        f"{os.cpu_count()} cores). Value iteration on a grid of (position, speed) from the "
        "goal's left "
        "(x in [-1.2, 0.5] m, dx/dt in [-2.1, 2.1] m/s), transitions from the MuJoCo model "
        "(`mujoco.rollout`, one control step per action), bilinear interpolation; optimal "
        "steps = the oracle's greedy policy on the true model from the 20 seeded valley "
        "starts (seeds 0-19).\n\n"
        f"## Convergence: grid {COARSE[0]} x {COARSE[1]} against {FINE[0]} x {FINE[1]} "
        "(half the spacing)\n\n"
        "| friction | mean optimal steps, coarse | fine | change | solve s (fine) |\n"
        "|---|---|---|---|---|\n")
    fine = {}
    for friction in (0.0, 0.005, 0.01, 0.015, 0.02):
        coarse_oracle = oracle.solve(friction, *COARSE)
        fine_oracle = oracle.solve(friction, *FINE)
        a = oracle.optimal_episodes(coarse_oracle, friction)
        b = oracle.optimal_episodes(fine_oracle, friction)
        ma, mb = np.mean([e["steps"] for e in a]), np.mean([e["steps"] for e in b])
        fine[friction] = (fine_oracle, b)
        out(f"| {friction} | {ma:.2f} | {mb:.2f} | {100 * (ma - mb) / mb:+.2f} % | "
            f"{fine_oracle.seconds:.1f} |\n")
        print(f"oracle {friction}: {mb:.1f}", file=sys.stderr)

    out("\n## Optimality ratio (steps / optimal steps from the same start; mean over the "
        "20 starts where both reached the goal)\n\n"
        "| friction | optimal (mean) | DIVA | DIVA model-free | SARSA(λ) 100 episodes |\n"
        "|---|---|---|---|---|\n")
    taus = []
    for friction in (0.005, 0.01, 0.015, 0.02):
        fine_oracle, optimum = fine[friction]
        cells = []
        for method in ("diva", "diva-mf"):
            _, artifacts = hill_car_run(HillCarConfig(friction=friction,
                                                      method=method))
            r, count = ratio(artifacts.episodes, optimum)
            cells.append(f"{r:.2f} ({count}/20)")
            if method == "diva":
                ranker = artifacts.ranker
        sarsa = SarsaLambda(artifacts.env, SarsaConfig(), seed=0).train()
        r, count = ratio(evaluate(artifacts.env, sarsa.policy, episodes=20, seed=0),
                         optimum)
        cells.append(f"{r:.2f} ({count}/20)")
        out(f"| {friction} | {np.mean([e['steps'] for e in optimum]):.1f} | "
            + " | ".join(cells) + " |\n")
        visited = np.concatenate([e["states"] for e in optimum])
        grid_x, grid_v = np.meshgrid(fine_oracle.positions, fine_oracle.speeds)
        grid = np.stack([grid_x.ravel(), grid_v.ravel()], axis=1)
        reachable = fine_oracle.values.ravel() < oracle.TIME_LIMIT
        pick = np.random.default_rng(0).choice(np.flatnonzero(reachable), 3000, replace=False)
        taus.append((friction,
                     kendall_tau(ranker.decision_function(visited),
                                        -fine_oracle.value(visited)),
                     kendall_tau(ranker.decision_function(grid[pick]),
                                        -fine_oracle.value(grid[pick]))))
        print(f"ratios {friction}: {cells}", file=sys.stderr)

    out("\n## Is U a rank-equivalent of V*? Kendall τ between U and -V*\n\n"
        "| friction | states of the optimal trajectories | 3,000 random reachable grid "
        "states |\n|---|---|---|\n")
    for friction, on_path, on_grid in taus:
        out(f"| {friction} | {on_path:.3f} | {on_grid:.3f} |\n")


if __name__ == "__main__":
    main()
