"""Model-free DIVA on the bicycle, the decomposition's screens: does the Qutility balance
(the paper's recipe and this project's first variants), do noise-free labels help, which
function class should it have, do more pairs help. Every row is 6 stored runs of up to
3,000 steps from seed 4000; a row two pages share is one set of rows."""

from __future__ import annotations

import dataclasses

from diva.study.experiments.base import Context, Experiment, Protocol, stored_parts
from diva.study.experiments.bicycle_tables import HEADER, RUN_S, head, stored_metrics, table_line
from diva.study.experiments.rows import bicycle_job

SWEEP = "bicycle-model-free"
PAGES = ("bicycle_model_free.md", "bicycle_labels.md", "bicycle_class.md", "bicycle_data.md")
SEED = 4000
READING = "The reading of this table is in docs/bicycle.md (model-free)."
# Per model: the paper's Qutility and this project's first variants.
MODEL_FREE_ROWS = {
    "randlov": (
        ("the paper's (late variant, 5,000 pairs, κ 1 %)", {}),
        ("mirrored, each action held 3 steps (fast ranker: the mirror doubles the "
         "constraints past the exact ranker's limit)",
         {"q_mirror": True, "q_hold": 3, "q_ranker": "fast"}),
        ("mirrored, held 3, 20,000 pairs of 15,000 transitions (fast ranker)",
         {"q_mirror": True, "q_hold": 3, "pairs": 20000, "transitions": 15000,
          "q_ranker": "fast"}),
    ),
    "mujoco": (
        ("the paper's (late variant, 5,000 pairs, κ 1 %)", {}),
        ("Qutility on (ω, ω̇), mirrored, held 5 (fast ranker)",
         {"q_mirror": True, "q_hold": 5, "q_features": ("tilt", "tilt_rate"),
          "q_ranker": "fast"}),
        ("Qutility on (ω, ω̇), mirrored, held 5, 20,000 pairs (fast ranker)",
         {"q_mirror": True, "q_hold": 5, "q_features": ("tilt", "tilt_rate"),
          "pairs": 20000, "transitions": 15000, "q_ranker": "fast"}),
    ),
}
# The function class: one change per row from each model's best row of the first page.
CLASS_BASES = {"randlov": {"q_mirror": True, "q_hold": 3, "q_ranker": "fast"},
               "mujoco": {"q_mirror": True, "q_hold": 5, "q_features": ("tilt", "tilt_rate"),
                          "q_ranker": "fast"}}
CLASS_CHANGES = {
    "randlov": (("as docs/bicycle_model_free.md: one utility per action", {}),
                ("action weight 0.3", {"q_action_scale": 0.3}),
                ("action weight 0.1 (shared)", {"q_action_scale": 0.1}),
                ("input (ω, ω̇), the model-based default's",
                 {"q_features": ("tilt", "tilt_rate")}),
                ("not mirrored", {"q_mirror": False})),
    "mujoco": (("as docs/bicycle_model_free.md: one utility per action", {}),
               ("action weight 0.3", {"q_action_scale": 0.3}),
               ("action weight 0.1 (shared)", {"q_action_scale": 0.1}),
               ("input: the 4-D state", {"q_features": None}),
               ("not mirrored", {"q_mirror": False})),
}
# The data: (pairs, transitions) on each model's best row of the function-class page.
DATA_SIZES = {"randlov": ((5_000, 5_000), (20_000, 15_000), (100_000, 60_000)),
              "mujoco": ((5_000, 5_000), (20_000, 15_000))}


@dataclasses.dataclass(frozen=True)
class Sizes:
    """How much of the pages a protocol runs."""

    runs: int
    steps: int
    rows: int  # per model and page, the first rows


FULL = Sizes(6, 3000, 5)
QUICK = Sizes(1, 100, 1)


def sizes(protocol: Protocol) -> Sizes:
    """The pages' sizes under `protocol`."""
    return FULL if protocol.name == "full" else QUICK


def _variant(model: str, size: Sizes, **change):
    from diva.study.bicycle import default_variant

    return default_variant(model, method="diva-mf", steps=size.steps, **change)


