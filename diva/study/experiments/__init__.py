"""The study's experiments, one module per chapter, each an `Experiment`: its name, the
question it answers, the pages it writes, its stored rows and the parts that run them and
render the pages from the store (`diva reproduce --experiment NAME`; ``--list`` names them).

- `fig1`: the hill car's fields and decision maps (the paper's Fig. 1);
- `hill_car`: model-based DIVA on the hill car per friction, the default settings;
- `hill_car_ranker`: the hill car's ranker settings (constraints, γ, C) measured;
- `oracle`: the hill car's optimal-control oracle, its convergence and what it measures;
- `friction`: the friction sweep and its tables (the paper's Fig. 2);
- `rank_iteration`: rank policy iteration on the hill car (against the oracle), the
  bicycle and the suite;
- `model_free`: model-free DIVA beside model-based on both tasks, Proposition 2 checked;
- `bicycle`: the bicycle table;
- `bicycle_default`: the MuJoCo default from upright and tilted, and its cheaper variants;
- `bicycle_ablation`: one change to the MuJoCo default per row;
- `bicycle_visibility`: the paper's MSS labels and what the look-ahead sees of them;
- `bicycle_diagnosis`: why the 4-D utility fails on MuJoCo (its look-ahead leaves);
- `bicycle_qutility`: the Qutility's choices against the look-ahead's (Randløv);
- `bicycle_signal`: the utility gain's signal against the rider's noise;
- `bicycle_model_free`: model-free DIVA's screens (labels, function class, data);
- `bicycle_same_state`: same-state pairs on Randløv's equations (the decomposition's part 5);
- `bicycle_agreement`: Proposition 2, the Qutility's choice against the look-ahead's;
- `bicycle_mf_goal`: model-free DIVA from same-state pairs at the goal's length;
- `bicycle_results`: the paper's recipe and the default variant (100 runs), the data
  they need, and the bicycle figures;
- `bicycle_search`: the staged search for a variant that balances;
- `bicycle_fidelity`: the passive MuJoCo bicycle's self-stable speeds;
- `suite_paper`: the paper's recipes on the suite (the earlier default) and its screens;
- `suite_default`: the screen that chose the suite default, on selection seeds;
- `suite_tasks`: the suite default on ten tasks beside its yardsticks, and the reward
  planner's horizons;
- `planning`: the sampling planner beside the greedy look-ahead, and standing up;
- `drex`: DIVA beside the D-REX baseline on the hill car, the bicycle and the suite;
- `index`: ``docs/index.md``, every page of the documentation with its question;
- `base`: `Experiment`, `Context`, the protocols (`FULL`, `QUICK`), `stored_parts`;
- `rows`: the stored rows the experiments share (one run of a study config);
- `bicycle_tables`: the bicycle pages' head and run table;
- `pages`: the catalogue of the pages no experiment writes yet.
"""

from diva.errors import InvalidInputError
from diva.study.experiments import (
    bicycle,
    bicycle_ablation,
    bicycle_agreement,
    bicycle_default,
    bicycle_diagnosis,
    bicycle_fidelity,
    bicycle_mf_goal,
    bicycle_model_free,
    bicycle_qutility,
    bicycle_results,
    bicycle_same_state,
    bicycle_search,
    bicycle_signal,
    bicycle_visibility,
    drex,
    fig1,
    friction,
    hill_car,
    hill_car_ranker,
    index,
    model_free,
    oracle,
    planning,
    rank_iteration,
    suite_default,
    suite_paper,
    suite_tasks,
)
from diva.study.experiments.base import FULL, QUICK, Context, Experiment, Protocol

__all__ = ["EXPERIMENTS", "FULL", "QUICK", "Context", "Experiment", "Protocol", "find"]

# In the order `diva reproduce` runs them.
EXPERIMENTS: dict[str, Experiment] = {
    module.EXPERIMENT.name: module.EXPERIMENT
    for module in (fig1, hill_car, hill_car_ranker, oracle, friction, model_free,
                   rank_iteration, bicycle,
                   bicycle_default, bicycle_ablation, bicycle_visibility, bicycle_diagnosis,
                   bicycle_qutility, bicycle_signal, bicycle_model_free, bicycle_same_state,
                   bicycle_agreement, bicycle_mf_goal, bicycle_results, bicycle_search,
                   bicycle_fidelity, suite_paper, suite_default, suite_tasks, planning,
                   drex, index)}


def find(name: str) -> Experiment:
    """The experiment called `name`; raises `InvalidInputError` naming them all."""
    if name not in EXPERIMENTS:
        raise InvalidInputError(f"no experiment {name!r}; experiments: "
                                f"{', '.join(EXPERIMENTS)}")
    return EXPERIMENTS[name]
