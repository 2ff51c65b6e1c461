"""One run-and-print function per `diva` command: build the study's config from the
parsed arguments, check it, call the study (`diva.study`), print the result. The study
logic lives in `diva.study`; nothing here computes a result."""

import dataclasses
import os
import sys
import time

from diva.checks import check_output_file, check_output_folder
from diva.cli.output import echo, emit, print_iterations, print_json, record
from diva.cli.parsers import BICYCLE_FIXED, SUITE_FIXED, given
from diva.errors import InvalidInputError
from diva.study import DIVA_METHODS, flag_name
from diva.study.hill_car import HillCarConfig, hill_car_run


def write_recording(path, result: dict, artifacts) -> None:
    """`--rrd PATH`: the run's recording (`diva.viz.recording.record`)."""
    from diva.viz.recording import record as record_run

    record_run(path, result, artifacts)


def _run_hill_car(config: HillCarConfig, args) -> int:
    config.validate()
    if args.rrd is not None:
        if config.method not in DIVA_METHODS:
            raise InvalidInputError(f"--rrd records DIVA's runs (--method "
                                    f"{' or '.join(DIVA_METHODS)}), not method {config.method!r}")
        check_output_file("--rrd", args.rrd)
    start = time.perf_counter()
    echo(f"hill car, friction {config.friction}, {config.episodes} episodes ...")
    result, artifacts = hill_car_run(config, progress=True,
                                     record=args.rrd is not None)
    result["timings"]["wall_s"] = time.perf_counter() - start
    emit(result, args, _print_hill_car)

    return record(args, lambda: write_recording(args.rrd, result, artifacts))


def demo(args) -> int:
    """`diva demo`: model-based DIVA on the hill car at friction 0.01."""
    return _run_hill_car(HillCarConfig(friction=0.01, seed=args.seed), args)


def hill_car(args) -> int:
    """`diva hill-car`: DIVA on the hill car with the given settings."""
    return _run_hill_car(_hill_car_config(args), args)


def _hill_car_config(args) -> HillCarConfig:
    return HillCarConfig(seed=args.seed, **given(args, HillCarConfig, ("seed",)))


def _print_hill_car(result: dict) -> None:
    config = result["config"]
    if config["method"] not in DIVA_METHODS:
        print(_baseline_line(result) + f" on {result['task']}, friction {config['friction']}")
    else:
        _print_hill_car_utility(result)
    _print_hill_car_episodes(result)


def _baseline_line(result: dict) -> str:
    """What a D-REX or yardstick run was, in words."""
    method = result["config"]["method"]
    if method != "drex":
        return {"hand": "the hand controller", "reward": "the look-ahead over the task's "
                "reward", "random": "uniform random actions"}[method]
    drex = result["drex"]
    return (f"D-REX from {drex['demonstrations']} episodes of the {drex['demonstrator']}, "
            f"{drex['rollouts']} noisy rollouts, {drex['pairs']:,} snippet pairs "
            f"({drex['train_accuracy']:.0%} ordered right), {drex['transitions']:,} "
            "transitions")


def _print_hill_car_utility(result: dict) -> None:
    config = result["config"]
    kind = "model-based" if config["method"] == "diva" else "model-free"
    print(f"DIVA ({kind}) on {result['task']}, friction {config['friction']}: "
          f"one {config['mss_length']}-state MSS from the goal ({config['behaviour']} action), "
          f"{'RankSVM' if config['ranker'] == 'exact' else 'FastRankSVM'} "
          f"gamma={config['gamma']} C={config['C']} on "
          f"{result['utility']['constraints']} constraints"
          + (f" ({result['utility']['support_vectors']} support states)"
             if config["ranker"] == "exact" else ""))
    print_iterations(result, "held-out mean steps to the goal")


def _print_hill_car_episodes(result: dict) -> None:
    summary = result["summary"]
    for episode in result["episodes"]:
        outcome = "reached the goal" if episode["success"] else "time limit"
        print(f"  episode seed {episode['seed']:>3}: {episode['steps']:>4} steps, {outcome}")
    median = summary["median_steps"]
    median_text = "n/a" if median is None else f"{median:g}"
    print(f"success {summary['success_rate']:.0%} of {summary['episodes']} episodes, "
          f"median steps to goal {median_text}; learning {result['timings']['learn_s']:.2f} s, "
          f"total {result['timings']['wall_s']:.1f} s")


