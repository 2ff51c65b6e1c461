"""The bicycle chapter's page pieces: a page's head naming its maker, and the table of
`diva bicycle` rows (balanced, median steps, label truthfulness, MSS states, run s) read
from the stored runs."""

from __future__ import annotations

import statistics

from diva.study.experiments.base import Context
from diva.study.experiments.rows import bicycle_job
from diva.study.runs.jobs import StoredJob

HEADER = ("| command | balanced | median steps | label truthfulness | MSS states (first "
          "run) | run s |\n|---|---|---|---|---|---|\n")
RUN_S = ("*run s* is the row's runs' wall clock summed (each run on one worker; the cores "
         "were shared with other jobs: not a timing)")


def block(config, seed: int, runs: int, shared: bool = False) -> list[StoredJob]:
    """The stored rows of `runs` runs of `config` (a `BicycleConfig`), seeds from `seed`;
    `shared`: where `config` is a row of the bicycle table, that row's stored runs
    (`diva.study.experiments.bicycle.table_job`)."""
    from diva.study.experiments.bicycle import table_job

    job = table_job if shared else bicycle_job
    return [job(config, seed + k) for k in range(runs)]


def stored_metrics(context: Context, config, seed: int, runs: int,
                   sweep: str, shared: bool = False) -> list[dict]:
    """The stored metrics of `block(config, seed, runs, shared)` (`sweep` names the
    experiment's rows in the message if any is missing)."""
    return [row["metrics"] for row in context.rows(block(config, seed, runs, shared), sweep)]


def count(rows: list[dict]) -> str:
    """Balanced runs of the rows, as ``k/n``."""
    return f"{sum(r['success'] for r in rows)}/{len(rows)}"


def median(rows: list[dict]) -> str:
    """The rows' median steps."""
    return f"{statistics.median(r['steps'] for r in rows):g}"


def run_s(rows: list[dict]) -> str:
    """The rows' wall clocks summed, in seconds."""
    return f"{sum(r['wall_s'] for r in rows):.0f}"


def command(config, recipe: str, runs: int, seed: int) -> str:
    """The `diva bicycle` command of `runs` runs of `config` from `seed`."""
    from diva.study.bicycle import command_line

    return command_line(config, recipe, runs, seed)


def head(context: Context, title: str, experiment: str) -> str:
    """A page's title and its maker."""
    return f"# Bicycle: {title}\n\n{context.made_by(experiment)} from its stored runs.\n\n"


def table_line(label: str, config, recipe: str, seed: int, runs: int,
               rows: list[dict]) -> str:
    """A row of a `HEADER` table: the command of `runs` runs of `config` from `seed`
    (after `label`) and what its stored `rows` measured."""
    text = command(config, recipe, runs, seed)
    name = f"{label}: `{text}`" if label else f"`{text}`"
    truth = statistics.fmean(m["label_truthfulness"] for m in rows)
    return (f"| {name} | {count(rows)} | {median(rows)} | {truth:.2f} | "
            f"{rows[0]['mss_states']} | {run_s(rows)} |\n")
