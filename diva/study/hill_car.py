"""The hill-car experiment (the paper's mountain car): a preset of the pipeline.

`hill_car_run` runs `diva.study.pipeline` on the hill car: one MSS from the goal with the
neutral action -> RankSVM -> greedy depth-1 look-ahead (model-based) or a Qutility from
random transitions (model-free, ``method="diva-mf"``) -> evaluation from seeded valley
starts. It returns a plain JSON-ready dict ``{"config", "episodes", "summary", "timings",
...}`` and the `Artifacts` behind it; `run_hill_car` returns the dict only.
"""

import dataclasses

from diva import tasks
from diva.baselines.pump import EnergyPump
from diva.checks import check_real
from diva.evaluation import summarize
from diva.iteration import Iterate, Run
from diva.lockstep import evaluate_policy
from diva.lookahead import GreedyPolicy, check_lookahead
from diva.mss import MAX_MSS_STATES, STARTS, murphy_sequences
from diva.qutility import sample_transitions
from diva.ranking import RankSVM
from diva.simulator import MuJoCoSimulator
from diva.study import MAX_RUNS, METHODS, check_iterations, pipeline, validate_fields
from diva.study import config_field as _field
from diva.study.sections import (
    SAMPLING_FIELDS,
    Drex,
    Iteration,
    ModelFree,
    Planning,
    Ranking,
    preset,
    sections,
)
from diva.tasks.hill_car import ACTIONS as HILL_CAR_ACTIONS


@dataclasses.dataclass
@sections(
    ranking=preset(Ranking, omit=("mirror",), gamma=1.0, C=10.0, n_pairs=2000),
    planning=preset(Planning, omit=("hold", *SAMPLING_FIELDS), depth=1),
    model_free=preset(ModelFree, omit=("q_hold", "q_mirror", "q_ranker", "q_labels",
                                       "q_action_scale", "q_pairs"),
                      help={"transitions": "diva-mf: (s, a, s') from uniform random states",
                            "pairs": "diva-mf: kappa-close transition pairs (the paper's "
                                     "500)"},
                      transitions=1000, pairs=500, kappa=0.1, q_gamma=5.0, q_C=10.0),
    iteration=preset(Iteration, omit=("iteration_steps", "event"),
                     help={"iteration_runs": "iterations: greedy runs per iteration (half "
                                             "from valley starts, half from random states)"},
                     iteration_runs=8, holdout=4),
    drex=preset(Drex))
class HillCarConfig:
    """Model-based DIVA on the hill car (defaults: the paper's MSS, ranker by measurement;
    see docs/hill_car.md)."""

    friction: float = _field(0.01, "fraction of speed lost per control step, in [0, 0.05]")
    mss_length: int = _field(1000, "states in the one MSS from the goal", minimum=2,
                             maximum=MAX_MSS_STATES)
    behaviour: str = _field("neutral", "the MSS's constant action (or 'random')",
                            choices=("random", *HILL_CAR_ACTIONS))
    start: str = _field("target", "where the MSS starts: 'target' (the goal at rest), "
                                  "'random' or 'reset'", choices=STARTS)
    episodes: int = _field(20, "evaluation episodes from seeded valley starts",
                           maximum=MAX_RUNS)
    seed: int = _field(0, "seed of everything", minimum=0)
    method: str = _field("diva", "diva: model-based look-ahead; diva-mf: model-free "
                                 "Qutility; drex: the D-REX baseline (a reward ranked from "
                                 "the energy pump's noisy clone); hand: the energy pump "
                                 "(push the way the car moves); reward: the look-ahead "
                                 "over the task's reward; random: uniform random actions",
                         choices=METHODS)

    def validate(self) -> None:
        """Raises `InvalidInputError` naming the first bad field."""
        check_real("friction", self.friction)  # its range is the task's to check
        validate_fields(self)
        self.ranking.check()
        self.iteration.check()
        self.model_free.check()
        self.drex.check()
        # Sizes, before any work: the look-ahead tree and the ranking problem.
        check_lookahead(3, self.depth, 1)
        self.ranking.check_constraints([self.mss_length])
        if self.method == "diva-mf":
            self.model_free.check_pairs()
        check_iterations(self)


def make_hill_car(config: HillCarConfig):
    """The hill-car environment of `config` (episode starts seeded by `evaluate`)."""
    return tasks.load("hill_car", "reach_top",
                      task_kwargs={"friction": config.friction, "random": config.seed})