def bicycle(args) -> int:
    """`diva bicycle`: learn utilities from MSS and balance the bicycle."""
    from diva.study.bicycle import BicycleConfig, recipe_config, run_many

    base = recipe_config(args.recipe, args.model)
    changes = given(args, BicycleConfig, BICYCLE_FIXED)
    config = dataclasses.replace(base, model=args.model, **changes)
    config.validate()
    if args.rrd is not None:
        if config.method not in DIVA_METHODS:
            raise InvalidInputError(f"--rrd records DIVA's runs (--method "
                                    f"{' or '.join(DIVA_METHODS)}), not method {config.method!r}")
        check_output_file("--rrd", args.rrd)
    echo(f"bicycle ({config.model}), {args.runs} run(s) of up to {config.steps} steps ...")
    result = run_many(config, args.runs, seed=args.seed, n_jobs=args.jobs,
                      progress=True)
    result["config"]["recipe"] = args.recipe
    emit(result, args, lambda result: _print_bicycle(result, config))

    def write():  # run seed `--seed` again (the runs ran in worker processes), recorded
        from diva.study.bicycle import bicycle_run

        write_recording(args.rrd, *bicycle_run(config, args.seed, record=True))

    return record(args, write)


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
    truth = s["label_truthfulness"]
    print(f"balanced {s['balanced']} of {s['runs']} runs ({config.steps} steps), median "
          f"steps {s['median_steps']:g}, "
          + ("" if truth is None else f"label truthfulness {truth:.2f}, ")
          + f"wall {s['wall_s']:.1f} s")


def suite(args) -> int:
    """`diva suite`: DIVA on a dm_control suite task or a user environment."""
    from diva.study.suite import (
        ITERATION_RUN_FIELDS,
        SuiteConfig,
        make_suite_env,
        recipe_config,
        suite_run,
        unused_fields,
    )

    if bool(args.env) == (args.domain is not None):
        raise InvalidInputError("give a suite DOMAIN TASK, or --env module:function, "
                                "not both and not neither")
    if args.domain is not None and args.task is None:
        raise InvalidInputError(f"give the task of suite domain {args.domain!r} too")
    if args.env and os.getcwd() not in sys.path:
        # The user's module is found in the working folder, after every installed module:
        # a file there named like one imported later (`colorsys.py`) does not replace it.
        sys.path.append(os.getcwd())
    names = {} if args.env else {"domain": args.domain, "task": args.task}
    changes = given(args, SuiteConfig, SUITE_FIXED)
    config = recipe_config(args.recipe or "goal", seed=args.seed, **names, **changes)
    unused = sorted((set(changes) | ({"recipe"} if args.recipe else set()))
                    & unused_fields(config))
    if unused:
        what = (f"method {config.method!r}" if config.method != "diva" else
                f"recipe {config.recipe!r}, planner {config.planner!r}"
                + (", iterations 0" if ITERATION_RUN_FIELDS & set(unused) else ""))
        flags = {f.name: flag_name(f) for f in dataclasses.fields(SuiteConfig)}
        raise InvalidInputError(f"{', '.join('--' + flags[n] for n in unused)} not read by "
                                f"{what}")
    config.validate()
    if args.rrd is not None:
        if config.method == "drex":
            raise InvalidInputError("--rrd records DIVA and the yardsticks, not method 'drex'")
        check_output_file("--rrd", args.rrd)
    env = make_suite_env(config)  # a task without a known goal is refused here, before work
    echo(f"suite {config.name}, {config.method}, {config.episodes} episodes ...")
    result, artifacts = suite_run(config, progress=True, record=args.rrd is not None,
                                  env=env)
    emit(result, args, lambda result: _print_suite(result, config))

    return record(args, lambda: write_recording(args.rrd, result, artifacts))


def _print_suite(result: dict, config) -> None:
    print_iterations(result, "held-out mean steps to the event")
    for e in result["episodes"]:
        first = "never" if e["first_success"] is None else f"first at step {e['first_success']}"
        print(f"  episode seed {e['seed']:>3}: return {e['return']:7.1f}, goal {first}, "
              f"{'held at the end' if e['success'] else 'not held at the end'}")
    s = result["summary"]
    print(f"{config.name} ({config.method}): return {s['mean_return']:.1f} ± "
          f"{s['sd_return']:.1f} over {s['episodes']} episodes; goal reached in {s['reached']}, "
          f"held at the end in {s['held']}; learning {result['timings']['learn_s']:.1f} s, "
          f"episodes {result['timings']['evaluate_s']:.1f} s")


