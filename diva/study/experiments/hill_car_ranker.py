"""Choosing the hill-car ranker by measurement: the constraint set, γ and C. One
1,000-state neutral MSS from the goal per friction; each ranker setting is fitted to it
and its greedy depth-1 policy evaluated from 20 seeded valley starts (seeds 0-19). One
stored row per setting and friction."""

from __future__ import annotations

import dataclasses
import itertools
import statistics

from diva.study.experiments.base import Context, Experiment, Protocol, stored_parts
from diva.study.experiments.rows import row_job
from diva.study.runs.jobs import StoredJob

SWEEP = "hill-car-ranker"
PAGE = "hill_car_ranker.md"
FRICTIONS = (0.0, 0.01, 0.02)
CONSTRAINTS = (  # (label, constraints, n_pairs, stride of the MSS states used)
    ("consecutive (999)", "consecutive", 0, 1),
    ("all, every 10th state (4,950)", "all", 0, 10),
    ("sampled 500", "sampled", 500, 1),
    ("sampled 2,000", "sampled", 2000, 1),
    ("sampled 5,000", "sampled", 5000, 1),
)
GAMMAS = (0.2, 1.0, 5.0, 20.0)
CS = (1.0, 10.0, 100.0)


@dataclasses.dataclass(frozen=True)
class Setting:
    """One cell's key: the ranker, the friction and the episodes."""

    constraints: str
    n_pairs: int
    stride: int
    gamma: float
    C: float
    friction: float
    episodes: int


def ranker_run(seed: int, constraints: str, n_pairs: int, stride: int, gamma: float,
               C: float, friction: float, episodes: int) -> dict:
    """The setting's RankSVM fitted to the neutral MSS (every `stride`-th state), its fit
    time, and its greedy policy's goals and median steps over `episodes` valley starts."""
    import time

    import diva
    from diva import tasks

    env = tasks.load("hill_car", "reach_top", {"friction": friction})
    sequences = [s[::stride] for s in diva.murphy_sequences(env, n=1, length=1000)]
    ranker = diva.RankSVM(gamma=gamma, C=C, constraints=constraints,
                          n_pairs=max(n_pairs, 1), random_state=0)
    start = time.perf_counter()
    ranker.fit(sequences)
    fit_s = time.perf_counter() - start
    s = diva.summarize(diva.evaluate(env, diva.GreedyPolicy(env, ranker), episodes=episodes,
                                     seed=seed))
    reached = round(s["success_rate"] * s["episodes"])
    return {"steps": int(s["median_steps"] or 0), "success": reached == s["episodes"],
            "reached": reached, "episodes": s["episodes"], "median_steps": s["median_steps"],
            "fit_s": fit_s}


def settings(protocol: Protocol) -> list[tuple[str, Setting]]:
    """(row label, cell key) per setting and friction, in the page's order."""
    full = protocol.name == "full"
    grid = itertools.product(CONSTRAINTS if full else CONSTRAINTS[2:3],
                             GAMMAS if full else (1.0,), CS if full else (10.0,))
    return [(label, Setting(constraints, n_pairs, stride, gamma, c, friction,
                            20 if full else 2))
            for (label, constraints, n_pairs, stride), gamma, c in grid
            for friction in (FRICTIONS if full else FRICTIONS[1:2])]


def jobs(protocol: Protocol) -> list[StoredJob]:
    """One stored row per setting and friction."""
    return [row_job("hill_car/ranker", f"{__name__}:ranker_run", cell, 0)
            for _, cell in settings(protocol)]


def render(context: Context) -> str:
    """The page from the stored rows."""
    cells = settings(context.protocol)
    found = [row["metrics"] for row in context.rows(jobs(context.protocol), SWEEP)]
    frictions = sorted({cell.friction for _, cell in cells})
    lines = []
    for k in range(0, len(cells), len(frictions)):
        label, cell = cells[k]
        row = found[k:k + len(frictions)]
        text = [f"{m['reached']}/{m['episodes']}, "
                + ("-" if m["median_steps"] is None else f"{m['median_steps']:g}")
                for m in row]
        lines.append(f"| {label} | {cell.gamma:g} | {cell.C:g} | "
                     f"{statistics.fmean(m['fit_s'] for m in row):.2f} | "
                     + " | ".join(text) + " |\n")
    return ("# Hill car: ranker settings measured\n\n"
            + context.made_by(EXPERIMENT.name) + " from its stored rows. One 1,000-state MSS "
            "from the goal with the neutral action; RankSVM on states scaled to [0, 1]; "
            f"greedy depth-1 policy; {cells[0][1].episodes} episodes from seeded valley "
            "starts (seeds from 0). Cells: goals reached / episodes, median steps of those "
            "that did; *fit s* the mean fit time over the frictions (one worker, not a "
            "timing).\n\n"
            "| constraints (pairs) | gamma | C | fit s | "
            + " | ".join(f"f = {f}" for f in frictions) + " |\n"
            + "|---|---|---|---|" + "---|" * len(frictions) + "\n" + "".join(lines))


_parts = stored_parts("hill car ranker", "hill car ranker page", SWEEP, jobs,
                      lambda context: {PAGE: render(context)})
EXPERIMENT = Experiment("hill-car-ranker", "hill car", "Which ranker settings (γ, C, pairs) "
                        "drive the hill car best?", (PAGE,), _parts, jobs)
