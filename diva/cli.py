"""The `diva` command line. Results go to stdout (one JSON object with --json), progress and
logs to stderr; bad input exits 2 with one line, no traceback."""

import argparse
import dataclasses
import json
import math
import os
import signal
import sys
import threading
import time
from pathlib import Path

import numpy as np

from diva import __version__
from diva.checks import check_output_file, check_output_folder
from diva.errors import InvalidInputError
from diva.simulator import PhysicsDivergenceError
from diva.study import MAX_RUNS
from diva.study.hill_car import HillCarConfig, hill_car_run

# Fields of BicycleConfig that `diva bicycle` sets by other means (--model picks the base).
_BICYCLE_FIXED = ("model",)
# Fields of SuiteConfig given as positionals or by the common run options.
_SUITE_FIXED = ("domain", "task", "seed")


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


_positive_int = _int_at_least(1)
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


def _bicycle_bases() -> dict:
    from diva.study.bicycle import BicycleConfig, default_variant

    return {"mujoco": default_variant("mujoco"), "randlov": default_variant("randlov"),
            "paper": BicycleConfig()}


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
        flag = "--" + meta.get("flag", field.name.replace("_", "-"))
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


def _given(args, config_class, skip: tuple[str, ...] = ()) -> dict:
    """The config fields given on the command line."""
    return {field.name: getattr(args, field.name) for field in dataclasses.fields(config_class)
            if field.name not in skip and getattr(args, field.name) is not None}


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
    from diva.study.bicycle import MODELS, BicycleConfig

    parser = _Parser(prog="diva", description=__doc__)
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
                    "variant (docs/bicycle.md); --recipe paper starts from the paper's "
                    "recipe instead (20 MSS x 5 states from random states, no prior); every "
                    "other option overrides one field of that setting (defaults shown per "
                    "setting).")
    _add_run_options(bike)
    bike.add_argument("--runs", type=_int_at_least(1, MAX_RUNS), default=1,
                      help="independent runs, seeds --seed .. --seed + runs - 1 (default 1)")
    bike.add_argument("--model", choices=MODELS, default="mujoco",
                      help="MuJoCo bicycle or Randløv's analytic equations (default mujoco)")
    bike.add_argument("--recipe", choices=("diva", "paper"), default="diva",
                      help="base setting: the model's DIVA variant or the paper's recipe "
                           "(default diva)")
    bike.add_argument("--jobs", type=_n_jobs, default=-1,
                      help="parallel runs (default -1: all cores)")
    _add_config_flags(bike, BicycleConfig, _bicycle_bases(), skip=_BICYCLE_FIXED)

    from diva.study.suite import SuiteConfig

    suite = commands.add_parser(
        "suite", help="DIVA on a dm_control.suite task, scored by the suite's own reward",
        description="Learns a utility from Murphy sequences near the task's target (the "
                    "neutral fall and every other action held) and runs the greedy "
                    "look-ahead from the suite's own starts; prints the suite's episode "
                    "return and whether the goal was reached and held (docs/suite.md).")
    suite.add_argument("domain", nargs="?",
                       help="any dm_control.suite domain, e.g. pendulum, cartpole, reacher")
    suite.add_argument("task", nargs="?", help="a task of that domain, e.g. swingup or easy")
    _add_run_options(suite)
    _add_config_flags(suite, SuiteConfig, {"suite": SuiteConfig()}, skip=_SUITE_FIXED)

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

    reproduce = commands.add_parser(
        "reproduce", help="every experiment behind the paper's tables and figures, and "
                          "their pages, through one resumable store",
        description="Runs Fig. 1, the friction sweep of Fig. 2 (diva, diva-mf, diva-iter, "
                    "sarsa; 13 frictions x 20 runs), its figure and tables with the "
                    "oracle's optimality ratios, and the bicycle table (the paper's "
                    "recipe, this project's variant and model-free DIVA on both models, 20 "
                    "runs of up to 30,000 steps per row), then writes the pages. Runs "
                    "already in --db are not run again. --quick: the same parts on a few "
                    "runs (a smoke test, minutes).")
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
                        help="add optimality ratios against the value-iteration oracle")
    report.add_argument("--no-sweep", action="store_true",
                        help="skip the sweep figure (no database needed)")
    return parser


def _sweep(args) -> int:
    from diva.study.sweep import friction_jobs, parse_frictions, parse_methods, run_sweep

    _check_backend(args)
    jobs = friction_jobs(parse_frictions(args.frictions), parse_methods(args.methods),
                         args.runs, args.sarsa_episodes)
    summary = run_sweep(jobs, db=args.db, sweep=args.kind, backend=args.backend,
                        address=args.address, n_jobs=args.jobs, progress=True,
                        echo=_echo)
    if args.json:
        json.dump(summary, sys.stdout)
        sys.stdout.write("\n")
    else:
        print(f"{summary['ran']} runs done, {summary['skipped']} already in {summary['db']}, "
              f"{summary['wall_s']:.0f} s")
    return 0