def sweep(args) -> int:
    """`diva sweep`: the resumable friction sweep into the store."""
    from diva.study.runs.jobs import friction_jobs, parse_frictions, parse_methods
    from diva.study.runs.sweep import run_sweep

    _check_backend(args)
    jobs = friction_jobs(parse_frictions(args.frictions), parse_methods(args.methods),
                         args.runs, args.sarsa_episodes)
    summary = run_sweep(jobs, db=args.db, sweep=args.kind, backend=args.backend,
                        address=args.address, n_jobs=args.jobs, progress=True,
                        echo=echo)
    if args.json:
        print_json(summary)
    else:
        print(f"{summary['ran']} runs done, {summary['skipped']} already in {summary['db']}, "
              f"{summary['wall_s']:.0f} s")
    return 0


def _check_backend(args) -> None:
    """`--address` and `--jobs` against `--backend` (sweep, reproduce)."""
    if args.address is not None:
        if args.backend != "ray":
            raise InvalidInputError("--address needs --backend ray")
        if args.jobs != -1:
            raise InvalidInputError("--jobs sets the local worker count; with --address the "
                                    "cluster's size decides (leave --jobs out)")


def reproduce(args) -> int:
    """`diva reproduce`: every experiment behind the docs (or one), then the pages;
    ``--list``: the registry."""
    from diva.study.runs.reproduce import reproduce

    if args.list:
        return _list_experiments(args)
    _check_backend(args)
    result = reproduce(args.out, args.db, quick=args.quick, n_jobs=args.jobs,
                       backend=args.backend, address=args.address, progress=True,
                       echo=echo, experiment=args.experiment)
    if args.json:
        print_json(result)
    else:
        width = max(len(name) for name in [*result["wall_s"], "total"])
        for name, seconds in result["wall_s"].items():
            print(f"{name:{width}s} {seconds:7.0f} s")
        where = (f"summary: {result['files']['summary']}" if "summary" in result["files"]
                 else "experiment " + ", ".join(args.experiment))
        print(f"{'total':{width}s} {result['total_s']:7.0f} s; pages in {args.out} ({where})")
    return 0


def _list_experiments(args) -> int:
    """`diva reproduce --list`: each experiment, its question, pages and stored rows
    (of the protocol ``--quick`` picks)."""
    from diva.study.experiments import EXPERIMENTS, FULL, QUICK

    protocol = QUICK if args.quick else FULL
    listed = [{"name": e.name, "chapter": e.chapter, "question": e.question,
               "pages": list(e.pages), "rows": len(e.stored_jobs(protocol))}
              for e in EXPERIMENTS.values()]
    if args.json:
        print_json({"protocol": protocol.name, "experiments": listed})
        return 0
    width = max(len(e["name"]) for e in listed)
    for e in listed:
        rows = f"{e['rows']:,} stored rows" if e["rows"] else "no stored rows"
        print(f"{e['name']:{width}s} {', '.join(e['pages'])} ({rows})\n{'':{width}s} "
              f"{e['question']}")
    return 0


def oracle(args) -> int:
    """`diva oracle`: the hill car's optimal steps by value iteration."""
    from diva.study.oracle import oracle_run, parse_grid

    grid = parse_grid(args.grid)
    from diva import tasks

    tasks.load("hill_car", "reach_top", {"friction": args.friction})  # validates it
    echo(f"oracle: value iteration on a {grid[0]} x {grid[1]} grid (friction "
         f"{args.friction}), then {args.episodes} optimal episodes ...")
    result = oracle_run(args.friction, grid, args.episodes, args.seed, progress=True)
    if args.json:
        print_json(result)
        return 0
    for e in result["episodes"]:
        print(f"  start seed {e['seed']:>3}: optimum {e['steps']} steps")
    s = result["summary"]
    print(f"optimal steps from {len(result['episodes'])} valley starts at friction "
          f"{args.friction}: mean {s['mean_steps']:.1f}, median {s['median_steps']:g} "
          f"(grid {grid[0]} x {grid[1]}, {s['iterations']} iterations, {s['solve_s']:.1f} s)")
    return 0


def report(args) -> int:
    """`diva report`: Fig. 2 and its tables from the store."""
    from diva.study.runs.report import write_report

    check_output_folder("--out", args.out)
    result: dict = {"out": str(args.out)}
    if not args.no_sweep:
        written = write_report(db=args.db, out=args.out, oracle=args.oracle, echo=echo,
                               progress=True)
        result.update(written)
        if not args.json:
            print(f"wrote {written['figure']} and {written['table']} ({written['runs']} runs)")
    if args.figures:
        from diva.study.fig1 import hill_car_figure

        echo("report: recomputing Fig. 1 (friction 0.01, about 15 s) ...")
        result["fig1"] = str(hill_car_figure(args.out))
        if not args.json:
            print(f"wrote {result['fig1']}")
    if args.json:
        print_json(result)
    return 0

