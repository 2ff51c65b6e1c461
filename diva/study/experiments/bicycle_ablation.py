"""Which part of the MuJoCo bicycle's default matters: one change to the default per row
(its input, mirror, data, look-ahead and ranker), each row 10 stored runs of up to 10,000
steps on seeds no other page uses."""

from __future__ import annotations

import dataclasses

from diva.study.experiments.base import Context, Experiment, Protocol, stored_parts
from diva.study.experiments.bicycle_tables import HEADER, RUN_S, head, stored_metrics, table_line
from diva.study.experiments.rows import bicycle_job

SWEEP = "bicycle-ablation"
PAGE = "bicycle_ablation.md"
SEED = 2000
# One change to the default per row.
VARIANTS = (
    ("default", {}),
    ("4-D input (θ, ω, θ̇, ω̇)", {"features": None}),
    ("no mirror", {"mirror": False}),
    ("20 sequences", {"mss": 20}),
    ("50 sequences", {"mss": 50}),
    ("depth 1, hold 1", {"hold": 1}),
    ("depth 1, hold 3", {"hold": 3}),
    ("depth 2, hold 3", {"depth": 2, "hold": 3}),
    ("the paper's look-ahead (depth 2, hold 1)", {"depth": 2, "hold": 1}),
    ("γ 10, C 1 (the Randløv default's)", {"gamma": 10.0, "C": 1.0}),
)


@dataclasses.dataclass(frozen=True)
class Sizes:
    """How much of the page a protocol runs."""

    runs: int
    steps: int
    variants: int  # the first rows of VARIANTS


FULL = Sizes(10, 10000, len(VARIANTS))
QUICK = Sizes(1, 200, 2)


def sizes(protocol: Protocol) -> Sizes:
    """The page's sizes under `protocol`."""
    return FULL if protocol.name == "full" else QUICK


def configs(size: Sizes) -> list[tuple[str, object]]:
    """(label, config) of each row."""
    from diva.study.bicycle import default_variant

    return [(label, default_variant("mujoco", steps=size.steps, **change))
            for label, change in VARIANTS[:size.variants]]


def jobs(protocol: Protocol) -> list:
    """Every stored row of the page."""
    size = sizes(protocol)
    return [bicycle_job(config, SEED + k) for _, config in configs(size)
            for k in range(size.runs)]


def render(context: Context) -> str:
    """The page from the stored rows."""
    size = sizes(context.protocol)
    lines = [table_line(label, config, "diva", SEED, size.runs,
                        stored_metrics(context, config, SEED, size.runs, SWEEP))
             for label, config in configs(size)]
    return (head(context, "ablation", EXPERIMENT.name)
            + f"MuJoCo bicycle, {size.runs} runs of up to {size.steps:,} steps each (seeds "
            f"from {SEED}); one change to the default per row; {RUN_S}.\n\n" + HEADER
            + "".join(lines))


def render_pages(context: Context) -> dict[str, str]:
    """The page's text from the stored rows."""
    return {PAGE: render(context)}


_parts = stored_parts("bicycle ablation", "bicycle ablation page", SWEEP, jobs,
                      render_pages)
EXPERIMENT = Experiment("bicycle-ablation", "bicycle",
                        "Which part of the MuJoCo default matters?", (PAGE,), _parts, jobs)
