"""Proposition 2 on near-upright bicycle states: how often the Qutility's choice,
argmax_a Q_U(s, a), is the model-based look-ahead's with the same utility (the model's
default depth and hold). One stored row per model, Qutility and learned utility."""

from __future__ import annotations

import dataclasses

import numpy as np

from diva.study.experiments.base import Context, Experiment, Protocol, stored_parts
from diva.study.experiments.bicycle_diagnosis import NEAR_UPRIGHT
from diva.study.experiments.bicycle_model_free import MODEL_FREE_ROWS
from diva.study.experiments.bicycle_tables import head
from diva.study.experiments.rows import row_job, stored_config
from diva.study.runs.jobs import StoredJob

SWEEP = "bicycle-agreement"
PAGE = "bicycle_agreement.md"
SEED = 4000
# Per model: the paper's Qutility and the best of docs/bicycle_model_free.md (its rows'
# settings, shorter labels).
SETTINGS = {
    "randlov": (("the paper's", MODEL_FREE_ROWS["randlov"][0][1]),
                ("mirrored, held 3, 20,000 pairs (fast)", MODEL_FREE_ROWS["randlov"][2][1])),
    "mujoco": (("the paper's", MODEL_FREE_ROWS["mujoco"][0][1]),
               ("on (ω, ω̇), mirrored, held 5 (fast)", MODEL_FREE_ROWS["mujoco"][1][1])),
}


@dataclasses.dataclass(frozen=True)
class Sizes:
    """How much of the page a protocol runs."""

    runs: int  # learned utilities per row
    states: int  # near-upright states per utility
    settings: int = 2  # per model, the first of SETTINGS


FULL = Sizes(2, 200)
QUICK = Sizes(1, 10, 1)


def sizes(protocol: Protocol) -> Sizes:
    """The page's sizes under `protocol`."""
    return FULL if protocol.name == "full" else QUICK


def agreement_run(seed: int, states: int, **fields) -> dict:
    """Run `seed`'s utility and Qutility of the config `fields` (as `diva bicycle` learns
    them): the fraction of `states` near-upright states where the Qutility's choice is the
    look-ahead's, and how often the Qutility picks each action there."""
    from diva.qutility import model_based_agreement
    from diva.study.bicycle import BicycleConfig, fit_qutility, learn
    from diva.tasks.randlov import RandlovBicycle

    config = stored_config(BicycleConfig, fields)
    learned = learn(config, seed)
    done = learned.task
    qutility = fit_qutility(config, learned.utility, done.rng, done.env, done.world)
    probe = np.random.default_rng(seed).uniform(*NEAR_UPRIGHT, (states, 4))
    if config.model == "mujoco":
        learned.task.env.reset()
        sim = set_state = None  # the look-ahead on the env's own physics
    else:
        sim = RandlovBicycle(config.actions, noise=0.0)
        set_state = sim.set_state
    same = model_based_agreement(learned.task.env, qutility, learned.utility, probe,
                                 depth=config.depth, hold=config.hold, simulator=sim,
                                 set_state=set_state)
    counts = np.bincount(qutility.best_actions(probe), minlength=5)
    return {"steps": 0, "success": False, "agreement": float(same),
            "actions": [int(c) for c in counts]}


def configs(size: Sizes) -> list[tuple[str, str, object]]:
    """(model, label, config) of each row."""
    from diva.study.bicycle import default_variant

    return [(model, label, default_variant(model, method="diva-mf", **change))
            for model, rows in SETTINGS.items() for label, change in rows[:size.settings]]


def row_jobs(config, size: Sizes) -> list[StoredJob]:
    """The rows of one Qutility's utilities."""
    return [row_job("bicycle/agreement", f"{__name__}:agreement_run", config, SEED + k,
                    extra=(("states", size.states),)) for k in range(size.runs)]


def jobs(protocol: Protocol) -> list[StoredJob]:
    """Every stored row of the page."""
    size = sizes(protocol)
    return [job for _, _, config in configs(size) for job in row_jobs(config, size)]


def render(context: Context) -> str:
    """The page from the stored rows."""
    size = sizes(context.protocol)
    lines = []
    for model, label, config in configs(size):
        found = [r["metrics"] for r in context.rows(row_jobs(config, size), SWEEP)]
        agree = [m["agreement"] for m in found]
        counts = np.sum([m["actions"] for m in found], axis=0)
        each = ", ".join(f"{x:.2f}" for x in agree)
        lines.append(f"| {model} | {label} | {np.mean(agree):.2f} ({each}) | "
                     f"{', '.join(map(str, counts))} |\n")
    return (head(context, "agreement", EXPERIMENT.name)
            + f"Proposition 2, empirically: the fraction of {size.states} near-upright "
            "states (θ, ω ~ U±0.02 rad, rates ~ U±0.1 rad/s) where the Qutility's choice "
            "equals the model-based look-ahead's (the model's default depth and hold, the "
            "same utility), and the actions the Qutility picks there; seeds "
            f"{SEED}–{SEED + size.runs - 1}.\n\n"
            "| model | Qutility | agreement | actions chosen (nothing, steer L, steer R, "
            "lean L, lean R) |\n|---|---|---|---|\n" + "".join(lines))


_parts = stored_parts("bicycle agreement", "bicycle agreement page", SWEEP, jobs,
                      lambda context: {PAGE: render(context)})
EXPERIMENT = Experiment("bicycle-agreement", "bicycle, model-free", "How often does the "
                        "Qutility choose what the look-ahead chooses (Proposition 2)?",
                        (PAGE,), _parts, jobs)
