"""The friction sweep (the paper's Fig. 2): DIVA, model-free DIVA, DIVA with rank
iteration and SARSA(λ) at every friction, stored row by row; its figure and tables with
the oracle's optimality ratios."""

from __future__ import annotations

from diva.study.experiments.base import Context, Experiment, Protocol

SWEEP = "friction"  # the store's sweep name of its rows


def _jobs(protocol: Protocol) -> list:
    return protocol.sweep_jobs()


def _parts(context: Context):
    from diva.study.runs.report import write_report

    jobs = _jobs(context.protocol)
    return [
        ("sweep", lambda: context.run(jobs, SWEEP)),
        ("report", lambda: write_report(context.db, context.out / "figures", oracle=True,
                                        grid=context.protocol.oracle_grid, jobs=jobs,
                                        command=context.command,
                                        progress=context.progress, n_jobs=context.n_jobs)),
    ]


EXPERIMENT = Experiment(
    "friction", "hill car", "Does DIVA beat SARSA(λ) where friction makes falling from the "
    "top a Murphy sequence (the paper's Fig. 2)?",
    ("figures/fig2_friction.png", "figures/fig2_friction.md"), _parts, _jobs)
