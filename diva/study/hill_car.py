"""The hill-car experiment (the paper's mountain car) as a configuration and one function.

`hill_car_run` is the whole hill-car pipeline: one MSS from the goal with the neutral
action -> RankSVM -> greedy depth-1 look-ahead (model-based) or a Qutility from random
transitions (model-free, ``method="diva-mf"``) -> evaluation from seeded starts. It
returns a plain JSON-ready dict ``{"config", "episodes", "summary", "timings", ...}`` and
the `HillCarArtifacts` behind it; `run_hill_car` returns the dict only.
"""

import dataclasses
import time

import numpy as np

from diva import tasks
from diva.checks import check_kappa, check_real
from diva.evaluation import evaluate, summarize
from diva.fast_ranking import RANKERS, make_ranker
from diva.iteration import (
    MAX_ITERATION_RUNS,
    Iterate,
    IterationSettings,
    Run,
    best_iterate,
    iteration_record,
    mss_pairs,
    rank_iteration,
)
from diva.lookahead import GreedyPolicy, check_lookahead
from diva.mss import MAX_MSS_STATES, murphy_sequences
from diva.qutility import QPolicy, Qutility, sample_transitions
from diva.ranking import CONSTRAINTS, RankSVM, check_constraint_count, constraint_count
from diva.simulator import MuJoCoSimulator
from diva.study import (
    ITERATION_SEED,
    MAX_RUNS,
    METHODS,
    check_iterations,
    iterations_field,
    validate_fields,
)
from diva.study import config_field as _field


@dataclasses.dataclass
class HillCarConfig:
    """Model-based DIVA on the hill car (defaults: the paper's MSS, ranker by measurement;
    see docs/hill_car.md)."""

    friction: float = _field(0.01, "fraction of speed lost per control step, in [0, 0.05]")
    mss_length: int = _field(1000, "states in the one MSS from the goal", minimum=2,
                             maximum=MAX_MSS_STATES)
    behaviour: str = _field("neutral", "the MSS's constant action (or 'random')")
    start: str = _field("target", "where the MSS starts: 'target' (the goal at rest), "
                                  "'random' or 'reset'")
    ranker: str = _field("exact", "exact kernel RankSVM, or the Nyström + primal "
                                  "FastRankSVM (linear in the number of constraints)",
                         choices=RANKERS)
    constraints: str = _field("sampled", "which MSS pairs become ranking constraints",
                              choices=CONSTRAINTS)
    n_pairs: int = _field(2000, "sampled earlier-later pairs", flag="rank-pairs")
    gamma: float = _field(1.0, "Gaussian kernel width on [0, 1]-scaled states")
    C: float = _field(10.0, "cost of a violated ranking constraint")
    depth: int = _field(1, "look-ahead depth")
    episodes: int = _field(20, "evaluation episodes from seeded valley starts",
                           maximum=MAX_RUNS)
    seed: int = _field(0, "seed of everything", minimum=0)
    # Model-free DIVA (method="diva-mf"): a Qutility from random transitions.
    method: str = _field("diva", "diva: model-based look-ahead; diva-mf: model-free Qutility",
                         choices=METHODS)
    transitions: int = _field(1000, "diva-mf: (s, a, s') from uniform random states")
    pairs: int = _field(500, "diva-mf: kappa-close transition pairs (the paper's 500)")
    kappa: float = _field(0.1, "diva-mf: closeness, a fraction of the state diameter, in "
                               "(0, 1]", check=check_kappa)
    q_gamma: float = _field(5.0, "diva-mf: kernel width of the Qutility")
    q_C: float = _field(10.0, "diva-mf: cost of a violated Qutility constraint")
    # Rank policy iteration (method="diva"): U improved from the greedy policy's own runs.
    iterations: int = iterations_field()
    iteration_runs: int = _field(8, "iterations: greedy runs per iteration (half from "
                                    "valley starts, half from random states)",
                                 maximum=MAX_ITERATION_RUNS)
    holdout: int = _field(4, "iterations: held-out starts that decide when to stop",
                          maximum=MAX_ITERATION_RUNS)

    def validate(self) -> None:
        """Raises `InvalidInputError` naming the first bad field."""
        check_real("friction", self.friction)  # its range is the task's to check
        validate_fields(self)
        for name in ("gamma", "C", "q_gamma", "q_C"):
            check_real(name, getattr(self, name), 0.0, low_open=True)
        # Sizes, before any work: the look-ahead tree and the ranking problem.
        check_lookahead(3, self.depth, 1)
        check_constraint_count(constraint_count([self.mss_length], self.constraints,
                                                self.n_pairs), self.ranker)
        check_iterations(self)


def make_hill_car(config: HillCarConfig):
    """The hill-car environment of `config` (episode starts seeded by `evaluate`)."""
    return tasks.load("hill_car", "reach_top",
                      task_kwargs={"friction": config.friction, "random": config.seed})


