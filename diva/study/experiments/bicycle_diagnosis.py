"""Why the 4-D utility fails on the MuJoCo bicycle and the (ω, ω̇) one does not: per learned
utility, how much of the look-ahead leaves' spread in U the handlebar terms and the tilt
terms carry, and which tilt rate U prefers while leaning; beside it, how often that
utility balances. One stored row per utility (`diagnosis_run`) and per balance run."""

from __future__ import annotations

import dataclasses
import statistics

import numpy as np

from diva.study.experiments.base import Context, Experiment, Protocol, stored_parts
from diva.study.experiments.bicycle_tables import head
from diva.study.experiments.rows import bicycle_job, row_job, stored_config
from diva.study.runs.jobs import StoredJob

SWEEP = "bicycle-diagnosis"
PAGE = "bicycle_diagnosis.md"
SEED = 5000
INPUTS = (("4-D", None), ("(ω, ω̇)", ("tilt", "tilt_rate")))
# The near-upright states the utilities are probed at: θ, ω ~ U±0.02 rad, rates ~ U±0.1.
NEAR_UPRIGHT = (np.array([-0.02, -0.02, -0.1, -0.1]), np.array([0.02, 0.02, 0.1, 0.1]))
PROBE_TILT = 0.02  # rad: the lean at which U's preferred tilt rate is read


@dataclasses.dataclass(frozen=True)
class Sizes:
    """How much of the page a protocol runs."""

    runs: int  # utilities per input
    steps: int  # each utility's balance run
    states: int  # probed per utility


FULL = Sizes(10, 5000, 200)
QUICK = Sizes(1, 200, 10)


def sizes(protocol: Protocol) -> Sizes:
    """The page's sizes under `protocol`."""
    return FULL if protocol.name == "full" else QUICK


def leaf_spread(learned, rng: np.random.Generator, n_states: int) -> tuple[float, float]:
    """The medians, over `n_states` near-upright states, of the range of U over the five
    depth-1, hold-5 look-ahead leaves when only the handlebar components (θ, θ̇) of the
    leaves vary, and when only the tilt ones (ω, ω̇) do, each as a fraction of the full
    range (the other components held at the root's)."""
    from diva.lookahead import LookAhead
    from diva.simulator import MuJoCoSimulator

    env = learned.task.env
    lookahead = LookAhead(MuJoCoSimulator.from_env(env), learned.utility, depth=1, hold=5)
    u = learned.utility.decision_function
    ratios_h, ratios_t = [], []
    env.reset()
    for _ in range(n_states):
        state = rng.uniform(*NEAR_UPRIGHT)
        env.task.set_state(env.physics, state)
        leaves = lookahead.leaf_states().copy()
        full = np.ptp(u(leaves))
        if full <= 0:
            continue
        only_h, only_t = (np.repeat(state[None], len(leaves), 0) for _ in range(2))
        only_h[:, [0, 2]] = leaves[:, [0, 2]]
        only_t[:, [1, 3]] = leaves[:, [1, 3]]
        ratios_h.append(np.ptp(u(only_h)) / full)
        ratios_t.append(np.ptp(u(only_t)) / full)
    return float(np.median(ratios_h)), float(np.median(ratios_t))


def diagnosis_run(seed: int, states: int, **fields) -> dict:
    """One learned utility of the config `fields` (run `seed`'s, as `diva bicycle` learns
    it): its leaf spreads and whether its best tilt rate at a +0.02 rad lean is negative
    (against the lean: what recovers)."""
    from diva.study.bicycle import BicycleConfig, learn

    learned = learn(stored_config(BicycleConfig, fields), seed)
    handle, tilt = leaf_spread(learned, np.random.default_rng(seed), states)
    rates = np.linspace(-0.5, 0.5, 201)
    probe = np.stack([np.zeros_like(rates), np.full_like(rates, PROBE_TILT),
                      np.zeros_like(rates), rates], axis=1)
    best = float(rates[np.argmax(learned.utility.decision_function(probe))])
    return {"steps": 0, "success": best < 0, "handlebar_spread": handle,
            "tilt_spread": tilt, "best_tilt_rate": best}


def configs(size: Sizes) -> list[tuple[str, object]]:
    """(label, the MuJoCo default with that utility input) of each row."""
    from diva.study.bicycle import default_variant

    return [(label, default_variant("mujoco", features=features, steps=size.steps))
            for label, features in INPUTS]


def diagnosis_jobs(config, size: Sizes) -> list[StoredJob]:
    """The rows of one input's utilities."""
    return [row_job("bicycle/diagnosis", f"{__name__}:diagnosis_run", config, SEED + k,
                    extra=(("states", size.states),)) for k in range(size.runs)]


def balance_jobs(config, size: Sizes) -> list[StoredJob]:
    """The balance runs of one input's utilities (`diva bicycle`, the same seeds)."""
    return [bicycle_job(config, SEED + k) for k in range(size.runs)]


def jobs(protocol: Protocol) -> list[StoredJob]:
    """Every stored row of the page."""
    size = sizes(protocol)
    return [job for _, config in configs(size)
            for job in diagnosis_jobs(config, size) + balance_jobs(config, size)]


def _spread(values: list[float], median: str = "median; ") -> str:
    return f"{statistics.median(values):.2f} ({median}{min(values):.2f}–{max(values):.2f})"


def render(context: Context) -> str:
    """The page from the stored rows."""
    size = sizes(context.protocol)
    lines = []
    for label, config in configs(size):
        probes = [r["metrics"] for r in context.rows(diagnosis_jobs(config, size), SWEEP)]
        runs = [r["metrics"] for r in context.rows(balance_jobs(config, size), SWEEP)]
        lines.append(f"| {label} | {_spread([p['handlebar_spread'] for p in probes])} | "
                     f"{_spread([p['tilt_spread'] for p in probes], '')} | "
                     f"{sum(p['success'] for p in probes)}/{size.runs} | "
                     f"{sum(r['success'] for r in runs)}/{size.runs} |\n")
    return (head(context, "diagnosis", EXPERIMENT.name)
            + f"Why the 4-D utility fails on MuJoCo and the (ω, ω̇) one does not, measured "
            f"on {size.runs} learned utilities each (seeds from {SEED}), at {size.states} "
            "near-upright states (θ, ω ~ U±0.02 rad, rates ~ U±0.1 rad/s). *Leaf spread*: "
            "the range of U over the five depth-1, hold-5 look-ahead leaves when only some "
            "components of the leaves vary (the others held at the root's), as a fraction "
            "of the full spread. *Best ω̇*: the sign of argmax over ω̇ of U(0, ω, 0, ω̇) at "
            "ω = +0.02 rad; − (against the lean) is what recovers, + keeps falling.\n\n"
            "| utility input | spread, handlebar terms only | spread, tilt terms only | "
            "runs whose best ω̇ at ω = +0.02 is − | balanced "
            f"{size.steps:,} steps |\n|---|---|---|---|---|\n" + "".join(lines))


_parts = stored_parts("bicycle diagnosis", "bicycle diagnosis page", SWEEP, jobs,
                      lambda context: {PAGE: render(context)})
EXPERIMENT = Experiment("bicycle-diagnosis", "bicycle", "Why does the 4-D utility fail on "
                        "MuJoCo where (ω, ω̇) does not?", (PAGE,), _parts, jobs)
