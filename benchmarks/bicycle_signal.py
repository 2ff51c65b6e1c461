"""Model-free DIVA on the bicycle, part 1: the utility gain's signal against the rider's noise.

    python benchmarks/bicycle_signal.py > docs/bicycle_signal.md

A pair of transitions is labelled by the sign of the difference of their utility gains
``U(s') - U(s)``. At near-upright states (the MSS start box), this measures how far apart
the 5 actions' gains are (the signal the Qutility must learn) against how much one
action's gain varies with the rider's noise alone (each action applied, or held h control
steps, from the same state: K noisy draws, and the noise-free outcome the look-ahead
sees). The utility is each model's default variant (run seed 0).
"""

from __future__ import annotations

import math
import platform
import sys
import time

import numpy as np
from scipy.stats import norm

from diva.hooks import hook
from diva.simulator import MuJoCoSimulator, preserved
from diva.study.bicycle import default_variant, learn
from diva.tasks.randlov import RandlovBicycle

STATES, DRAWS, HOLDS, SEED = 200, 20, (1, 3, 5, 10), 7000
BOX = np.array([0.05, 0.05, 0.2, 0.2])  # the MSS start box: θ, ω (rad), rates (rad/s)


def randlov_outcomes(state, action: int, hold: int, rng, draws: int):
    """Noise-free and `draws` noisy states after `action` held `hold` steps."""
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


def mujoco_outcomes(env, sims, state, action: int, hold: int, rng, draws: int):
    """As `randlov_outcomes`, on the MuJoCo bicycle: `sims` are the look-ahead's nominal
    simulator and the environment's own path (the task's noise on each step)."""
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


def measure(model: str, out) -> None:
    config = default_variant(model)
    learned = learn(config, 0)
    utility = learned.utility.decision_function
    sims = None if model == "randlov" else (MuJoCoSimulator.from_env(learned.env),
                                            MuJoCoSimulator.from_env(learned.env,
                                                                     through_task=True))
    rng = np.random.default_rng(SEED)
    starts = rng.uniform(-BOX, BOX, size=(STATES, 4))
    n_actions = 5
    for hold in HOLDS:
        margins, gaps, noise, right, right_best = [], [], [], [], []
        for state in starts:
            base = float(utility(state[None])[0])
            nominal_gain, noisy_gain = np.empty(n_actions), np.empty((n_actions, DRAWS))
            for a in range(n_actions):
                if model == "randlov":
                    nominal, noisy = randlov_outcomes(state, a, hold, rng, DRAWS)
                else:
                    nominal, noisy = mujoco_outcomes(learned.env, sims, state, a, hold, rng,
                                                     DRAWS)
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
        margin, sigma = float(np.median(margins)), float(np.median(noise))
        # Draws per action so that the mean gains' difference at the median margin stands
        # two standard errors clear: n >= (2 * sqrt(2) * sigma / margin)^2.
        needed = math.ceil((2 * math.sqrt(2) * sigma / margin) ** 2) if margin > 0 else None
        out(f"| {model} | {hold} | {np.median(gaps):.3g} "
            f"| {margin:.3g} | {sigma:.3g} | {margin / sigma if sigma else float('inf'):.2f} "
            f"| {np.mean(right):.2f} | {np.mean(right_best):.2f} | "
            f"{norm.cdf(margin / (math.sqrt(2) * sigma)) if sigma else 1.0:.2f} | "
            f"{needed if needed is not None else '-'} |\n")
        print(f"{model} hold {hold}: margin {margin:.3g}, noise {sigma:.3g}", file=sys.stderr)


def main() -> None:
    out = sys.stdout.write
    start = time.perf_counter()
    out("# Bicycle, model-free, part 1: the gain's signal against the rider's noise\n\n"
        "Made by `python benchmarks/bicycle_signal.py > docs/bicycle_signal.md` "
        f"({platform.machine()}). {STATES} states drawn uniformly from the MSS start box "
        f"(θ, ω within ±0.05 rad, rates within ±0.2 rad/s; seed {SEED}); at each, every one "
        f"of the 5 actions applied (held h control steps of 0.01 s) noise-free, as the "
        f"look-ahead sees it, and {DRAWS} times with the rider's noise (d ± 0.02 m per "
        "step), as the transitions record it; gain = U(s') − U(s) with each model's "
        "default utility (run seed 0).\n\n"
        "Columns: the median (over states) of the median gap between a state's "
        "neighbouring noise-free gains (sorted); the median margin between the best and "
        "the second-best action; the median (over states) of the gain's standard "
        "deviation under noise (mean over actions); margin ÷ noise; the fraction of same-"
        "state action pairs, one noisy draw each, that are ordered as their noise-free "
        "gains (all pairs, and pairs with the best action); the normal approximation "
        "Φ(margin / (√2 σ)) of the best-pair fraction; the draws per action whose mean "
        "gains would stand two standard errors apart at the median margin.\n\n"
        "| model | hold h | neighbour gap | best − second | noise σ | margin / σ | pairs "
        "ordered right | pairs with the best | Φ | draws needed |\n"
        "|---|---|---|---|---|---|---|---|---|---|\n")
    for model in ("randlov", "mujoco"):
        measure(model, out)
    out(f"\nWall time {time.perf_counter() - start:.0f} s.\n")


if __name__ == "__main__":
    main()
