"""DIVA on `dm_control.suite` tasks, unchanged, scored by the suite's own reward.

`suite_run` is the pipeline: Murphy sequences from near the task's target (the neutral
fall, and each other action held constant) -> RankSVM -> greedy look-ahead through the
suite's own physics -> evaluation episodes from the suite's starts (or from hanging
straight down), reporting the suite's episode return beside success reached/held. The
hand-made `EnergyPumpLQR` runs on the same actions as the reference (``method="hand"``).
"""

import dataclasses
import time

import numpy as np

from diva import tasks
from diva.actions import action_table, state_vector
from diva.baselines.energy_lqr import EnergyPumpLQR
from diva.baselines.yardsticks import NeutralPolicy, RandomPolicy, RewardPlanner
from diva.checks import check_real
from diva.errors import InvalidInputError
from diva.evaluation import evaluate, summarize
from diva.fast_ranking import RANKERS, make_ranker
from diva.hooks import hook
from diva.iteration import (
    EVENTS,
    MAX_ITERATION_RUNS,
    Iterate,
    IterationSettings,
    Run,
    best_iterate,
    iteration_record,
    mss_pairs,
    rank_iteration,
)
from diva.lookahead import MAX_HOLD, GreedyPolicy, check_lookahead
from diva.mss import MAX_MSS_STATES, murphy_sequences, neutral_action, set_start
from diva.ranking import CONSTRAINTS, check_constraint_count, constraint_count
from diva.simulator import MuJoCoSimulator
from diva.study import (
    ITERATION_SEED,
    MAX_RUNS,
    check_iterations,
    iterations_field,
    validate_fields,
)
from diva.study import config_field as _field
from diva.tasks.generic import factory_function
from diva.tasks.suite import actuator_count, check_suite_task, hanging_state

RECIPES = ("falls", "random", "goal")
STARTS = ("suite", "hanging")
SUITE_METHODS = ("diva", "hand", "reward", "random", "neutral")
# The hand controller's tasks (one actuator, a swing-up to upright at rest).
HAND_DOMAINS = ("pendulum", "cartpole", "acrobot")


