"""The `diva` parsers: every command's options, the study configs' flags derived from the
configs' fields (their help, choices and bounds), and the argparse value types."""

import argparse
import dataclasses
import math
import os

from diva import __version__
from diva.errors import InvalidInputError
from diva.study import MAX_RUNS, flag_name
from diva.study.hill_car import HillCarConfig

DESCRIPTION = ("The `diva` command line. Results go to stdout (one JSON object with --json), "
               "progress and logs to stderr; bad input exits 2 with one line, no traceback.")

# Fields of BicycleConfig that `diva bicycle` sets by other means (--model picks the base).
BICYCLE_FIXED = ("model",)


# Fields of SuiteConfig given as positionals, by the common run options, or by --recipe
# (which picks the base setting the other flags override).
SUITE_FIXED = ("domain", "task", "seed", "recipe")


class _HelpFormatter(argparse.HelpFormatter):
    """Shows each option's default where its help does not already (flags derived from a
    study config say their default themselves; their parser default is None)."""

    def _get_help_string(self, action):
        text = action.help or ""
        if ("default" not in text and action.default not in (None, False, argparse.SUPPRESS)
                and action.option_strings):
            text += " (default: %(default)s)"
        return text


class _Parser(argparse.ArgumentParser):
    def __init__(self, *args, **kwargs):
        kwargs.setdefault("formatter_class", _HelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message):  # one line, exit 2 (argparse prints usage too by default)
        self.exit(2, f"diva: error: {message}\n")


def _finite_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value + 0.0  # -0 is 0 (numpy's ranges tell the two apart)


MAX_WORKERS = 1024  # local worker processes


def _n_jobs(text: str) -> int:
    """An argparse type: joblib's worker count, 1 .. MAX_WORKERS, or -k for all cores
    but k - 1 (0 and fewer than one core are refused)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    cores = os.cpu_count() or 1
    if value == 0 or value > MAX_WORKERS or value < -cores:
        raise argparse.ArgumentTypeError(
            f"expected 1 .. {MAX_WORKERS} workers, or -1 .. -{cores} (all cores, all but "
            f"one, ...), got {value}")
    return value


def _int_at_least(minimum: int, maximum: int | None = None):
    """An argparse type: an integer >= `minimum` (and <= `maximum`)."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
        if value < minimum or (maximum is not None and value > maximum):
            bound = f">= {minimum}" if maximum is None else f"in [{minimum}, {maximum:,}]"
            raise argparse.ArgumentTypeError(f"expected an integer {bound}, got {value}")
        return value
    return parse




_SEED = _int_at_least(0, 2**31 - 1 - 100_000)  # seed + runs stays a valid seed


def _add_run_options(parser: argparse.ArgumentParser, rrd_default: str | None = None) -> None:
    parser.add_argument("--seed", type=_SEED, default=0, help="seed of everything (default 0)")
    parser.add_argument("--json", action="store_true",
                        help="print exactly one JSON object on stdout")
    parser.add_argument("--rrd", default=rrd_default, metavar="PATH",
                        help="write a rerun recording (.rrd) of the run, after the result "
                             "is printed"
                             + (f" (default {rrd_default})" if rrd_default else
                                " (default: none)"))
    if rrd_default:
        parser.add_argument("--no-rrd", dest="rrd", action="store_const", const=None,
                            help="write no recording")


def bicycle_bases() -> dict:
    """The base settings `diva bicycle` starts from, named as `--help` shows their
    defaults: each model's DIVA variant and model-free variant, and the paper's recipe
    (`recipe_config`; the flags override one field of the chosen one)."""
    from diva.study.bicycle import recipe_config

    return {"mujoco": recipe_config("diva", "mujoco"),
            "randlov": recipe_config("diva", "randlov"),
            "mujoco model-free": recipe_config("model-free", "mujoco"),
            "randlov model-free": recipe_config("model-free", "randlov"),
            "paper": recipe_config("paper", "mujoco")}


