"""Model-free bicycle, part 5 of the decomposition: same-state pairs (Randløv's equations).

    python benchmarks/bicycle_same_state.py [--runs 6] [--steps 3000] > docs/bicycle_same_state.md

The κ-close pairs of the paper compare two *different* states' gains. Here every action is
tried from each state (held 3 control steps, with the rider's noise, or noise-free for
exact gains) and only the outcomes of one state are paired (`Qutility.fit(pairs=...)`),
so each constraint says which action is better *there*. Per row: runs balanced to
`--steps`, and the Qutility's agreement with the depth-1 hold-3 look-ahead on the same
utility (the policy the gains describe) at 200 near-upright states (θ, ω ~ U±0.02 rad,
rates ~ U±0.1 rad/s). Seeds from 9100; every row learns its utility from the same MSS.
"""

import argparse
import os
import platform
import sys
import time

import numpy as np

from diva.actions import reflected_actions
from diva.qutility import (
    Qutility,
    Transitions,
    branch_transitions,
    model_based_agreement,
    same_state_pairs,
)
from diva.study.bicycle import (
    default_variant,
    fit_qutility,
    learn,
    randlov_episode,
    start_sampler,
)
from diva.tasks.bicycle import CONTROL_SYMMETRY, SYMMETRY, action_table
from diva.tasks.randlov import RandlovBicycle

HOLD = 3
STATES = 4000
PAIRS = 20000
SEED = 9100


def branches(config, rng, n_states: int, exact: bool, along_falls: bool) -> Transitions:
    """Every action from each of `n_states` states — along random-control falls from the
    MSS start box, or drawn uniformly in that box — held `HOLD` steps (noise-free with
    `exact`); the falls themselves go on with the rider's noise (the package's
    `branch_transitions`, as `--q-pairs same-state` draws them in the box)."""
    bike = RandlovBicycle(config.actions, seed=rng.integers(2**63))
    start = start_sampler(config)

    def reset(rng):
        bike.state[:] = start(rng)

    return branch_transitions(bike, reset, n_states, hold=HOLD, step=bike.act,
                              terminated=bike.fallen, seed=rng,
                              exact=bike if exact else None, along_falls=along_falls)


def agreement(config, utility, qutility, seed: int) -> float:
    states = np.random.default_rng(seed).uniform([-0.02, -0.02, -0.1, -0.1],
                                                 [0.02, 0.02, 0.1, 0.1], (200, 4))
    sim = RandlovBicycle(config.actions, noise=0.0)
    return model_based_agreement(None, qutility, utility, states, hold=HOLD, simulator=sim,
                                 set_state=sim.set_state)


def row(label, runs, steps, exact, along_falls):
    """`along_falls` None: the package's κ-close Qutility (`--method diva-mf` with
    `--q-mirror --q-hold 3 --q-ranker fast --pairs 20000 --transitions 15000`)."""
    config = default_variant("randlov", method="diva-mf", q_mirror=True, q_hold=HOLD,
                             q_ranker="fast", steps=steps, pairs=PAIRS, transitions=15000)
    controls = np.array(list(action_table(config.actions, drive=0.0).values()))
    held, agree, lengths = 0, [], []
    for seed in range(SEED, SEED + runs):
        learned = learn(config, seed)
        if along_falls is None:
            qutility = fit_qutility(config, learned.utility, learned.rng)
        else:
            transitions = branches(config, learned.rng, STATES, exact, along_falls)
            qutility = Qutility(n_actions=len(controls), gamma=config.q_gamma,
                                C=config.q_C, ranker="fast", random_state=seed,
                                symmetry=list(SYMMETRY), action_map=reflected_actions(
                                    controls, CONTROL_SYMMETRY).tolist())
            qutility.fit(transitions, learned.utility, pairs=same_state_pairs(
                STATES, len(controls), PAIRS, np.random.default_rng(seed)))
        agree.append(agreement(config, learned.utility, qutility, seed))
        _, actions = randlov_episode(config, learned.utility, seed, qutility)
        lengths.append(len(actions))
        held += len(actions) >= steps
        print(f"{label} seed {seed}: {len(actions)} steps, agreement {agree[-1]:.3f}",
              file=sys.stderr)
    return (f"| {label} | {held}/{runs} | {np.median(lengths):g} | {np.mean(agree):.2f} "
            f"({', '.join(f'{a:.2f}' for a in agree)}) |\n")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=6)
    parser.add_argument("--steps", type=int, default=3000)
    args = parser.parse_args()
    if not 1 <= args.runs <= 100 or not 1 <= args.steps <= 30000:
        parser.error("--runs must be in [1, 100] and --steps in [1, 30000]")
    out, start = sys.stdout.write, time.perf_counter()
    argv = " ".join(sys.argv[1:])
    out("# Bicycle: same-state pairs\n\nMade by `python benchmarks/bicycle_same_state.py"
        f"{' ' + argv if argv else ''}` on {platform.machine()} with {os.cpu_count()} "
        f"cores.\n\nRandløv's equations, the Qutility mirrored (fast ranker), gains over "
        f"{HOLD} held control steps, {STATES:,} states x 5 actions, {PAIRS:,} same-state "
        f"pairs (the first row: the package's κ-close pairs instead); {args.runs} runs to "
        f"{args.steps:,} steps from seed {SEED}. The look-ahead the gains describe, with the "
        "same utilities: "
        f"`diva bicycle --model randlov --depth 1 --hold {HOLD} --runs {args.runs} "
        f"--steps {args.steps} --seed {SEED}`.\n\n"
        "| states, gains | balanced | median steps | agreement with the look-ahead "
        "(per run) |\n|---|---|---|---|\n")
    for label, exact, along_falls in (("κ-close pairs of 15,000 transitions along random-"
                                       "control falls (the package's diva-mf), observed",
                                       False, None),
                                      ("along random-control falls, observed", False, True),
                                      ("along random-control falls, exact", True, True),
                                      ("uniform in the MSS start box, observed", False, False),
                                      ("uniform in the MSS start box, exact", True, False)):
        out(row(label, args.runs, args.steps, exact, along_falls))
    out(f"\nWall time {time.perf_counter() - start:.0f} s.\n")


if __name__ == "__main__":
    main()