@dataclasses.dataclass
class SuiteConfig:
    """Model-based DIVA on an adapted suite task (defaults chosen on the pendulum on
    selection seeds, see docs/suite.md)."""

    domain: str = _field("pendulum", "suite domain")
    task: str = _field("swingup", "suite task")
    env: str = _field("", "a user environment factory module:function instead of a suite "
                          "task: called with random=SEED, it returns a dm_control "
                          "Environment (a task without hooks is adapted from its model)")
    method: str = _field("diva", "diva: the greedy look-ahead on the learned utility; hand: "
                                 "the energy-pump + LQR controller on the same actions "
                                 "(pendulum, cartpole, acrobot); reward: the same look-ahead "
                                 "scoring each action by the task's reward summed over its "
                                 "held steps; random: uniform "
                                 "random actions; neutral: always the all-zero control",
                         choices=SUITE_METHODS)
    recipe: str = _field("falls", "falls: the neutral fall and every other action held, from "
                                  "near the target; random: random actions from random "
                                  "states (the paper's bicycle recipe); goal: random actions "
                                  "from random goal states, each sequence until the success "
                                  "region is left", choices=RECIPES)
    mss_length: int = _field(1000, "states of the neutral fall (recipe falls) or of each "
                                   "random sequence (recipe random; recipe goal: at most)",
                             minimum=2,
                             maximum=MAX_MSS_STATES)
    push_length: int = _field(300, "states of each non-neutral constant-action sequence "
                                   "from near the target (0: the neutral fall only)",
                              minimum=0, maximum=MAX_MSS_STATES)
    random_mss: int = _field(20, "recipes random and goal: number of sequences",
                             maximum=MAX_MSS_STATES)
    perturbation: float = _field(0.01, "noise of the near-target start, in state units",
                                 check=lambda v: check_real("perturbation", v, 0.0))
    ranker: str = _field("exact", "exact kernel RankSVM or the Nyström FastRankSVM",
                         choices=RANKERS)
    constraints: str = _field("sampled", "which MSS pairs become ranking constraints",
                              choices=CONSTRAINTS)
    n_pairs: int = _field(3000, "sampled earlier-later pairs", flag="rank-pairs")
    gamma: float = _field(2.0, "Gaussian kernel width on [0, 1]-scaled states")
    C: float = _field(10.0, "cost of a violated ranking constraint")
    mirror: bool = _field(True, "also rank the mirror images (the task's symmetry)")
    depth: int = _field(1, "look-ahead depth")
    hold: int = _field(20, "control steps each look-ahead action is held", maximum=MAX_HOLD)
    episodes: int = _field(10, "evaluation episodes (seeds seed .. seed + episodes - 1)",
                           maximum=MAX_RUNS)
    starts: str = _field("suite", "suite: the task's own initialize_episode; hanging: "
                                  "straight down at rest", choices=STARTS)
    seed: int = _field(0, "seed of everything", minimum=0)
    # Rank policy iteration (method="diva"): U improved from the greedy policy's own runs.
    iterations: int = iterations_field()
    event: str = _field("auto", "iterations: what a run's steps count to: goal (entering "
                                "the success region), fall (leaving it), auto (fall for "
                                "balance tasks, else goal)", choices=("auto", *EVENTS))
    iteration_runs: int = _field(8, "iterations: greedy runs per iteration (half from the "
                                    "suite's starts, half from near the target)",
                                 maximum=MAX_ITERATION_RUNS)
    holdout: int = _field(4, "iterations: held-out suite starts that decide when to stop",
                          maximum=MAX_ITERATION_RUNS)
    iteration_steps: int = _field(500, "iterations: step limit of each greedy run",
                                  maximum=MAX_MSS_STATES)

    def validate(self) -> None:
        """Raises `InvalidInputError` naming the first bad field."""
        if self.env:
            factory_function(self.env)  # importable, before any work
        else:
            check_suite_task(self.domain, self.task)
        validate_fields(self)
        if self.method == "hand" and (self.env or self.domain not in HAND_DOMAINS):
            raise InvalidInputError(f"method 'hand' drives {', '.join(HAND_DOMAINS)} only, "
                                    f"got {self.name}")
        if self.starts == "hanging" and (self.env or self.domain not in HAND_DOMAINS):
            raise InvalidInputError(f"starts 'hanging' is defined for {', '.join(HAND_DOMAINS)}"
                                    f" only, got {self.name}")
        check_iterations(self)
        if self.push_length == 1:
            raise InvalidInputError("push_length must be 0 (none) or >= 2 states, got 1")
        for name in ("gamma", "C"):
            check_real(name, getattr(self, name), 0.0, low_open=True)
        if not self.env:  # a user environment's sizes are checked once it is built
            self.check_sizes(3 ** actuator_count(self.domain, self.task))

    @property
    def name(self) -> str:
        """``domain/task``, or the user environment factory."""
        return self.env or f"{self.domain}/{self.task}"

    def check_sizes(self, n_actions: int) -> None:
        """The look-ahead and the ranking constraints within bounds, with `n_actions`
        actions (3 per actuator, every combination); before any work."""
        check_lookahead(n_actions, self.depth, self.hold)
        lengths = ([self.mss_length] * self.random_mss if self.recipe in ("random", "goal")
                   else [self.mss_length]
                   + [self.push_length] * (n_actions - 1) * bool(self.push_length))
        check_constraint_count(constraint_count(lengths, self.constraints, self.n_pairs)
                               * (2 if self.mirror else 1), self.ranker)