def iterate_hill_car_utility(env, config: HillCarConfig, ranker, sequences,
                             progress: bool = False, stop: bool = True) -> list[Iterate]:
    """Rank policy iteration from the plain utility `ranker` (`diva.iteration`): greedy
    runs from valley starts and uniformly random states, a fixed held-out set of valley
    starts, the goal as the event. Every start is seeded from `config.seed` above 2**31,
    apart from the evaluation's seeds."""
    rng = np.random.default_rng([config.seed, 1])
    holdout_seed = ITERATION_SEED + int(rng.integers(2**30))

    def runs(utility, episodes, seed, starts=None):
        done = evaluate(env, GreedyPolicy(env, utility, depth=config.depth),
                        episodes=episodes, seed=seed, record=True, starts=starts)
        return [Run(e["states"][: e["first_success"] + 1], True) if e["reached"]
                else Run(e["states"], False) for e in done]

    def rollouts(utility, k):
        seed = ITERATION_SEED + int(np.random.default_rng([config.seed, 2, k]).integers(2**30))
        valley = config.iteration_runs // 2
        return (runs(utility, valley, seed)
                + runs(utility, config.iteration_runs - valley, seed + valley, "random"))

    def fit(b, w):
        return make_ranker(config.ranker, gamma=config.gamma, C=config.C,
                           random_state=config.seed).fit_pairs(b, w)

    return rank_iteration(
        ranker, mss_pairs(sequences, config.constraints, config.n_pairs, rng),
        rollouts=rollouts,
        holdout=lambda utility: runs(utility, config.holdout, holdout_seed), fit=fit,
        kind="goal", iterations=config.iterations,
        transitions=sum(len(s) - 1 for s in sequences),
        settings=IterationSettings(runs=config.iteration_runs, holdout=config.holdout),
        rng=rng, stop=stop, progress=progress)


def learn_hill_car_utility(env, config: HillCarConfig,
                           simulator: MuJoCoSimulator | None = None) -> tuple[RankSVM, list]:
    """The MSS of `config` on `env` (through `simulator`, the environment's own
    ``through_task`` simulator, if given) and the ranker fitted to it."""
    sequences = murphy_sequences(env, n=1, length=config.mss_length,
                                 behaviour=config.behaviour, start=config.start,
                                 seed=config.seed, simulator=simulator)
    ranker = make_ranker(config.ranker, gamma=config.gamma, C=config.C,
                         constraints=config.constraints, n_pairs=config.n_pairs,
                         random_state=config.seed)
    return ranker.fit(sequences), sequences


@dataclasses.dataclass
class HillCarArtifacts:
    """What a hill-car run learned and did, for recordings, figures and benchmarks.

    Attributes:
      env: the environment the run used.
      ranker: the fitted utility.
      sequences: the MSS it was ranked from.
      episodes: the evaluation episodes (with ``states`` and ``actions`` if recorded).
      policy: the greedy policy (`GreedyPolicy`, or `QPolicy` for ``diva-mf``).
      history: the rank-iteration iterates (``config.iterations > 0``), plain DIVA first;
        `ranker` is then the one selected on the held-out starts.
    """

    env: object
    ranker: object
    sequences: list
    episodes: list[dict]
    policy: object
    history: list | None = None


def hill_car_run(config: HillCarConfig, progress: bool = False,
                 record: bool = False) -> tuple[dict, HillCarArtifacts]:
    """Learns a utility and evaluates the greedy policy.

    Returns ``(result, artifacts)``: the JSON-ready result ``{"config", "episodes",
    "summary", "timings", "utility"}`` and the `HillCarArtifacts` behind it; with
    `record`, the artifacts' episodes hold their states and actions.
    """
    config.validate()
    env = make_hill_car(config)
    # Built once and handed along: the environment's own step (the task applies the
    # actions) for the MSS and the transitions; the nominal model for the look-ahead.
    world = MuJoCoSimulator.from_env(env, through_task=True)
    t0 = time.perf_counter()
    ranker, sequences = learn_hill_car_utility(env, config, world)
    t1 = time.perf_counter()
    extra = {}
    history = None
    used = config.mss_length - 1  # control steps run to learn (the MSS)
    if config.iterations:
        history = iterate_hill_car_utility(env, config, ranker, sequences, progress)
        ranker = best_iterate(history).utility
        extra = iteration_record(history)  # its transitions: the loop stopped, every run counted
        used = extra.pop("transitions")
    if config.method == "diva":
        policy = GreedyPolicy(env, ranker, depth=config.depth)
    else:
        transitions = sample_transitions(env, config.transitions, seed=config.seed,
                                         simulator=world)
        qutility = Qutility(n_actions=len(env.task.actions), n_pairs=config.pairs,
                            kappa=config.kappa, gamma=config.q_gamma, C=config.q_C,
                            random_state=config.seed).fit(transitions, ranker)
        policy = QPolicy(env, qutility)
        extra = {"pair_sampling": qutility.pair_stats_}
        used += config.transitions
    t_policy = time.perf_counter()
    episodes = evaluate(env, policy, episodes=config.episodes, seed=config.seed,
                        record=record, progress=progress)
    t2 = time.perf_counter()
    result = {
        "config": {"task": "hill_car/reach_top", **dataclasses.asdict(config)},
        "episodes": [{k: e[k] for k in ("seed", "steps", "success", "return")}
                     for e in episodes],
        "summary": summarize(episodes),
        "timings": {"utility_s": t1 - t0, "learn_s": t_policy - t0,
                    "evaluate_s": t2 - t_policy},
        "utility": {"support_vectors": len(getattr(ranker, "dual_coef_", ())),
                    "constraints": ranker.n_constraints_},
        "transitions": used,
        **extra,
    }
    return result, HillCarArtifacts(env, ranker, sequences, episodes, policy, history)


def run_hill_car(config: HillCarConfig, progress: bool = False) -> dict:
    """The JSON-ready result of `hill_car_run` (without its artifacts)."""
    return hill_car_run(config, progress)[0]
