"""Fig. 1: the hill car's utility, values and decision maps at friction 0.01 (computed
afresh: no stored rows)."""

from __future__ import annotations

from diva.study.experiments.base import Context, Experiment


def _parts(context: Context):
    from diva.study.fig1 import hill_car_figure

    return [("fig1", lambda: [str(hill_car_figure(context.out / "figures",
                                                  shape=context.protocol.fig1_shape))])]


EXPERIMENT = Experiment(
    "fig1", "hill car", "What do DIVA's utility, SARSA(λ)'s values and their decision maps "
    "look like on the hill car (the paper's Fig. 1)?", ("figures/fig1_hill_car_f0.01.png",),
    _parts)
