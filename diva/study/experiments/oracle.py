"""The hill-car oracle: value iteration's convergence (a grid against one of half the
spacing), the optimality ratios of DIVA, model-free DIVA and SARSA(λ) against it, and
whether U is a rank-equivalent of V* (Kendall τ). One stored row per friction."""

from __future__ import annotations

import dataclasses

import numpy as np

from diva.study.experiments.base import Context, Experiment, Protocol, stored_parts
from diva.study.experiments.rows import row_job
from diva.study.runs.jobs import StoredJob

SWEEP = "oracle"
PAGE = "oracle.md"
FRICTIONS = (0.0, 0.005, 0.01, 0.015, 0.02)
COARSE, FINE = (341, 281), (681, 561)
QUICK_GRIDS = ((31, 25), (61, 51))


@dataclasses.dataclass(frozen=True)
class OracleRow:
    """A friction's row: the two grids, and whether the policies are measured against it
    (the optimality ratios and τ; not at friction 0)."""

    friction: float
    coarse: tuple[int, int]
    fine: tuple[int, int]
    ratios: bool


def _ratio(episodes, optimum) -> tuple[float | None, int]:
    pairs = [(e["steps"], o["steps"]) for e, o in zip(episodes, optimum, strict=True)
             if e["success"] and o["success"]]
    return (float(np.mean([a / b for a, b in pairs])) if pairs else None), len(pairs)


def oracle_run(seed: int, friction: float, coarse, fine, ratios: bool) -> dict:
    """The row of `friction`: mean optimal steps on each grid and the fine solve's time;
    with `ratios`, DIVA's, model-free DIVA's and SARSA(λ)'s (100 episodes) steps over the
    fine oracle's from the same 20 starts, and τ(U, −V*) on the optimal trajectories'
    states and on 3,000 random reachable grid states."""
    from diva.baselines import SarsaConfig, SarsaLambda
    from diva.evaluation import evaluate
    from diva.metrics import kendall_tau
    from diva.study import oracle
    from diva.study.hill_car import HillCarConfig, hill_car_run

    coarse_oracle, fine_oracle = oracle.solve(friction, *coarse), oracle.solve(friction, *fine)
    a = oracle.optimal_episodes(coarse_oracle, friction)
    optimum = oracle.optimal_episodes(fine_oracle, friction)
    out = {"steps": 0, "success": True,
           "coarse_mean": float(np.mean([e["steps"] for e in a])),
           "fine_mean": float(np.mean([e["steps"] for e in optimum])),
           "solve_s": fine_oracle.seconds}
    if not ratios:
        return out
    cells = {}
    for method in ("diva", "diva-mf"):
        _, artifacts = hill_car_run(HillCarConfig(friction=friction, method=method))
        cells[method] = _ratio(artifacts.episodes, optimum)
        if method == "diva":
            ranker = artifacts.ranker
    sarsa = SarsaLambda(artifacts.env, SarsaConfig(), seed=seed).train()
    cells["sarsa"] = _ratio(evaluate(artifacts.env, sarsa.policy, episodes=20, seed=seed),
                            optimum)
    visited = np.concatenate([e["states"] for e in optimum])
    grid_x, grid_v = np.meshgrid(fine_oracle.positions, fine_oracle.speeds)
    grid = np.stack([grid_x.ravel(), grid_v.ravel()], axis=1)
    reachable = fine_oracle.values.ravel() < oracle.TIME_LIMIT
    pick = np.random.default_rng(seed).choice(np.flatnonzero(reachable), 3000, replace=False)
    return {**out, "ratios": {m: {"ratio": r, "count": n} for m, (r, n) in cells.items()},
            "tau_path": float(kendall_tau(ranker.decision_function(visited),
                                          -fine_oracle.value(visited))),
            "tau_grid": float(kendall_tau(ranker.decision_function(grid[pick]),
                                          -fine_oracle.value(grid[pick])))}


def rows(protocol: Protocol) -> list[OracleRow]:
    """The page's rows (the quick protocol: small grids at one friction, no policies)."""
    if protocol.name != "full":
        return [OracleRow(0.01, *QUICK_GRIDS, ratios=False)]
    return [OracleRow(f, COARSE, FINE, ratios=f > 0) for f in FRICTIONS]


def jobs(protocol: Protocol) -> list[StoredJob]:
    """One stored row per friction."""
    return [row_job("hill_car/oracle", f"{__name__}:oracle_run", row, 0)
            for row in rows(protocol)]


def _cell(cell: dict) -> str:
    ratio = "nan" if cell["ratio"] is None else f"{cell['ratio']:.2f}"
    return f"{ratio} ({cell['count']}/20)"


def render(context: Context) -> str:
    """The page from the stored rows."""
    keys = rows(context.protocol)
    found = [r["metrics"] for r in context.rows(jobs(context.protocol), SWEEP)]
    (coarse, fine) = keys[0].coarse, keys[0].fine
    convergence = "".join(
        f"| {k.friction} | {m['coarse_mean']:.2f} | {m['fine_mean']:.2f} | "
        f"{100 * (m['coarse_mean'] - m['fine_mean']) / m['fine_mean']:+.2f} % | "
        f"{m['solve_s']:.1f} |\n" for k, m in zip(keys, found, strict=True))
    measured = [(k, m) for k, m in zip(keys, found, strict=True) if k.ratios]
    ratios = "".join(f"| {k.friction} | {m['fine_mean']:.1f} | "
                     + " | ".join(_cell(m["ratios"][x]) for x in ("diva", "diva-mf", "sarsa"))
                     + " |\n" for k, m in measured)
    taus = "".join(f"| {k.friction} | {m['tau_path']:.3f} | {m['tau_grid']:.3f} |\n"
                   for k, m in measured)
    return ("# Hill car: the optimal-control oracle\n\n"
            + context.made_by(EXPERIMENT.name) + " from its stored rows. Value iteration on a "
            "grid of (position, speed) from the goal's left (x in [-1.2, 0.5] m, dx/dt in "
            "[-2.1, 2.1] m/s), transitions from the MuJoCo model (`mujoco.rollout`, one "
            "control step per action), bilinear interpolation; optimal steps = the oracle's "
            "greedy policy on the true model from the 20 seeded valley starts (seeds "
            "0-19); *solve s* the fine solve's wall clock (one worker, not a timing).\n\n"
            f"## Convergence: grid {coarse[0]} x {coarse[1]} against {fine[0]} x {fine[1]} "
            "(half the spacing)\n\n"
            "| friction | mean optimal steps, coarse | fine | change | solve s (fine) |\n"
            "|---|---|---|---|---|\n" + convergence
            + "\n## Optimality ratio (steps / optimal steps from the same start; mean over "
            "the 20 starts where both reached the goal)\n\n"
            "| friction | optimal (mean) | DIVA | DIVA model-free | SARSA(λ) 100 episodes |\n"
            "|---|---|---|---|---|\n" + ratios
            + "\n## Is U a rank-equivalent of V*? Kendall τ between U and -V*\n\n"
            "| friction | states of the optimal trajectories | 3,000 random reachable grid "
            "states |\n|---|---|---|\n" + taus
            + "\nThe reading of these tables is in docs/hill_car.md (the oracle).\n")


_parts = stored_parts("oracle", "oracle page", SWEEP, jobs,
                      lambda context: {PAGE: render(context)})
EXPERIMENT = Experiment("oracle", "hill car", "How many steps does the optimal policy need, "
                        "per friction?", (PAGE,), _parts, jobs)
