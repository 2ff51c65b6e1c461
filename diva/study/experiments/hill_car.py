"""Model-based DIVA on the hill car against friction, with the default settings: one
stored row per friction (`diva hill-car --friction F --episodes 20 --seed 0`: one utility
from the paper's MSS, the greedy depth-1 policy, 20 seeded valley starts)."""

from __future__ import annotations

from diva.study.experiments.base import Context, Experiment, Protocol, stored_parts
from diva.study.experiments.rows import row_job
from diva.study.runs.jobs import StoredJob

SWEEP = "hill-car"
PAGE = "hill_car_results.md"
FRICTIONS = (0.0, 0.005, 0.01, 0.015, 0.02, 0.025, 0.03)


def configs(protocol: Protocol) -> list:
    """The `HillCarConfig` of each row (the quick protocol: 2 frictions, 2 episodes)."""
    from diva.study.hill_car import HillCarConfig

    full = protocol.name == "full"
    return [HillCarConfig(friction=f, episodes=20 if full else 2, seed=0)
            for f in (FRICTIONS if full else FRICTIONS[2:5:2])]


def jobs(protocol: Protocol) -> list[StoredJob]:
    """One stored row per friction."""
    return [row_job("hill_car/reach_top", "hill_car_row", c, c.seed)
            for c in configs(protocol)]


def render(context: Context) -> str:
    """The page from the stored rows."""
    from diva.study.hill_car import HillCarConfig

    defaults = HillCarConfig()
    found = context.rows(jobs(context.protocol), SWEEP)
    lines = []
    for config, row in zip(configs(context.protocol), found, strict=True):
        m = row["metrics"]
        median = "-" if m["median_steps"] is None else f"{m['median_steps']:g}"
        mean = "-" if m["mean_steps"] is None else f"{m['mean_steps']:.1f}"
        lines.append(f"| {config.friction} | {m['reached']}/{m['episodes']} | {median} | "
                     f"{mean} | {m['support_vectors']} | {m['learn_s']:.2f} | "
                     f"{m['evaluate_s']:.2f} |\n")
    episodes = configs(context.protocol)[0].episodes
    return ("# Model-based DIVA on the hill car\n\n"
            + context.made_by(EXPERIMENT.name) + " from its stored rows; each row is `diva "
            f"hill-car --friction F --episodes {episodes} --seed 0`. Defaults: one "
            f"{defaults.mss_length}-state MSS from the goal with the neutral action, RankSVM "
            f"gamma {defaults.gamma}, C {defaults.C}, {defaults.n_pairs} sampled "
            "earlier-later pairs, greedy depth-1 look-ahead; time limit 1,000 control "
            "steps. *learn s* and *evaluate s* are the run's own wall clock (one worker; "
            "not a timing).\n\n"
            "| friction | reached the goal | median steps | mean steps | support states | "
            "learn s | evaluate s |\n|---|---|---|---|---|---|---|\n" + "".join(lines))


_parts = stored_parts("hill car", "hill car page", SWEEP, jobs,
                      lambda context: {PAGE: render(context)})
EXPERIMENT = Experiment("hill-car", "hill car", "How often does model-based DIVA reach the "
                        "top, per friction?", (PAGE,), _parts, jobs)
