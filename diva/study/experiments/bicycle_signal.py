"""Model-free DIVA on the bicycle, part 1 of the decomposition: the utility gain's signal
against the rider's noise. At near-upright states (the MSS start box), how far apart the 5
actions' gains U(s') − U(s) are (the signal the Qutility must learn) against how much one
action's gain varies with the rider's noise alone (each action applied, or held h control
steps, from the same state: K noisy draws, and the noise-free outcome the look-ahead
sees). The utility is each model's default (run seed 0); one stored row per model."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from diva.study.experiments.base import Context, Experiment, Protocol, stored_parts
from diva.study.experiments.bicycle_tables import head
from diva.study.experiments.rows import row_job
from diva.study.runs.jobs import StoredJob

SWEEP = "bicycle-signal"
PAGE = "bicycle_signal.md"
SEED = 7000
BOX = (0.05, 0.05, 0.2, 0.2)  # the MSS start box: θ, ω (rad), rates (rad/s)


@dataclasses.dataclass(frozen=True)
class Signal:
    """One model's measurement (the row's key): states, noisy draws per action, holds."""

    model: str
    states: int
    draws: int
    holds: tuple[int, ...]


FULL = (200, 20, (1, 3, 5, 10))
QUICK = (5, 3, (1, 3))


def _randlov_outcomes(state, action: int, hold: int, rng, draws: int):
    """Noise-free and `draws` noisy states after `action` held `hold` steps."""
    from diva.tasks.randlov import RandlovBicycle

    bike = RandlovBicycle(seed=int(rng.integers(2**31)))
    bike.state[:] = state
    bike.step(action, hold)
    nominal = bike.state_vector()
    noisy = []
    for _ in range(draws):
        bike.state[:] = state
        for _ in range(hold):
            bike.act(action)
        noisy.append(bike.state_vector())
    return nominal, np.array(noisy)


def _mujoco_outcomes(env, sims, state, action: int, hold: int, rng, draws: int):
    """As `_randlov_outcomes`, on the MuJoCo bicycle: `sims` are the look-ahead's nominal
    simulator and the environment's own path (the task's noise on each step)."""
    from diva.hooks import hook
    from diva.simulator import preserved

    set_state = hook(env.task, "set_state")
    nominal_sim, noisy_sim = sims
    env.task.random.seed(int(rng.integers(2**31)))
    with preserved(nominal_sim):
        set_state(env.physics, state)
        nominal_sim.step(action, hold)
        nominal = nominal_sim.state_vector()
        noisy = []
        for _ in range(draws):
            set_state(env.physics, state)
            noisy_sim.step(action, hold)
            noisy.append(noisy_sim.state_vector())
    return nominal, np.array(noisy)


def signal_run(seed: int, model: str, states: int, draws: int, holds) -> dict:
    """The gain's statistics of `model`'s default utility, per hold: the median neighbour
    gap and best-second margin of the noise-free gains, the noise's σ, and the fractions
    of same-state action pairs (one noisy draw each) ordered as their noise-free gains."""
    from diva.simulator import MuJoCoSimulator
    from diva.study.bicycle import default_variant, learn

    learned = learn(default_variant(model), 0)
    utility = learned.utility.decision_function
    sims = None if model == "randlov" else (MuJoCoSimulator.from_env(learned.task.env),
                                            MuJoCoSimulator.from_env(learned.task.env,
                                                                     through_task=True))
    rng = np.random.default_rng(seed)
    box = np.array(BOX)
    starts = rng.uniform(-box, box, size=(states, 4))
    n_actions, rows = 5, []
    for hold in holds:
        margins, gaps, noise, right, right_best = [], [], [], [], []
        for state in starts:
            base = float(utility(state[None])[0])
            nominal_gain, noisy_gain = np.empty(n_actions), np.empty((n_actions, draws))
            for a in range(n_actions):
                nominal, noisy = (_randlov_outcomes(state, a, hold, rng, draws)
                                  if model == "randlov" else
                                  _mujoco_outcomes(learned.task.env, sims, state, a, hold, rng,
                                                   draws))
                nominal_gain[a] = float(utility(nominal[None])[0]) - base
                noisy_gain[a] = utility(noisy) - base
            ranked = np.sort(nominal_gain)
            margins.append(ranked[-1] - ranked[-2])
            gaps.append(float(np.median(np.diff(ranked))))
            noise.append(float(np.mean(noisy_gain.std(axis=1))))
            # Every pair of actions at this state, one noisy draw each: ordered as the
            # noise-free gains order them?
            for a in range(n_actions):
                for b in range(a + 1, n_actions):
                    if nominal_gain[a] == nominal_gain[b]:
                        continue
                    sign = np.sign(nominal_gain[a] - nominal_gain[b])
                    agree = np.mean(np.sign(noisy_gain[a][:, None] - noisy_gain[b][None, :])
                                    == sign)
                    right.append(agree)
                    if max(nominal_gain[a], nominal_gain[b]) == ranked[-1]:
                        right_best.append(agree)
        rows.append({"hold": hold, "gap": float(np.median(gaps)),
                     "margin": float(np.median(margins)), "sigma": float(np.median(noise)),
                     "right": float(np.mean(right)), "right_best": float(np.mean(right_best))})
    return {"steps": 0, "success": True, "holds": rows}


def _size(protocol: Protocol) -> tuple:
    return FULL if protocol.name == "full" else QUICK


def jobs(protocol: Protocol) -> list[StoredJob]:
    """One stored row per model."""
    states, draws, holds = _size(protocol)
    return [row_job("bicycle/signal", f"{__name__}:signal_run",
                    Signal(model, states, draws, holds), SEED)
            for model in ("randlov", "mujoco")]


def render(context: Context) -> str:
    """The page from the stored rows."""
    from scipy.stats import norm

    states, draws, _ = _size(context.protocol)
    lines = []
    for job, row in zip(jobs(context.protocol), context.rows(jobs(context.protocol), SWEEP),
                        strict=True):
        for h in row["metrics"]["holds"]:
            margin, sigma = h["margin"], h["sigma"]
            # Draws per action so that the mean gains' difference at the median margin
            # stands two standard errors clear: n >= (2 * sqrt(2) * sigma / margin)^2.
            needed = math.ceil((2 * math.sqrt(2) * sigma / margin) ** 2) if margin > 0 else None
            lines.append(
                f"| {dict(job.params)['model']} | {h['hold']} | {h['gap']:.3g} | {margin:.3g} "
                f"| {sigma:.3g} | {margin / sigma if sigma else float('inf'):.2f} "
                f"| {h['right']:.2f} | {h['right_best']:.2f} | "
                f"{norm.cdf(margin / (math.sqrt(2) * sigma)) if sigma else 1.0:.2f} | "
                f"{needed if needed is not None else '-'} |\n")
    return (head(context, "model-free, part 1: the gain's signal against the rider's noise",
                 EXPERIMENT.name)
            + f"{states} states drawn uniformly from the MSS start box (θ, ω within ±0.05 "
            f"rad, rates within ±0.2 rad/s; seed {SEED}); at each, every one of the 5 "
            "actions applied (held h control steps of 0.01 s) noise-free, as the look-ahead "
            f"sees it, and {draws} times with the rider's noise (d ± 0.02 m per step), as the "
            "transitions record it; gain = U(s') − U(s) with each model's default utility "
            "(run seed 0).\n\n"
            "Columns: the median (over states) of the median gap between a state's "
            "neighbouring noise-free gains (sorted); the median margin between the best and "
            "the second-best action; the median (over states) of the gain's standard "
            "deviation under noise (mean over actions); margin ÷ noise; the fraction of "
            "same-state action pairs, one noisy draw each, that are ordered as their "
            "noise-free gains (all pairs, and pairs with the best action); the normal "
            "approximation Φ(margin / (√2 σ)) of the best-pair fraction; the draws per "
            "action whose mean gains would stand two standard errors apart at the median "
            "margin.\n\n"
            "| model | hold h | neighbour gap | best − second | noise σ | margin / σ | pairs "
            "ordered right | pairs with the best | Φ | draws needed |\n"
            "|---|---|---|---|---|---|---|---|---|---|\n" + "".join(lines))


_parts = stored_parts("bicycle signal", "bicycle signal page", SWEEP, jobs,
                      lambda context: {PAGE: render(context)})
EXPERIMENT = Experiment("bicycle-signal", "bicycle, model-free", "How strong is the gain's "
                        "signal against the rider's noise?", (PAGE,), _parts, jobs)