def suite_sequences(env, config: SuiteConfig, world: MuJoCoSimulator) -> list[np.ndarray]:
    """The Murphy sequences of `config` on `env` (through `world`, its own step)."""
    common = {"seed": config.seed, "simulator": world}
    if config.recipe == "random":
        return murphy_sequences(env, n=config.random_mss, length=config.mss_length,
                                behaviour="random", start="random", **common)
    if config.recipe == "goal":
        success = hook(env.task, "success", needed_for="recipe 'goal'")
        return murphy_sequences(env, n=config.random_mss, length=config.mss_length,
                                behaviour="random", start="goal",
                                stop_when=lambda physics: not success(physics), **common)
    names, controls = action_table(env)
    neutral = neutral_action(names, controls)
    sequences = murphy_sequences(env, n=1, length=config.mss_length, behaviour=neutral,
                                 start="near_target", perturbation=config.perturbation,
                                 **common)
    if config.push_length:
        # Held from the target, a constant push spins the system up: every state it
        # reaches (fast spins included) is worse than the target at rest.
        for action in range(len(names)):
            if action != neutral:
                sequences += murphy_sequences(env, n=1, length=config.push_length,
                                              behaviour=action, start="near_target",
                                              perturbation=config.perturbation, **common)
    return sequences


def event_kind(config: SuiteConfig) -> str:
    """The iteration's event: `config.event`, or for "auto" the fall (leaving the
    success region) on balance tasks and the goal (entering it) on the others."""
    if config.event != "auto":
        return config.event
    return "fall" if config.task.startswith("balance") else "goal"


def _greedy_run(env, policy, seed: int, start, steps: int, kind: str) -> Run:
    """One greedy run from the seeded reset (then `start`, if given) until the event —
    the success region entered ("goal") or left ("fall") — or `steps` or the suite's
    time limit."""
    success = hook(env.task, "success", needed_for="rank iteration")
    _, controls = action_table(env)
    env.task.random.seed(seed)
    time_step = env.reset()
    if start is not None:
        set_start(env, start, np.random.default_rng(seed))
    states = [state_vector(env)]
    for _ in range(steps):
        time_step = env.step(controls[int(policy(time_step))])
        states.append(state_vector(env))
        inside = success(env.physics)
        if inside == (kind == "goal"):
            return Run(np.array(states), True)
        if time_step.last():
            break
    return Run(np.array(states), False)


def iterate_suite_utility(env, config: SuiteConfig, ranker, sequences, symmetry,
                          stop: bool = True) -> list[Iterate]:
    """Rank policy iteration (`diva.iteration`) from the plain utility `ranker`: greedy
    runs from the suite's own seeded starts and from near the target, a fixed held-out
    set of suite starts; seeds drawn from `config.seed` above 2**31."""
    kind = event_kind(config)
    rng = np.random.default_rng([config.seed, 1])
    holdout_seed = ITERATION_SEED + int(rng.integers(2**29))

    def runs(utility, count, seed, start=None):
        policy = GreedyPolicy(env, utility, depth=config.depth, hold=config.hold)
        return [_greedy_run(env, policy, seed + i, start, config.iteration_steps, kind)
                for i in range(count)]

    def rollouts(utility, k):
        seed = ITERATION_SEED + 2**29 + int(np.random.default_rng([config.seed, 2, k])
                                        .integers(2**29))
        half = config.iteration_runs // 2
        return (runs(utility, half, seed)
                + runs(utility, config.iteration_runs - half, seed + half, "near_target"))

    def fit(b, w):
        return make_ranker(config.ranker, gamma=config.gamma, C=config.C,
                           random_state=config.seed, symmetry=symmetry).fit_pairs(b, w)

    # Mirroring doubles every constraint: fewer pairs, within the exact ranker's 6,000.
    settings = IterationSettings(runs=config.iteration_runs, holdout=config.holdout,
                                 local_pairs=1000, global_pairs=1000, mss_pairs=800)
    return rank_iteration(
        ranker, mss_pairs(sequences, config.constraints, config.n_pairs, rng),
        rollouts=rollouts,
        holdout=lambda utility: runs(utility, config.holdout, holdout_seed), fit=fit,
        kind=kind, iterations=config.iterations,
        transitions=sum(len(q) - 1 for q in sequences), settings=settings, rng=rng,
        stop=stop)


