"""The paper's study and what goes beyond it, built on the method in `diva`.

- `pipeline`: the one DIVA pipeline (MSS -> ranker -> rank iteration -> Qutility ->
  policy -> evaluation) over a study's task-specific parts (`pipeline.Task`);
- `sections`: its stage settings (ranking, planning, iteration, model-free), declared
  once and added flat to each study's config with the study's defaults;
- the presets, each a config and a `pipeline.Task`: `hill_car`, the mountain-car
  experiment (one MSS from the goal, model-based or model-free DIVA, seeded valley
  starts); `bicycle`, rider-and-bicycle balancing on the MuJoCo model or Randløv's
  equations; `suite`, any dm_control suite task or user environment, scored by its own
  episode return beside the yardsticks;
- `runs`: the run layer (jobs, the SQLite store, the local and Ray backends, the
  resumable sweep, `report` for Fig. 2 and its tables, `reproduce` for every experiment);
- `experiments`: the registry of experiments, one module per chapter, each its question,
  pages, stored rows and the render of its pages from the store (`diva reproduce
  --experiment NAME`), and the catalogue behind ``docs/index.md``;
- `fig1`: the hill-car fields and policies (Fig. 1);
- `oracle`: the hill car's optimum by value iteration.

The method never imports this package; the CLI (`diva.cli`) is built on it.
"""

import dataclasses

from diva.checks import check_choice, check_int
from diva.errors import InvalidInputError

# Model-based look-ahead, model-free Qutility; the D-REX baseline (`diva.baselines.drex`);
# the yardsticks on the same planner and starts: the task's demonstrator (a hand
# controller), the planner over the task's reward, uniform random actions.
DIVA_METHODS = ("diva", "diva-mf")
YARDSTICKS = ("hand", "reward", "random")
METHODS = (*DIVA_METHODS, "drex", *YARDSTICKS)
MAX_RUNS = 100_000  # independent runs per command (each one row or one result)
MAX_JOBS = 1_000_000  # jobs of one sweep (their configurations are hashed up front)
# Rank iteration's own starts are seeded from here up (below 2**32, numpy's RandomState
# bound), apart from every evaluation seed a command accepts.
ITERATION_SEED = 2**31


def parallel(calls, n_jobs: int = -1, ordered: bool = True):
    """Runs joblib ``delayed`` `calls` over `n_jobs` processes, yielding results as they
    finish (in order, or as completed with ``ordered=False``). If the consumer stops —
    Ctrl-C, SIGTERM (the CLI raises it as an interrupt), an error — the workers are
    killed at once instead of finishing their jobs."""
    from joblib import Parallel
    from joblib.externals.loky import get_reusable_executor

    try:
        yield from Parallel(n_jobs=n_jobs, return_as="generator" if ordered
                            else "generator_unordered")(calls)
    except BaseException:
        get_reusable_executor().shutdown(wait=True, kill_workers=True)
        raise


def config_field(default, help: str, **metadata):
    """A field of a study config with its CLI help (the `diva` flags are derived from
    these; ``choices=`` lists the valid values, ``flag=`` renames the flag, ``minimum=`` and
    ``maximum=`` bound an integer, ``check=`` is a value check, applied by `validate_fields` and by
    the CLI while parsing; ``since=`` is the `GENERATIONS` entry that added the field to
    configs whose runs were already stored, see `stored_fields`)."""
    if "since" in metadata and metadata["since"] not in GENERATIONS:
        raise TypeError(f"since={metadata['since']!r} is no generation of GENERATIONS")
    return dataclasses.field(default=default, metadata={"help": help, **metadata})


