"""The hill-car experiment (the paper's mountain car) as a configuration and one function.

`hill_car_run` is the whole hill-car pipeline: one MSS from the goal with the neutral
action -> RankSVM -> greedy depth-1 look-ahead (model-based) or a Qutility from random
transitions (model-free, ``method="diva-mf"``) -> evaluation from seeded starts. It
returns a plain JSON-ready dict ``{"config", "episodes", "summary", "timings", ...}`` and
the `HillCarArtifacts` behind it; `run_hill_car` returns the dict only.
"""

import dataclasses
import time

from diva import tasks
from diva.checks import check_choice, check_int, check_kappa, check_real
from diva.evaluation import evaluate, summarize
from diva.fast_ranking import RANKERS, make_ranker
from diva.lookahead import GreedyPolicy
from diva.mss import murphy_sequences
from diva.qutility import QPolicy, Qutility, sample_transitions
from diva.ranking import RankSVM
from diva.simulator import MuJoCoSimulator
from diva.study import METHODS


@dataclasses.dataclass
class HillCarConfig:
    """Model-based DIVA on the hill car (defaults: the paper's MSS, ranker by measurement;
    see docs/hill_car.md)."""

    friction: float = 0.01
    mss_length: int = 1000  # states in the one MSS
    behaviour: str = "neutral"
    start: str = "target"  # the goal at rest
    ranker: str = "exact"  # "exact" (RankSVM) or "fast" (FastRankSVM, Nyström + primal)
    constraints: str = "sampled"
    n_pairs: int = 2000
    gamma: float = 1.0  # on states scaled to [0, 1]
    C: float = 10.0
    depth: int = 1
    episodes: int = 20
    seed: int = 0
    # Model-free DIVA (method="diva-mf"): a Qutility from random transitions.
    method: str = "diva"  # "diva" (model-based look-ahead) or "diva-mf" (Qutility)
    transitions: int = 1000  # (s, a, s') from uniform random states, random actions
    pairs: int = 500  # κ-close transition pairs ranked by utility gain (the paper's 500)
    kappa: float = 0.1  # closeness as a fraction of the state-set diameter (the paper's)
    q_gamma: float = 5.0
    q_C: float = 10.0

    def validate(self) -> None:
        """Raises `InvalidInputError` naming the first bad field."""
        check_real("friction", self.friction)  # its range is the task's to check
        check_choice("ranker", self.ranker, RANKERS)
        check_choice("method", self.method, METHODS)
        check_kappa(self.kappa)
        check_int("mss_length", self.mss_length, 2)
        for name in ("n_pairs", "depth", "episodes", "transitions", "pairs"):
            check_int(name, getattr(self, name))


def make_hill_car(config: HillCarConfig):
    """The hill-car environment of `config` (episode starts seeded by `evaluate`)."""
    return tasks.load("hill_car", "reach_top",
                      task_kwargs={"friction": config.friction, "random": config.seed})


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
    """

    env: object
    ranker: object
    sequences: list
    episodes: list[dict]
    policy: object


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
        **extra,
    }
    return result, HillCarArtifacts(env, ranker, sequences, episodes, policy)


def run_hill_car(config: HillCarConfig, progress: bool = False) -> dict:
    """The JSON-ready result of `hill_car_run` (without its artifacts)."""
    return hill_car_run(config, progress)[0]