def _echo(line: str) -> None:
    """A progress line on stderr."""
    print(f"diva: {line}", file=sys.stderr)


def _check_backend(args) -> None:
    """`--address` and `--jobs` against `--backend` (sweep, reproduce)."""
    if args.address is not None:
        if args.backend != "ray":
            raise InvalidInputError("--address needs --backend ray")
        if args.jobs != -1:
            raise InvalidInputError("--jobs sets the local worker count; with --address the "
                                    "cluster's size decides (leave --jobs out)")


def _reproduce(args) -> int:
    from diva.study.reproduce import reproduce

    _check_backend(args)
    result = reproduce(args.out, args.db, quick=args.quick, n_jobs=args.jobs,
                       backend=args.backend, address=args.address, progress=True,
                       echo=_echo)
    if args.json:
        json.dump(result, sys.stdout)
        sys.stdout.write("\n")
    else:
        for name, seconds in result["wall_s"].items():
            print(f"{name:8s} {seconds:7.0f} s")
        print(f"{'total':8s} {result['total_s']:7.0f} s; pages in {args.out} "
              f"(summary: {result['files']['summary']})")
    return 0


def _oracle(args) -> int:
    from diva.study.oracle import check_grid, optimal_episodes, solve

    try:
        n_positions, n_speeds = (int(v) for v in args.grid.lower().split("x"))
    except ValueError:
        raise InvalidInputError(f"--grid must look like 341x281, got {args.grid!r}") from None
    n_positions, n_speeds = check_grid(n_positions, n_speeds)
    from diva import tasks

    tasks.load("hill_car", "reach_top", {"friction": args.friction})  # validates it
    print(f"diva: oracle: value iteration on a {n_positions} x {n_speeds} grid (friction "
          f"{args.friction}) ...", file=sys.stderr)
    oracle = solve(args.friction, n_positions, n_speeds, progress=True)
    print(f"diva: oracle: {oracle.iterations} iterations in {oracle.seconds:.1f} s; "
          f"{args.episodes} optimal episodes ...", file=sys.stderr)
    episodes = optimal_episodes(oracle, args.friction, args.episodes, args.seed)
    steps = [e["steps"] for e in episodes]
    result = {"config": {"task": "hill_car/reach_top", "friction": args.friction,
                         "grid": [n_positions, n_speeds], "seed": args.seed},
              "episodes": [{k: e[k] for k in ("seed", "steps", "success")} for e in episodes],
              "summary": {"success_rate": float(np.mean([e["success"] for e in episodes])),
                          "mean_steps": float(np.mean(steps)),
                          "median_steps": float(np.median(steps)),
                          "iterations": oracle.iterations, "solve_s": oracle.seconds}}
    if args.json:
        json.dump(result, sys.stdout)
        sys.stdout.write("\n")
    else:
        for e in result["episodes"]:
            print(f"  start seed {e['seed']:>3}: optimum {e['steps']} steps")
        print(f"optimal steps from {len(steps)} valley starts at friction {args.friction}: "
              f"mean {np.mean(steps):.1f}, median {np.median(steps):g} "
              f"(grid {n_positions} x {n_speeds}, {oracle.iterations} iterations, "
              f"{oracle.seconds:.1f} s)")
    return 0


def _report(args) -> int:
    from diva.study.report import write_report

    check_output_folder("--out", args.out)
    result: dict = {"out": str(args.out)}
    if not args.no_sweep:
        written = write_report(db=args.db, out=args.out, oracle=args.oracle, echo=_echo,
                               progress=True)
        result.update(written)
        if not args.json:
            print(f"wrote {written['figure']} and {written['table']} ({written['runs']} runs)")
    if args.figures:
        from diva.study.fig1 import hill_car_figure

        print("diva: report: recomputing Fig. 1 (friction 0.01, about 15 s) ...",
              file=sys.stderr)
        result["fig1"] = str(hill_car_figure(args.out))
        if not args.json:
            print(f"wrote {result['fig1']}")
    if args.json:
        json.dump(result, sys.stdout)
        sys.stdout.write("\n")
    return 0