class HillCarTask(pipeline.Task):
    """The hill car's parts of the pipeline: the MSS from the goal, greedy runs from
    valley starts and random states to the goal, transitions from uniform random states,
    evaluation from seeded valley starts."""

    event = "goal"
    rollout_starts = (None, "random")  # valley starts, uniformly random states
    seed_ranges = (2**30, 0)

    def __init__(self, config: HillCarConfig, env=None,
                 world: MuJoCoSimulator | None = None):
        self.config, self.seed = config, config.seed
        self.env = make_hill_car(config) if env is None else env
        # Built once and handed along: the environment's own step (the task applies the
        # actions) for the MSS and the transitions; the nominal model for the look-ahead.
        self.world = MuJoCoSimulator.from_env(self.env, through_task=True) if world is None \
            else world

    def sequences(self):
        c = self.config
        return murphy_sequences(self.env, n=1, length=c.mss_length, behaviour=c.behaviour,
                                start=c.start, seed=c.seed, simulator=self.world)

    def greedy_runs(self, utility, count, seed, start):
        done = evaluate_policy(self.env, GreedyPolicy(self.env, utility,
                                                      depth=self.config.depth),
                               episodes=count, seed=seed, record=True, starts=start)
        return [Run(e["states"][: e["first_success"] + 1], True) if e["reached"]
                else Run(e["states"], False) for e in done]

    def qutility_data(self, model_free):
        transitions = sample_transitions(self.env, model_free.transitions, seed=self.seed,
                                         simulator=self.world)
        return transitions, {"n_actions": len(self.env.task.actions),
                             "random_state": self.seed}

    def episodes(self, policy, record, progress):
        return evaluate_policy(self.env, policy, episodes=self.config.episodes,
                               seed=self.seed, record=record, progress=progress)

    demonstrator_name = "energy pump (hand)"

    def demonstrator(self, env):
        return EnergyPump(env)


def iterate_hill_car_utility(env, config: HillCarConfig, ranker, sequences,
                             progress: bool = False, stop: bool = True) -> list[Iterate]:
    """Rank policy iteration from the plain utility `ranker` (`diva.iteration`): greedy
    runs from valley starts and uniformly random states, a fixed held-out set of valley
    starts, the goal as the event. Every start is seeded from `config.seed` above 2**31,
    apart from the evaluation's seeds."""
    return pipeline.iterate(HillCarTask(config, env), config.ranking, config.iteration,
                            ranker, sequences, stop=stop, progress=progress)


def learn_hill_car_utility(env, config: HillCarConfig,
                           simulator: MuJoCoSimulator | None = None) -> tuple[RankSVM, list]:
    """The MSS of `config` on `env` (through `simulator`, the environment's own
    ``through_task`` simulator, if given) and the ranker fitted to it."""
    learned = pipeline.learn(HillCarTask(config, env, simulator), config.ranking)
    return learned.ranker, learned.sequences


TASK = "hill_car/reach_top"


def hill_car_run(config: HillCarConfig, seed: int | None = None, *, record: bool = False,
                 progress: bool = False) -> tuple[dict, pipeline.Artifacts]:
    """Learns a utility and evaluates the greedy policy (`seed`: instead of
    `config.seed`).

    Returns ``(result, artifacts)``: the JSON-ready result (`diva.study.pipeline.result`:
    ``{"task", "config", "episodes", "summary", "timings", "utility", "transitions"}``)
    and the `diva.study.pipeline.Artifacts` behind it; with `record`, the artifacts'
    episodes hold their states and actions.
    """
    if seed is not None:
        config = dataclasses.replace(config, seed=seed)
    config.validate()
    task = HillCarTask(config)
    out = pipeline.run(task, method=config.method, ranking=config.ranking,
                       planning=config.planning, iteration=config.iteration,
                       model_free=config.model_free, drex=config.drex, record=record,
                       progress=progress)
    result = pipeline.result(TASK, dataclasses.asdict(config), out,
                             ("seed", "steps", "success", "return"), summarize(out.episodes))
    return result, pipeline.artifacts(task, out)


def run_hill_car(config: HillCarConfig, progress: bool = False) -> dict:
    """The JSON-ready result of `hill_car_run` (without its artifacts)."""
    return hill_car_run(config, progress=progress)[0]