def page_rows(size: Sizes) -> dict[str, list[tuple[str, object]]]:
    """Each page's rows (label, config), in order."""
    first, labels, cls, data = [], [], [], []
    for model, rows in MODEL_FREE_ROWS.items():
        for label, change in rows[:size.rows]:
            first.append((f"{model}, {label}", _variant(model, size, **change)))
            for kind in ("observed", "exact"):
                labels.append((f"{model}, {label}, {kind} labels",
                               _variant(model, size, q_labels=kind, **change)))
    for model, changes in CLASS_CHANGES.items():
        for label, change in changes[:size.rows]:
            cls.append((f"{model}, {label}",
                        _variant(model, size, **{**CLASS_BASES[model], **change})))
    for model, pairs in DATA_SIZES.items():
        hold = 3 if model == "randlov" else 5
        for n, transitions in pairs[:size.rows]:
            data.append((f"{model}, {n:,} pairs of {transitions:,} transitions",
                         _variant(model, size, q_mirror=True, q_hold=hold, q_ranker="fast",
                                  q_features=None, pairs=n, transitions=transitions)))
    return dict(zip(PAGES, (first, labels, cls, data), strict=True))


def jobs(protocol: Protocol) -> list:
    """Every stored row of the four pages, each (config, seed) once."""
    size = sizes(protocol)
    out = {}
    for rows in page_rows(size).values():
        for _, config in rows:
            for k in range(size.runs):
                job = bicycle_job(config, SEED + k)
                out.setdefault((job.config_hash(), job.seed), job)
    return list(out.values())


def _intro(page: str, size: Sizes) -> str:
    runs = (f"{size.runs} runs of up to {size.steps:,} steps per row (seeds from {SEED}); "
            f"{RUN_S}")
    return {
        "bicycle_model_free.md": (
            "Model-free DIVA (`--method diva-mf`): the Qutility decides with no simulator. "
            f"{runs}; the utility whose gains rank the pairs is the model's default."),
        "bicycle_labels.md": (
            "Model-free DIVA with exact labels: each pair ranked by the noise-free gain from "
            "the simulator (`--q-labels exact`: every transition's outcome recomputed from "
            "its recorded full state without the rider's noise; the runs, the pairs and "
            f"every random draw are those of the observed labels). {runs}; the rows of "
            "docs/bicycle_model_free.md."),
        "bicycle_class.md": (
            "The Qutility's function class, one change per row from each model's best row "
            "of docs/bicycle_model_free.md (mirrored, fast ranker, 5,000 pairs; Randløv held "
            "3 on the 4-D state, MuJoCo held 5 on (ω, ω̇)). The kernel on (s, a) is the "
            "state's Gaussian times exp(-γ 2 s_a² [a ≠ b]) for the action weight s_a "
            "(`--q-action-scale`): at γ = 10 the default s_a = 1 makes that factor 2e-9, "
            "one utility per action; s_a = 0.3 gives 0.17 and 0.1 gives 0.82, shared "
            f"between actions. {runs}."),
        "bicycle_data.md": (
            "More pairs for the Qutility, on each model's best row of docs/bicycle_class.md "
            "(mirrored, fast ranker; Randløv held 3, MuJoCo held 5, both on the 4-D state), "
            "the transitions growing with the pairs (along random-control falls from the "
            f"MSS start box). {runs}. On the MuJoCo bicycle 10^5 pairs would need about "
            "60,000 transitions of 5 control steps per run, so its table stops at 20,000."),
    }[page]


def render_pages(context: Context) -> dict[str, str]:
    """Each page's text from the stored rows."""
    size = sizes(context.protocol)
    titles = dict(zip(PAGES, ("model-free", "labels", "class", "data"), strict=True))
    pages = {}
    for page, rows in page_rows(size).items():
        lines = [table_line(label, config, "diva", SEED, size.runs,
                            stored_metrics(context, config, SEED, size.runs, SWEEP))
                 for label, config in rows]
        pages[page] = (head(context, titles[page], EXPERIMENT.name) + _intro(page, size)
                       + "\n\n" + HEADER + "".join(lines) + f"\n{READING}\n")
    return pages


_parts = stored_parts("bicycle model-free", "bicycle model-free pages", SWEEP, jobs,
                      render_pages)
EXPERIMENT = Experiment(
    "bicycle-model-free", "bicycle, model-free", "Does model-free DIVA balance the bicycle, "
    "and is it the labels, the function class or the data that it lacks?", PAGES, _parts,
    jobs, ("Does model-free DIVA balance the bicycle?",
           "Does the rider's noise in the labels explain the Qutility's falls?",
           "Which function class should the Qutility have?",
           "Do more pairs make the Qutility balance?"))