def _bicycle(args) -> int:
    from diva.study.bicycle import BicycleConfig, run_many

    base = _bicycle_bases()["paper" if args.recipe == "paper" else args.model]
    changes = _given(args, BicycleConfig, _BICYCLE_FIXED)
    for name in ("features", "q_features"):
        if changes.get(name) == "all":
            changes[name] = None
    config = dataclasses.replace(base, model=args.model, **changes)
    config.validate()
    if args.rrd is not None:
        if config.method != "diva":
            raise InvalidInputError("--rrd records model-based bicycle runs only (--method diva)")
        check_output_file("--rrd", args.rrd)
    print(f"diva: bicycle ({config.model}), {args.runs} run(s) of up to {config.steps} "
          "steps ...", file=sys.stderr)
    result = run_many(config, args.runs, seed=args.seed, n_jobs=args.jobs,
                      progress=True)
    result["config"]["recipe"] = args.recipe
    _emit(result, args, lambda result: _print_bicycle(result, config))

    def write():
        from diva.study.bicycle import record_run

        record_run(config, args.seed, args.rrd)

    return _record(args, write)


def _print_bicycle(result: dict, config) -> None:
    for episode in result["episodes"]:
        outcome = "balanced" if episode["success"] else "fell"
        chosen = ("" if "iterations" not in episode else
                  f" (rank iteration {episode['selected_iteration']} selected of "
                  f"{len(episode['iterations']) - 1} run, {episode['transitions']:,} "
                  "transitions)")
        print(f"  run seed {episode['seed']:>3}: {episode['steps']:>6} steps, {outcome}"
              + chosen)
    s = result["summary"]
    print(f"balanced {s['balanced']} of {s['runs']} runs ({config.steps} steps), median "
          f"steps {s['median_steps']:g}, label truthfulness {s['label_truthfulness']:.2f}, "
          f"wall {s['wall_s']:.1f} s")


def _suite(args) -> int:
    from diva.study.suite import SuiteConfig, make_suite_env, suite_run

    if bool(args.env) == (args.domain is not None):
        raise InvalidInputError("give a suite DOMAIN TASK, or --env module:function, "
                                "not both and not neither")
    if args.domain is not None and args.task is None:
        raise InvalidInputError(f"give the task of suite domain {args.domain!r} too")
    if args.env and os.getcwd() not in sys.path:
        sys.path.insert(0, os.getcwd())  # the user's module, found as `python -m` finds it
    names = {} if args.env else {"domain": args.domain, "task": args.task}
    config = SuiteConfig(seed=args.seed, **names, **_given(args, SuiteConfig, _SUITE_FIXED))
    config.validate()
    if args.rrd is not None:
        check_output_file("--rrd", args.rrd)
    env = make_suite_env(config)  # a task without a known goal is refused here, before work
    print(f"diva: suite {config.name}, {config.method}, {config.episodes} "
          "episodes ...", file=sys.stderr)
    result, artifacts = suite_run(config, progress=True, record=args.rrd is not None,
                                  env=env)
    _emit(result, args, lambda result: _print_suite(result, config))

    def write():
        from diva.viz.recording import record_suite

        record_suite(args.rrd, result, artifacts)

    return _record(args, write)


def _print_suite(result: dict, config) -> None:
    _print_iterations(result, "held-out mean steps to the event")
    for e in result["episodes"]:
        first = "never" if e["first_success"] is None else f"first at step {e['first_success']}"
        print(f"  episode seed {e['seed']:>3}: return {e['return']:7.1f}, goal {first}, "
              f"{'held at the end' if e['success'] else 'not held at the end'}")
    s = result["summary"]
    print(f"{config.name} ({config.method}): return {s['mean_return']:.1f} ± "
          f"{s['sd_return']:.1f} over {s['episodes']} episodes; goal reached in {s['reached']}, "
          f"held at the end in {s['held']}; learning {result['timings']['learn_s']:.1f} s, "
          f"episodes {result['timings']['evaluate_s']:.1f} s")


def _emit(result: dict, args, print_human) -> None:
    """Prints the result: one JSON object with --json, else `print_human(result)`. With
    --rrd, ``result["recording"]`` names the file that `_record` writes after this."""
    if args.rrd is not None:
        result["recording"] = str(Path(args.rrd).resolve())
    if args.json:
        json.dump(result, sys.stdout)
        sys.stdout.write("\n")
    else:
        print_human(result)
    sys.stdout.flush()


def _record(args, write) -> int:
    """Writes the recording (`write()`) after the result was printed: a recording that
    fails is one line on stderr and exit 1, with the result already out and no
    half-written file at the path (the writers rename a finished temporary file)."""
    if args.rrd is None:
        return 0
    print(f"diva: writing the rerun recording {args.rrd} ...", file=sys.stderr)
    start = time.perf_counter()
    try:
        write()
    except Exception as error:  # a side output: any failure of it is reported, not raised
        print(f"diva: recording failed: {type(error).__name__}: {error}".splitlines()[0],
              file=sys.stderr)
        return 1
    path = Path(args.rrd).resolve()
    message = (f"rerun recording: {path} (open with `rerun {path}`; recording took "
               f"{time.perf_counter() - start:.1f} s)")
    print(message, file=sys.stderr if args.json else sys.stdout)
    return 0