def _features(text: str) -> tuple[str, ...] | str:
    if text == "all":
        return text
    return tuple(part.strip() for part in text.split(",") if part.strip())


def _show(value) -> str:
    if value is None:
        return "all"
    if isinstance(value, tuple):
        return ",".join(value)
    return f"{value:g}" if isinstance(value, float) else str(value)


def _add_config_flags(parser: argparse.ArgumentParser, config_class, bases: dict,
                      skip: tuple[str, ...] = ()) -> None:
    """One flag per field of the study config `config_class` (but `skip`), its help from
    the field's metadata and its default shown for each base setting in `bases`: the
    flags are derived, not listed by hand. Every flag defaults to None ("not given")."""
    for field in dataclasses.fields(config_class):
        if field.name in skip:
            continue
        meta = field.metadata
        shown = {name: _show(getattr(base, field.name)) for name, base in bases.items()}
        default = (next(iter(shown.values())) if len(set(shown.values())) == 1 else
                   ", ".join(f"{name} {value}" for name, value in shown.items()))
        flag = "--" + flag_name(field)
        kwargs = {"dest": field.name, "help": f"{meta['help']} (default {default})"}
        if "choices" in meta:
            kwargs["choices"] = meta["choices"]
        elif isinstance(field.default, bool):
            kwargs["action"] = argparse.BooleanOptionalAction
        elif isinstance(field.default, int):
            kwargs["type"] = _int_at_least(meta.get("minimum", 1), meta.get("maximum"))
        elif isinstance(field.default, float):
            kwargs["type"] = _checked_float(meta["check"]) if "check" in meta else _finite_float
        elif field.name.endswith("features"):
            kwargs["type"] = _features
            kwargs["metavar"] = "NAMES"
        parser.add_argument(flag, **kwargs)


def _checked_float(check):
    """An argparse type: a finite float that also passes the field's own `check`."""
    def parse(text: str) -> float:
        try:
            return check(_finite_float(text))
        except InvalidInputError as error:
            raise argparse.ArgumentTypeError(str(error)) from None
    return parse


def given(args, config_class, skip: tuple[str, ...] = ()) -> dict:
    """The config fields given on the command line (a features flag's ``all`` as None)."""
    values = {field.name: getattr(args, field.name) for field in dataclasses.fields(config_class)
              if field.name not in skip and getattr(args, field.name) is not None}
    return {name: None if name.endswith("features") and value == "all" else value
            for name, value in values.items()}


