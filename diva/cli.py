"""The `diva` command line. Results go to stdout (one JSON object with --json), progress and
logs to stderr; bad input exits 2 with one line, no traceback."""

import argparse
import json
import math
import sys
import time

from diva.experiments import HillCarConfig, run_hill_car


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2 (argparse prints usage too by default)
        self.exit(2, f"diva: error: {message}\n")


def _finite_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {value}")
    return value


def _add_run_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--seed", type=int, default=0, help="seed of everything (default 0)")
    parser.add_argument("--json", action="store_true",
                        help="print exactly one JSON object on stdout")


def _add_hill_car_options(parser: argparse.ArgumentParser, defaults: HillCarConfig) -> None:
    parser.add_argument("--friction", type=_finite_float, default=defaults.friction,
                        help=f"fraction of speed lost per control step, in [0, 0.05] "
                             f"(default {defaults.friction})")
    parser.add_argument("--episodes", type=_positive_int, default=defaults.episodes,
                        help=f"evaluation episodes from seeded valley starts "
                             f"(default {defaults.episodes})")
    parser.add_argument("--mss-length", type=_positive_int, default=defaults.mss_length,
                        help=f"states in the MSS from the goal (default {defaults.mss_length})")
    parser.add_argument("--constraints", choices=("sampled", "consecutive", "all"),
                        default=defaults.constraints,
                        help=f"which MSS pairs become ranking constraints "
                             f"(default {defaults.constraints})")
    parser.add_argument("--rank-pairs", type=_positive_int, default=defaults.n_pairs,
                        help=f"sampled earlier-later pairs (default {defaults.n_pairs})")
    parser.add_argument("--gamma", type=_finite_float, default=defaults.gamma,
                        help=f"Gaussian kernel width on [0, 1]-scaled states "
                             f"(default {defaults.gamma})")
    parser.add_argument("--C", type=_finite_float, default=defaults.C,
                        help=f"cost of a violated ranking constraint (default {defaults.C})")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="diva", description=__doc__)
    commands = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    demo = commands.add_parser(
        "demo", help="the main job: model-based DIVA on the hill car at friction 0.01")
    _add_run_options(demo)

    hill = commands.add_parser(
        "hill-car", help="learn a utility from one MSS and drive the hill car with it")
    _add_run_options(hill)
    _add_hill_car_options(hill, HillCarConfig())
    return parser


def _hill_car_config(args) -> HillCarConfig:
    return HillCarConfig(friction=args.friction, episodes=args.episodes,
                         mss_length=args.mss_length, constraints=args.constraints,
                         n_pairs=args.rank_pairs, gamma=args.gamma, C=args.C, seed=args.seed)


def _print_human(result: dict, wall: float) -> None:
    config, summary = result["config"], result["summary"]
    print(f"DIVA (model-based) on {config['task']}, friction {config['friction']}: "
          f"one {config['mss_length']}-state MSS from the goal ({config['behaviour']} action), "
          f"RankSVM gamma={config['gamma']} C={config['C']} on "
          f"{result['utility']['constraints']} constraints "
          f"({result['utility']['support_vectors']} support states)")
    for episode in result["episodes"]:
        outcome = "reached the goal" if episode["success"] else "time limit"
        print(f"  episode seed {episode['seed']:>3}: {episode['steps']:>4} steps, {outcome}")
    median = summary["median_steps"]
    median_text = "n/a" if median is None else f"{median:g}"
    print(f"success {summary['success_rate']:.0%} of {summary['episodes']} episodes, "
          f"median steps to goal {median_text}; learning {result['timings']['learn_s']:.2f} s, "
          f"total {wall:.1f} s")


def _run_hill_car(config: HillCarConfig, args) -> int:
    start = time.perf_counter()
    print(f"diva: hill car, friction {config.friction}, {config.episodes} episodes ...",
          file=sys.stderr)
    result = run_hill_car(config, progress=not args.json)
    wall = time.perf_counter() - start
    result["timings"]["wall_s"] = wall
    if args.json:
        json.dump(result, sys.stdout)
        sys.stdout.write("\n")
    else:
        _print_human(result, wall)
    return 0


def main(argv=None) -> int:
    """Entry point of the `diva` console script."""
    args = build_parser().parse_args(argv)
    try:
        if args.command == "demo":
            return _run_hill_car(HillCarConfig(friction=0.01, seed=args.seed), args)
        if args.command == "hill-car":
            return _run_hill_car(_hill_car_config(args), args)
    except (ValueError, TypeError) as error:
        print(f"diva: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("diva: interrupted", file=sys.stderr)
        return 130
    raise AssertionError(f"unhandled command {args.command!r}")


if __name__ == "__main__":
    sys.exit(main())