# The changes that added fields to study configs after runs with those configs were stored,
# in order. A stored job kind names the generation of its first rows; a field declared
# ``since=`` a later one is kept out of the job's key while every field of that generation
# is at its default, so that the rows stored before it keep their keys (and a run that
# uses the new field gets a key of its own).
GENERATIONS = {
    1: "rank policy iteration (iterations, iteration_runs, holdout, iteration_steps, event)",
    2: "the ranker's choice (ranker)",
    3: "the Qutility's labels (q_labels)",
    4: "the weight of the action in the Qutility's kernel (q_action_scale)",
    5: "same-state Qutility pairs (q_pairs)",
    6: "the rider's state in the Qutility (q_rider)",
    7: "the transitions' start box (q_box)",
    8: "the MuJoCo bicycle's physics timestep (timestep)",
    9: "the MuJoCo bicycle's speed (speed)",
    10: "the rider's noise (rider_noise)",
    11: "D-REX, its settings and the yardstick methods (drex_*)",
}


def stored_fields(config, born: int) -> dict:
    """`config` as the results store keys it: its fields (``dataclasses.asdict``) less
    those of each generation after `born` (``since=``) whose fields are all at their
    defaults."""
    params = dataclasses.asdict(config)
    later: dict[int, list[dataclasses.Field]] = {}
    for field in dataclasses.fields(config):
        since = field.metadata.get("since", 0)
        if since > born:
            later.setdefault(since, []).append(field)
    for fields in later.values():
        if all(params[f.name] == f.default for f in fields):
            for f in fields:
                del params[f.name]
    return params


def check_iterations(config) -> None:
    """Raises `InvalidInputError` if `config` iterates with a method other than 'diva'."""
    if config.iterations and config.method != "diva":
        raise InvalidInputError("iterations > 0 needs method 'diva' (the look-ahead)")


def validate_fields(config) -> None:
    """Checks every field of a study config by its declared kind: its own ``check``,
    choices, booleans, integers (>= their ``minimum``, default 1). Raises
    `InvalidInputError`."""
    for field in dataclasses.fields(config):
        value = getattr(config, field.name)
        if isinstance(value, float) and value == 0.0:
            setattr(config, field.name, 0.0)  # -0.0 passes [0, x] checks as 0: make it 0
        if "check" in field.metadata:
            field.metadata["check"](value)
        elif "choices" in field.metadata:
            check_choice(field.name, value, field.metadata["choices"])
        elif isinstance(field.default, bool):
            if not isinstance(value, bool):
                raise InvalidInputError(f"{field.name} must be True or False, got {value!r}")
        elif isinstance(field.default, int):
            check_int(field.name, value, field.metadata.get("minimum", 1),
                      field.metadata.get("maximum"))


def flag_name(field: dataclasses.Field) -> str:
    """The command-line flag of a study config field, without its dashes (the field's
    declared ``flag=``, else its name with hyphens)."""
    return field.metadata.get("flag", field.name.replace("_", "-"))


def command_line(command: str, config, base, *, head=(), skip=(), tail=()) -> str:
    """``diva COMMAND HEAD... FLAGS... TAIL...``: the one rendering of a study config as a
    command line, its flags those of `config_flags` (the fields that turn `base` into
    `config`, but `skip`). The study's pages name their rows by it; each preset wraps it
    with its own base and positionals (`diva.study.bicycle.command_line`,
    `diva.study.suite.command_line`)."""
    return " ".join(["diva", command, *head, *config_flags(config, base, skip), *tail])


def config_flags(config, base, skip=()) -> list[str]:
    """The command-line flags that turn study config `base` into `config` (the inverse of
    the CLI's flags derived from the fields): one per field that differs and is not in
    `skip`; floats short where that is exact (0.05), else every digit, so the command
    reruns the same run."""
    parts = []
    for field in dataclasses.fields(config):
        value, default = getattr(config, field.name), getattr(base, field.name)
        if field.name in skip or value == default:
            continue
        flag = "--" + flag_name(field)
        if isinstance(value, bool):
            parts.append(flag if value else "--no-" + flag[2:])
        elif value is None:
            parts.append(f"{flag} all")
        elif isinstance(value, tuple):
            parts.append(f"{flag} {','.join(value)}")
        elif isinstance(value, float):
            parts.append(f"{flag} {value:g}" if float(f"{value:g}") == value
                         else f"{flag} {value!r}")
        else:
            parts.append(f"{flag} {value}")
    return parts