@dataclasses.dataclass
class SuiteArtifacts:
    """What a suite run learned and did (for recordings): the environment, the fitted
    utility (None for the hand controller), its sequences, the episodes, the policy."""

    env: object
    ranker: object
    sequences: list
    episodes: list[dict]
    policy: object
    history: list | None = None


def summarize_suite(episodes: list[dict]) -> dict:
    """`summarize` plus the suite's numbers: mean and sd of the episode return, episodes
    that reached / held the goal, and the median first step at the goal."""
    returns = np.array([e["return"] for e in episodes])
    first = [e["first_success"] for e in episodes if e["first_success"] is not None]
    return {**summarize(episodes),
            "mean_return": float(returns.mean()), "sd_return": float(returns.std(ddof=1))
            if len(returns) > 1 else 0.0,
            "reached": int(sum(e["reached"] for e in episodes)),
            "held": int(sum(e["success"] for e in episodes)),
            "median_first_success": float(np.median(first)) if first else None}


def make_suite_env(config: SuiteConfig):
    """The environment of `config` — the suite task, or the user's factory — with diva's
    hooks; raises `InvalidInputError` (one line) for a task whose goal region is not
    known, or whose look-ahead is too large, before any work."""
    config.validate()
    if config.env:
        env = tasks.load_factory(config.env, seed=config.seed)
        config.check_sizes(len(action_table(env)[0]))
        return env
    return tasks.load(config.domain, config.task, task_kwargs={"random": config.seed})


def suite_run(config: SuiteConfig, progress: bool = False, record: bool = False,
              env=None) -> tuple[dict, SuiteArtifacts]:
    """Learns a utility on the suite task of `config` and evaluates the greedy policy (or
    runs a yardstick). `env`: the environment `make_suite_env(config)` built, if the
    caller has it (else it is built here). Returns ``(result, artifacts)``; the result is
    JSON-ready: ``{"config", "episodes", "summary", "timings", "utility"}``."""
    if env is None:
        env = make_suite_env(config)
    t0 = time.perf_counter()
    ranker, sequences, history, extra = None, [], None, {}
    if config.method == "diva":
        world = MuJoCoSimulator.from_env(env, through_task=True)
        sequences = suite_sequences(env, config, world)
        symmetry = hook(env.task, "symmetry") if config.mirror else None
        ranker = make_ranker(config.ranker, gamma=config.gamma, C=config.C,
                             constraints=config.constraints, n_pairs=config.n_pairs,
                             random_state=config.seed, symmetry=symmetry).fit(sequences)
        extra["transitions"] = sum(len(q) - 1 for q in sequences)
        if config.iterations:
            history = iterate_suite_utility(env, config, ranker, sequences, symmetry)
            ranker = best_iterate(history).utility
            extra = iteration_record(history)
        policy = GreedyPolicy(env, ranker, depth=config.depth, hold=config.hold)
    elif config.method == "reward":
        policy = RewardPlanner(env, depth=config.depth, hold=config.hold)
    elif config.method == "random":
        policy = RandomPolicy(env, seed=config.seed)
    elif config.method == "neutral":
        policy = NeutralPolicy(env)
    else:
        policy = EnergyPumpLQR(env)
    t1 = time.perf_counter()
    starts = (None if config.starts == "suite"
              else [hanging_state(config.domain)] * config.episodes)
    episodes = evaluate(env, policy, episodes=config.episodes, seed=config.seed,
                        record=record, progress=progress, starts=starts)
    t2 = time.perf_counter()
    result = {
        "config": {"suite_task": config.name,
                   **dataclasses.asdict(config)},
        "episodes": [{k: e[k] for k in ("seed", "steps", "success", "reached",
                                        "first_success", "return")} for e in episodes],
        "summary": summarize_suite(episodes),
        "timings": {"learn_s": t1 - t0, "evaluate_s": t2 - t1},
        "utility": None if ranker is None else {
            "sequences": len(sequences), "states": int(sum(len(s) for s in sequences)),
            "constraints": ranker.n_constraints_},
        **extra,
    }
    return result, SuiteArtifacts(env, ranker, sequences, episodes, policy, history)
