"""Fig. 1 of the paper, recomputed end to end (used by `diva report --figures`)."""

from pathlib import Path

import numpy as np

from diva.baselines import SarsaConfig, SarsaLambda
from diva.qutility import Qutility, sample_transitions
from diva.study.hill_car import HillCarConfig, learn_hill_car_utility, make_hill_car


def hill_car_figure(out, friction: float = 0.01, seed: int = 0,
                    shape=(60, 90)) -> Path:
    """Fig. 1: learns DIVA, model-free DIVA and SARSA at `friction`, draws the six panels."""
    from diva.viz import figures
    from diva.viz.recording import PhaseGrid, decision_map

    config = HillCarConfig(friction=friction, seed=seed)
    env = make_hill_car(config)
    ranker, sequences = learn_hill_car_utility(env, config)
    low, high = env.task.state_bounds()
    grid = PhaseGrid(low, [env.task.goal_position, high[1]], shape)
    names = list(env.task.actions)
    sarsa = SarsaLambda(env, SarsaConfig(), seed=seed).train()
    q = Qutility(n_actions=len(names), n_pairs=config.pairs, kappa=config.kappa,
                 gamma=config.q_gamma, C=config.q_C, random_state=seed)
    q.fit(sample_transitions(env, config.transitions, seed=seed), ranker)
    sarsa_q = np.array([sarsa.q_values(s) for s in grid.states])
    panels = {
        "mss": sequences,
        "utility": ranker.decision_function(grid.states).reshape(grid.rows, grid.cols),
        "sarsa_value": sarsa_q.max(axis=1).reshape(grid.rows, grid.cols),
        "diva_actions": decision_map(env, ranker, grid),
        "sarsa_actions": sarsa_q.argmax(axis=1).reshape(grid.rows, grid.cols),
        "q_actions": q.best_actions(grid.states).reshape(grid.rows, grid.cols),
    }
    extent = (grid.low[0], grid.high[0], grid.low[1], grid.high[1])
    return figures.hill_car_panels(panels, extent, names,
                                   Path(out) / f"fig1_hill_car_f{friction:g}.png")
