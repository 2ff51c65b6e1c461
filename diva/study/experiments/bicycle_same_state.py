"""Model-free bicycle, part 5 of the decomposition: same-state pairs on Randløv's equations.
The κ-close pairs of the paper compare two *different* states' gains; here every action is
tried from each state (held 3 control steps, with the rider's noise, or noise-free for
exact gains) and only the outcomes of one state are paired, so each constraint says which
action is better *there*. Per row: runs balanced, and the Qutility's agreement with the
depth-1 hold-3 look-ahead on the same utility at 200 near-upright states. One stored row
per run."""

from __future__ import annotations

import dataclasses
import statistics

import numpy as np

from diva.study.experiments.base import Context, Experiment, Protocol, stored_parts
from diva.study.experiments.bicycle_diagnosis import NEAR_UPRIGHT
from diva.study.experiments.rows import row_job
from diva.study.runs.jobs import StoredJob

SWEEP = "bicycle-same-state"
PAGE = "bicycle_same_state.md"
HOLD, STATES, PAIRS, SEED = 3, 4000, 20000, 9100
# (label, exact gains, where the states are: along falls, in the box, None: κ-close pairs)
ROWS = (("κ-close pairs of 15,000 transitions along random-control falls (the package's "
         "diva-mf), observed", False, None),
        ("along random-control falls, observed", False, True),
        ("along random-control falls, exact", True, True),
        ("uniform in the MSS start box, observed", False, False),
        ("uniform in the MSS start box, exact", True, False))


@dataclasses.dataclass(frozen=True)
class SameState:
    """A row's key: its gains and states, the balance target, the branched states."""

    exact: bool
    along_falls: bool | None
    steps: int
    states: int


def _config(steps: int):
    from diva.study.bicycle import default_variant

    return default_variant("randlov", method="diva-mf", q_mirror=True, q_hold=HOLD,
                           q_ranker="fast", steps=steps, pairs=PAIRS, transitions=15000)


def same_state_run(seed: int, exact: bool, along_falls: bool | None, steps: int,
                   states: int) -> dict:
    """Run `seed`: its utility, a Qutility from same-state pairs (or, `along_falls` None,
    the package's κ-close one), its agreement with the look-ahead and its episode."""
    from diva.actions import reflected_actions
    from diva.qutility import Qutility, branch_transitions, model_based_agreement, same_state_pairs
    from diva.study.bicycle import fit_qutility, learn, randlov_episode, start_sampler
    from diva.tasks.bicycle import CONTROL_SYMMETRY, SYMMETRY, control_table
    from diva.tasks.randlov import RandlovBicycle

    config = _config(steps)
    controls = np.array(list(control_table(config.actions, drive=0.0).values()))
    learned = learn(config, seed)
    if along_falls is None:
        qutility = fit_qutility(config, learned.utility, learned.task.rng)
    else:
        rng = learned.task.rng
        bike = RandlovBicycle(config.actions, seed=rng.integers(2**63))
        start = start_sampler(config)

        def reset(rng):
            bike.state[:] = start(rng)

        transitions = branch_transitions(bike, reset, states, hold=HOLD, step=bike.act,
                                         terminated=bike.fallen, seed=rng,
                                         exact=bike if exact else None,
                                         along_falls=along_falls)
        qutility = Qutility(n_actions=len(controls), gamma=config.q_gamma, C=config.q_C,
                            ranker="fast", random_state=seed, symmetry=list(SYMMETRY),
                            action_map=reflected_actions(controls, CONTROL_SYMMETRY).tolist())
        qutility.fit(transitions, learned.utility, pairs=same_state_pairs(
            states, len(controls), PAIRS, np.random.default_rng(seed)))
    probe = np.random.default_rng(seed).uniform(*NEAR_UPRIGHT, (200, 4))
    sim = RandlovBicycle(config.actions, noise=0.0)
    agree = model_based_agreement(None, qutility, learned.utility, probe, hold=HOLD,
                                  simulator=sim, set_state=sim.set_state)
    _, actions = randlov_episode(config, learned.utility, seed, qutility)
    return {"steps": len(actions), "success": len(actions) >= steps,
            "agreement": float(agree)}


def _sizes(protocol: Protocol) -> tuple[int, int, int, int]:
    """(runs, steps, branched states, rows) under `protocol`."""
    return (6, 3000, STATES, len(ROWS)) if protocol.name == "full" else (1, 50, 200, 2)


def keys(protocol: Protocol) -> list[tuple[str, SameState]]:
    """(label, key) of each row."""
    _, steps, states, rows = _sizes(protocol)
    return [(label, SameState(exact, along, steps, states))
            for label, exact, along in ROWS[:rows]]


def _row_jobs(key: SameState, runs: int) -> list[StoredJob]:
    return [row_job("bicycle/same-state", f"{__name__}:same_state_run", key, SEED + k)
            for k in range(runs)]


def jobs(protocol: Protocol) -> list[StoredJob]:
    """One stored row per run."""
    runs = _sizes(protocol)[0]
    return [job for _, key in keys(protocol) for job in _row_jobs(key, runs)]


def render(context: Context) -> str:
    """The page from the stored rows."""
    runs, steps, states, _ = _sizes(context.protocol)
    lines = []
    for label, key in keys(context.protocol):
        found = [r["metrics"] for r in context.rows(_row_jobs(key, runs), SWEEP)]
        agree = [m["agreement"] for m in found]
        lines.append(f"| {label} | {sum(m['success'] for m in found)}/{runs} | "
                     f"{statistics.median(m['steps'] for m in found):g} | "
                     f"{np.mean(agree):.2f} ({', '.join(f'{a:.2f}' for a in agree)}) |\n")
    return ("# Bicycle: same-state pairs\n\n"
            + context.made_by(EXPERIMENT.name) + " from its stored rows.\n\n"
            "Randløv's equations, the Qutility mirrored (fast ranker), gains over "
            f"{HOLD} held control steps, {states:,} states x 5 actions, {PAIRS:,} same-state "
            f"pairs (the first row: the package's κ-close pairs instead); {runs} runs to "
            f"{steps:,} steps from seed {SEED}. The look-ahead the gains describe, with the "
            f"same utilities: `diva bicycle --model randlov --depth 1 --hold {HOLD} --runs "
            f"{runs} --steps {steps} --seed {SEED}`.\n\n"
            "| states, gains | balanced | median steps | agreement with the look-ahead "
            "(per run) |\n|---|---|---|---|\n" + "".join(lines))


_parts = stored_parts("bicycle same-state", "bicycle same-state page", SWEEP, jobs,
                      lambda context: {PAGE: render(context)})
EXPERIMENT = Experiment("bicycle-same-state", "bicycle, model-free", "Do same-state pairs "
                        "teach the Qutility the look-ahead's choice?", (PAGE,), _parts, jobs)