def _add_backend_options(parser) -> None:
    """Where the runs of a store-backed command go (sweep, reproduce), and --json."""
    parser.add_argument("--backend", choices=("local", "ray"), default="local",
                        help="local worker processes, or Ray tasks")
    parser.add_argument("--address", help="Ray cluster address host:port, with --backend ray "
                                          "(default: start a local Ray instance)")
    parser.add_argument("--jobs", type=_n_jobs, default=-1,
                        help="parallel runs (default -1: all cores)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def build_parser() -> argparse.ArgumentParser:
    """The `diva` argument parser: every command, with its defaults in ``--help``."""
    from diva.study.bicycle import MODELS, RECIPES, BicycleConfig

    parser = _Parser(prog="diva", description=DESCRIPTION)
    parser.add_argument("--version", action="version", version=f"diva-rl {__version__}")
    commands = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    demo = commands.add_parser(
        "demo", help="the main job: model-based DIVA on the hill car at friction 0.01")
    _add_run_options(demo, rrd_default="diva-demo.rrd")

    hill = commands.add_parser(
        "hill-car", help="learn a utility from one MSS and drive the hill car with it")
    _add_run_options(hill)
    _add_config_flags(hill, HillCarConfig, {"hill-car": HillCarConfig()}, skip=("seed",))

    bike = commands.add_parser(
        "bicycle", help="learn utilities from Murphy sequences and balance the bicycle",
        description="Each run learns a new utility from fresh MSS and balances from upright "
                    "(or from --initial-tilt). --model picks the simulator and its DIVA "
                    "variant (docs/bicycle.md); --recipe model-free from its model-free "
                    "variant (a Qutility decides, no simulator at decision time); --recipe "
                    "paper from the paper's recipe instead (20 MSS x 5 states from random "
                    "states, no prior); every "
                    "other option overrides one field of that setting (defaults shown per "
                    "setting).")
    _add_run_options(bike)
    bike.add_argument("--runs", type=_int_at_least(1, MAX_RUNS), default=1,
                      help="independent runs, seeds --seed .. --seed + runs - 1 (default 1)")
    bike.add_argument("--model", choices=MODELS, default="mujoco",
                      help="MuJoCo bicycle or Randløv's analytic equations (default mujoco)")
    bike.add_argument("--recipe", choices=RECIPES, default="diva",
                      help="base setting: the model's DIVA variant, its model-free variant "
                           "(method diva-mf, docs/bicycle_mf_goal.md) or the paper's recipe "
                           "(default diva)")
    bike.add_argument("--jobs", type=_n_jobs, default=-1,
                      help="parallel runs (default -1: all cores)")
    _add_config_flags(bike, BicycleConfig, bicycle_bases(), skip=BICYCLE_FIXED)

    from diva.study.suite import RECIPES, SuiteConfig, recipe_config

    suite = commands.add_parser(
        "suite", help="DIVA on a dm_control.suite task, scored by the suite's own reward",
        description="Learns a utility from Murphy sequences — by default random actions "
                    "from goal states, each run to its length, beside zero-control falls — "
                    "and plans with the sampling planner on it from the suite's own "
                    "starts; prints the suite's episode return and whether the goal was "
                    "reached and held (docs/suite_tasks.md). --recipe falls or random "
                    "starts from the paper's recipes instead (greedy look-ahead); every "
                    "other option overrides one field of that setting (defaults shown per "
                    "recipe). A few suite tasks declare their own defaults on top of the "
                    "goal recipe's (diva.tasks.suite.DECLARED: the cartpoles and the acrobot "
                    "plan 40 steps, the pendulum adds pushes, the point mass runs 300-state "
                    "sequences; the JSON config shows what ran). An option the chosen "
                    "recipe, planner or method does not read is refused. --env runs the "
                    "named module's code (imported as Python).")
    suite.add_argument("domain", nargs="?",
                       help="any dm_control.suite domain, e.g. pendulum, cartpole, reacher")
    suite.add_argument("task", nargs="?", help="a task of that domain, e.g. swingup or easy")
    _add_run_options(suite)
    suite.add_argument("--recipe", choices=RECIPES, default=None,
                       help="base setting: goal (random actions from goal states, the "
                            "sampling planner), falls (the neutral fall and every other "
                            "action held from the target) or random (random actions from "
                            "random states), both with the greedy look-ahead (default goal)")
    bases = {name: recipe_config(name) for name in ("goal", "falls", "random")}
    _add_config_flags(suite, SuiteConfig, bases, skip=SUITE_FIXED)

    sweep = commands.add_parser(
        "sweep", help="resumable sweeps stored in SQLite (the friction sweep of Fig. 2)")
    sweep.add_argument("kind", choices=("friction",), help="which sweep")
    sweep.add_argument("--runs", type=_int_at_least(1, MAX_RUNS), default=20,
                       help="runs per point (default 20)")
    sweep.add_argument("--frictions", default="0:0.03:0.0025",
                       help="start:stop:step (stop included) or a comma list, in [0, 0.05]")
    sweep.add_argument("--methods", default="diva,diva-mf,sarsa",
                       help="comma list of diva, diva-mf, diva-iter, sarsa")
    sweep.add_argument("--sarsa-episodes", type=_int_at_least(1, MAX_RUNS), default=100,
                       help="SARSA training budget in episodes (default 100)")
    sweep.add_argument("--db", default="diva-sweeps.sqlite", help="results database")
    _add_backend_options(sweep)

    oracle = commands.add_parser(
        "oracle", help="the hill car's optimum by value iteration on the MuJoCo model")
    oracle.add_argument("--friction", type=_finite_float, default=0.01,
                        help="the hill car's friction, in [0, 0.05]")
    oracle.add_argument("--grid", default="341x281", help="positions x speeds")
    oracle.add_argument("--episodes", type=_int_at_least(1, MAX_RUNS), default=20,
                        help="seeded valley starts to report the optimal steps from")
    oracle.add_argument("--seed", type=_SEED, default=0,
                        help="seed of the first valley start (default 0)")
    oracle.add_argument("--json", action="store_true", help="print one JSON object")

    from diva.study.experiments import EXPERIMENTS

    reproduce = commands.add_parser(
        "reproduce", help="every experiment behind the paper's tables and figures, and "
                          "their pages, through one resumable store",
        description="Runs every experiment of the registry (--list names them with their "
                    "pages), or one with --experiment: Fig. 1, the friction sweep of Fig. 2 "
                    "(diva, diva-mf, diva-iter, sarsa; 13 frictions x 20 runs) with its "
                    "figure and tables and the oracle's optimality ratios, the bicycle "
                    "table (the paper's recipe, this project's variant, the paper's "
                    "model-free DIVA and this project's model-free variant on both models, "
                    "20 runs of up to 30,000 steps per row), the bicycle chapter's pages "
                    "(the MuJoCo default, its recovery, cheaper variants and ablation, the "
                    "4-D utility's diagnosis, Proposition 2), the passive bicycle's "
                    "fidelity, D-REX beside DIVA, and the documentation's index; then "
                    "writes the pages. Runs already in --db are not run again, whichever "
                    "experiment stored them. --quick: the same parts on a few runs (a smoke "
                    "test, minutes).")
    reproduce.add_argument("--experiment", choices=tuple(EXPERIMENTS), action="append",
                           help="run only this experiment and write only its pages; "
                                "repeat it for several, run in the order given (default: "
                                "all, and the summary page reproduce.md)")
    reproduce.add_argument("--list", action="store_true",
                           help="print every experiment with its question, pages and "
                                "stored rows, and exit (nothing is run or written)")
    reproduce.add_argument("--quick", action="store_true",
                           help="2 frictions, 1 run per point, short bicycle episodes")
    reproduce.add_argument("--out", default="docs", help="output folder (default docs)")
    reproduce.add_argument("--db", help="results database (default OUT/results.sqlite)")
    _add_backend_options(reproduce)

    report = commands.add_parser("report", help="figures and tables from a sweep database")
    report.add_argument("--db", default="diva-sweeps.sqlite", help="results database")
    report.add_argument("--out", default="report", help="output folder")
    report.add_argument("--json", action="store_true",
                        help="print one JSON object naming the files written")
    report.add_argument("--figures", action="store_true",
                        help="also recompute Fig. 1 (hill car fields and policies, friction "
                             "0.01) into the output folder")
    report.add_argument("--oracle", action="store_true",
                        help="add optimality ratios against the value-iteration oracle "
                             "(solved once per friction and grid and kept in the database, "
                             "where it is writable)")
    report.add_argument("--no-sweep", action="store_true",
                        help="skip the sweep figure (no database needed)")
    return parser


def values_with_a_dash(argv: list[str]) -> list[str]:
    """``--flag -x`` as ``--flag=-x``: argparse takes ``-inf`` or ``-5x10`` after a flag for
    another flag ("expected one argument"); `diva` has no short option but ``-h``, so such a
    token can only be the flag's value, and its own check then judges it."""
    out: list[str] = []
    for token in argv:
        if (out and out[-1].startswith("--") and "=" not in out[-1] and len(token) > 1
                and token.startswith("-") and not token.startswith("--") and token != "-h"):
            out[-1] = f"{out[-1]}={token}"
        else:
            out.append(token)
    return out

