"""Why model-free DIVA fails on the bicycle, first look: on Randløv's equations, with the
default variant's utility (run seed 0), over states near upright (the MSS start box
scaled by 0.3), how often argmax_a Q_U(s, a) is the model-based depth-2 choice, and how
often each policy picks each action. One stored row."""

from __future__ import annotations

import dataclasses

import numpy as np

from diva.study.experiments.base import Context, Experiment, Protocol, stored_parts
from diva.study.experiments.rows import row_job
from diva.study.runs.jobs import StoredJob

SWEEP = "bicycle-qutility"
PAGE = "bicycle_qutility.md"
# The Qutilities compared: (pairs, κ, γ).
SETTINGS = ((5000, 0.01, 10.0), (2000, 0.01, 1.0), (2000, 0.05, 10.0))


@dataclasses.dataclass(frozen=True)
class Probe:
    """The row's key: the states probed and the Qutilities' settings."""

    states: int
    settings: tuple[tuple[int, float, float], ...]


def qutility_run(seed: int, states: int, settings) -> dict:
    """The model-based depth-2 choices at `states` near-upright states and, per Qutility
    setting (pairs, κ, γ), its choices' agreement with them and its action counts."""
    from diva.lookahead import LookAhead
    from diva.ranking import RankSVM
    from diva.study.bicycle import default_variant, fit_qutility, sample_sequences, start_sampler
    from diva.tasks.randlov import RandlovBicycle

    base = default_variant(model="randlov", method="diva-mf")
    rng = np.random.default_rng(seed)
    ranker = RankSVM(gamma=base.gamma, C=base.C, constraints=base.constraints,
                     symmetry=RandlovBicycle.symmetry).fit(sample_sequences(base, rng))
    planner = RandlovBicycle(noise=0.0)
    lookahead = LookAhead(planner, ranker, depth=base.depth)
    start = start_sampler(base)
    probe = np.array([0.3 * start(rng) for _ in range(states)])
    model_based = []
    for state in probe:
        planner.state[:] = state
        model_based.append(lookahead.best_action())
    model_based = np.array(model_based)
    n = len(planner.action_names)
    rows = []
    for pairs, kappa, q_gamma in settings:
        config = default_variant(model="randlov", method="diva-mf", pairs=pairs,
                                 kappa=kappa, q_gamma=q_gamma)
        chosen = fit_qutility(config, ranker, np.random.default_rng(seed + 1)).best_actions(
            probe)
        rows.append({"agreement": float(np.mean(chosen == model_based)),
                     "counts": np.bincount(chosen, minlength=n).tolist()})
    return {"steps": 0, "success": True, "actions": list(planner.action_names),
            "model_based": np.bincount(model_based, minlength=n).tolist(), "qutility": rows}


def jobs(protocol: Protocol) -> list[StoredJob]:
    """The page's one stored row (the quick protocol: 10 states, one Qutility)."""
    probe = (Probe(200, SETTINGS) if protocol.name == "full" else Probe(10, SETTINGS[:1]))
    return [row_job("bicycle/qutility", f"{__name__}:qutility_run", probe, 0)]


def render(context: Context) -> str:
    """The page from the stored row."""
    (job,) = jobs(context.protocol)
    (row,) = context.rows([job], SWEEP)
    m = row["metrics"]
    lines = [f"| model-based depth 2 | 100 % | {' | '.join(map(str, m['model_based']))} |\n"]
    for (pairs, kappa, q_gamma), q in zip(dict(job.params)["settings"], m["qutility"],
                                          strict=True):
        lines.append(f"| Qutility: {pairs} pairs, κ {kappa}, γ {q_gamma} | "
                     f"{100 * q['agreement']:.0f} % | {' | '.join(map(str, q['counts']))} |\n")
    return ("# Bicycle: the Qutility against the model-based choice (Randløv's model)\n\n"
            + context.made_by(EXPERIMENT.name) + " from its stored row: "
            f"{dict(job.params)['states']} states near upright (the MSS start box scaled by "
            "0.3), the default variant's utility (run seed 0).\n\n"
            "| policy | agreement with model-based | " + " | ".join(m["actions"]) + " |\n"
            "|---|---|" + "---|" * len(m["actions"]) + "\n" + "".join(lines))


_parts = stored_parts("bicycle qutility", "bicycle qutility page", SWEEP, jobs,
                      lambda context: {PAGE: render(context)})
EXPERIMENT = Experiment("bicycle-qutility", "bicycle, model-free", "Where does the "
                        "Qutility's choice differ from the model-based one?", (PAGE,), _parts,
                        jobs)