def _print_iterations(result: dict, what: str) -> None:
    """One line per rank-iteration iterate (``--iterations``), the selected one marked."""
    for it in result.get("iterations", ()):
        print(f"  iteration {it['iteration']}: {what} {abs(it['holdout_score']):g}, "
              f"{it['transitions']:,} transitions so far"
              + (" (selected)" if it["iteration"] == result["selected_iteration"] else ""))


def _hill_car_config(args) -> HillCarConfig:
    return HillCarConfig(seed=args.seed, **_given(args, HillCarConfig, ("seed",)))


def _print_hill_car(result: dict) -> None:
    config, summary = result["config"], result["summary"]
    kind = "model-based" if config["method"] == "diva" else "model-free"
    print(f"DIVA ({kind}) on {config['task']}, friction {config['friction']}: "
          f"one {config['mss_length']}-state MSS from the goal ({config['behaviour']} action), "
          f"{'RankSVM' if config['ranker'] == 'exact' else 'FastRankSVM'} "
          f"gamma={config['gamma']} C={config['C']} on "
          f"{result['utility']['constraints']} constraints"
          + (f" ({result['utility']['support_vectors']} support states)"
             if config["ranker"] == "exact" else ""))
    _print_iterations(result, "held-out mean steps to the goal")
    for episode in result["episodes"]:
        outcome = "reached the goal" if episode["success"] else "time limit"
        print(f"  episode seed {episode['seed']:>3}: {episode['steps']:>4} steps, {outcome}")
    median = summary["median_steps"]
    median_text = "n/a" if median is None else f"{median:g}"
    print(f"success {summary['success_rate']:.0%} of {summary['episodes']} episodes, "
          f"median steps to goal {median_text}; learning {result['timings']['learn_s']:.2f} s, "
          f"total {result['timings']['wall_s']:.1f} s")


def _run_hill_car(config: HillCarConfig, args) -> int:
    config.validate()
    if args.rrd is not None:
        check_output_file("--rrd", args.rrd)
    start = time.perf_counter()
    print(f"diva: hill car, friction {config.friction}, {config.episodes} episodes ...",
          file=sys.stderr)
    result, artifacts = hill_car_run(config, progress=True,
                                     record=args.rrd is not None)
    result["timings"]["wall_s"] = time.perf_counter() - start
    _emit(result, args, _print_hill_car)

    def write():
        from diva.viz.recording import record_hill_car

        record_hill_car(args.rrd, result, artifacts)

    return _record(args, write)


class _Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread so that work ends as on Ctrl-C: parallel
    workers are shut down, finished rows stay stored."""


def _on_sigterm(signum, frame):
    raise _Terminated


def _values_with_a_dash(argv: list[str]) -> list[str]:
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


def main(argv=None) -> int:
    """Entry point of the `diva` console script."""
    argv = sys.argv[1:] if argv is None else list(argv)
    args = build_parser().parse_args(_values_with_a_dash(argv))
    in_main_thread = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _on_sigterm) if in_main_thread else None
    try:
        return _dispatch(args)
    finally:
        if in_main_thread:
            signal.signal(signal.SIGTERM, previous)


def _dispatch(args) -> int:
    try:
        if args.command == "demo":
            return _run_hill_car(HillCarConfig(friction=0.01, seed=args.seed), args)
        if args.command == "hill-car":
            return _run_hill_car(_hill_car_config(args), args)
        if args.command == "bicycle":
            return _bicycle(args)
        if args.command == "suite":
            return _suite(args)
        if args.command == "sweep":
            return _sweep(args)
        if args.command == "report":
            return _report(args)
        if args.command == "reproduce":
            return _reproduce(args)
        if args.command == "oracle":
            return _oracle(args)
    except InvalidInputError as error:  # bad input only; a bug keeps its traceback
        print(f"diva: error: {error}", file=sys.stderr)
        return 2
    except PhysicsDivergenceError as error:  # never recorded as a result
        print(f"diva: error: the simulation diverged, no result recorded: {error}",
              file=sys.stderr)
        return 1
    except _Terminated:
        print("diva: terminated", file=sys.stderr)
        return 143
    except KeyboardInterrupt:
        print("diva: interrupted", file=sys.stderr)
        return 130
    raise AssertionError(f"unhandled command {args.command!r}")


if __name__ == "__main__":
    sys.exit(main())
