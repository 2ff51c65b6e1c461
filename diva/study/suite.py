"""DIVA on `dm_control.suite` tasks, unchanged, scored by the suite's own reward.

`suite_run` runs `diva.study.pipeline` on a suite task (a preset: `SuiteConfig` and
`SuiteTask`): Murphy sequences from near the task's target (the neutral fall, and each
other action held constant; or random actions from random or goal states) -> RankSVM ->
greedy look-ahead (or a sampling planner over continuous controls, `diva.planning`)
through the suite's own physics -> evaluation episodes from the suite's starts (or from hanging
straight down), reporting the suite's episode return beside success reached/held. The
hand-made `EnergyPumpLQR` runs on the same actions as the reference (``method="hand"``).
"""

import dataclasses
import time

import numpy as np
from dm_control.rl import control

from diva import tasks
from diva.actions import action_table, state_vector
from diva.baselines.energy_lqr import EnergyPumpLQR
from diva.baselines.yardsticks import NeutralPolicy, RandomPolicy, RewardPlanner
from diva.checks import check_real
from diva.errors import InvalidInputError
from diva.evaluation import evaluate, policy_step, summarize
from diva.features import feature_indices, select_symmetry, state_names
from diva.hooks import hook
from diva.iteration import Iterate, IterationSettings, Run
from diva.mss import (
    MAX_MSS_STATES,
    MAX_PERTURBATION,
    murphy_sequences,
    neutral_action,
    set_start,
)
from diva.ranking import check_constraint_count, constraint_count
from diva.simulator import MuJoCoSimulator
from diva.study import MAX_RUNS, check_iterations, pipeline, validate_fields
from diva.study import config_field as _field
from diva.study.sections import Iteration, Planning, Ranking, preset, sections
from diva.tasks.generic import factory_function
from diva.tasks.suite import actuator_count, check_suite_task, hanging_state

RECIPES = ("falls", "random", "goal")
UNTIL = ("fall", "length")  # what ends a goal-recipe sequence
STARTS = ("suite", "hanging")
SUITE_METHODS = ("diva", "hand", "reward", "random", "neutral")
# The hand controller's tasks (one actuator, a swing-up to upright at rest).
HAND_DOMAINS = ("pendulum", "cartpole", "acrobot")


@dataclasses.dataclass
@sections(
    ranking=preset(Ranking, n_pairs=3000, gamma=2.0, C=10.0, mirror=True),
    planning=preset(Planning, depth=1, hold=20),
    iteration=preset(Iteration, maximum={"iteration_steps": MAX_MSS_STATES},
                     help={"iteration_runs": "iterations: greedy runs per iteration (half "
                                             "from the suite's starts, half from near the "
                                             "target)",
                           "holdout": "iterations: held-out suite starts that decide when "
                                      "to stop",
                           "event": "iterations: what a run's steps count to: goal "
                                    "(entering the success region), fall (leaving it), "
                                    "auto (fall for balance tasks, else goal)"},
                     iteration_runs=8, holdout=4, iteration_steps=500))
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
    until: str = _field("fall", "recipe goal: what ends a sequence: leaving the success "
                                "region (fall), or its length (the fall and what follows "
                                "it: a wider utility)", choices=UNTIL)
    push_length: int = _field(300, "states of each non-neutral constant-action sequence "
                                   "from near the target (0: the neutral fall only)",
                              minimum=0, maximum=MAX_MSS_STATES)
    random_mss: int = _field(20, "recipes random and goal: number of sequences",
                             maximum=MAX_MSS_STATES)
    neutral_mss: int = _field(0, "recipe goal: zero-control sequences from goal states, "
                                 "beside the random ones (the fall doing nothing)",
                              minimum=0, maximum=MAX_MSS_STATES)
    perturbation: float = _field(0.01, "noise of the near-target start, in state units",
                                 check=lambda v: check_real("perturbation", v, 0.0,
                                                            MAX_PERTURBATION))
    features: tuple[str, ...] | None = _field(
        None, "state components the utility sees, comma list of the task's state names "
        "(all: every one), e.g. all but a horizontal position no value depends on; the "
        "planner simulates the full state")
    episodes: int = _field(10, "evaluation episodes (seeds seed .. seed + episodes - 1)",
                           maximum=MAX_RUNS)
    starts: str = _field("suite", "suite: the task's own initialize_episode; hanging: "
                                  "straight down at rest", choices=STARTS)
    seed: int = _field(0, "seed of everything", minimum=0)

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
        if self.recipe != "goal" and (self.until != "fall" or self.neutral_mss):
            raise InvalidInputError(f"until and neutral_mss apply to recipe 'goal' only, "
                                    f"not to recipe {self.recipe!r}")
        if self.push_length == 1:
            raise InvalidInputError("push_length must be 0 (none) or >= 2 states, got 1")
        self.ranking.check()
        self.iteration.check()
        if not self.env:  # a user environment's sizes are checked once it is built
            self.check_sizes(3 ** actuator_count(self.domain, self.task))

    @property
    def name(self) -> str:
        """``domain/task``, or the user environment factory."""
        return self.env or f"{self.domain}/{self.task}"

    def check_sizes(self, n_actions: int) -> None:
        """The planner and the ranking constraints within bounds, with `n_actions`
        actions (3 per actuator, every combination); before any work."""
        self.planning.check(n_actions)
        lengths = ([self.mss_length] * (self.random_mss + self.neutral_mss)
                   if self.recipe in ("random", "goal")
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
        stop = None if config.until == "length" else (lambda physics: not success(physics))
        sequences = murphy_sequences(env, n=config.random_mss, length=config.mss_length,
                                     behaviour="random", start="goal", stop_when=stop,
                                     **common)
        if config.neutral_mss:  # their own seed: the random sequences stay as they were
            sequences += murphy_sequences(env, n=config.neutral_mss,
                                          length=config.mss_length, behaviour="neutral",
                                          start="goal", stop_when=stop, simulator=world,
                                          seed=np.random.default_rng((config.seed, 1)))
        return sequences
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
        _, time_step = policy_step(env, policy, controls, time_step)
        states.append(state_vector(env))
        inside = success(env.physics)
        if inside == (kind == "goal"):
            return Run(np.array(states), True)
        if time_step.last():
            break
    return Run(np.array(states), False)


class SuiteTask(pipeline.Task):
    """A suite task's parts of the pipeline: the recipe's MSS, greedy runs from the
    suite's own starts and from near the target to the event, evaluation episodes from the
    suite's starts (or hanging straight down) scored by the suite's return."""

    rollout_starts = (None, "near_target")  # the suite's seeded starts, near the target
    # Mirroring doubles every constraint: fewer pairs, within the exact ranker's 6,000.
    iteration_settings = IterationSettings(local_pairs=1000, global_pairs=1000,
                                           mss_pairs=800)

    def __init__(self, config: SuiteConfig, env):
        self.config, self.env, self.seed = config, env, config.seed
        self.event = event_kind(config)
        self.features = None
        symmetry = hook(env.task, "symmetry") if config.mirror else None
        if config.features is not None:
            self.features = feature_indices(state_names(env.task), config.features)
            symmetry = select_symmetry(symmetry, self.features)
        self.symmetry = symmetry

    def sequences(self):
        # The environment's own step, built here: a yardstick never needs it.
        world = MuJoCoSimulator.from_env(self.env, through_task=True)
        return suite_sequences(self.env, self.config, world)

    def greedy_runs(self, utility, count, seed, start):
        c = self.config
        policy = pipeline.make_planner(self.env, utility, c.planning, c.seed)
        return [_greedy_run(self.env, policy, seed + i, start, c.iteration_steps, self.event)
                for i in range(count)]

    def episodes(self, policy, record, progress):
        c = self.config
        starts = (None if c.starts == "suite"
                  else [hanging_state(c.domain)] * c.episodes)
        return evaluate(self.env, policy, episodes=c.episodes, seed=c.seed, record=record,
                        progress=progress, starts=starts)


def iterate_suite_utility(env, config: SuiteConfig, ranker, sequences,
                          stop: bool = True) -> list[Iterate]:
    """Rank policy iteration (`diva.iteration`) from the plain utility `ranker`: greedy
    runs from the suite's own seeded starts and from near the target, a fixed held-out
    set of suite starts; seeds drawn from `config.seed` above 2**31."""
    return pipeline.iterate(SuiteTask(config, env), config.ranking, config.iteration,
                            ranker, sequences, stop=stop)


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
    known, or whose planner is too large, before any work."""
    config.validate()
    if config.env:
        env = tasks.load_factory(config.env, seed=config.seed)
        config.check_sizes(len(action_table(env)[0]))
    else:
        env = tasks.load(config.domain, config.task, task_kwargs={"random": config.seed})
    if config.features is not None:  # names known once the task is built
        feature_indices(state_names(env.task), config.features)
    # A sampling plan's physics steps, with the task's own physics steps per control step.
    config.planning.check(len(action_table(env)[0]),
                          control.compute_n_steps(env.control_timestep(),
                                                  env.physics.timestep()))
    return env


def yardstick(env, config: SuiteConfig):
    """The policy of a yardstick method of `config` (reward, random, neutral, hand) on
    `env`: the same actions, look-ahead and starts as DIVA's."""
    if config.method == "reward":
        if config.planner != "greedy":
            return pipeline.make_planner(env, None, config.planning, config.seed,
                                         objective="reward")
        return RewardPlanner(env, depth=config.depth, hold=config.hold)
    if config.method == "random":
        return RandomPolicy(env, seed=config.seed)
    if config.method == "neutral":
        return NeutralPolicy(env)
    return EnergyPumpLQR(env)


def suite_run(config: SuiteConfig, progress: bool = False, record: bool = False,
              env=None) -> tuple[dict, pipeline.Artifacts]:
    """Learns a utility on the suite task of `config` and evaluates the greedy policy (or
    runs a yardstick). `env`: the environment `make_suite_env(config)` built, if the
    caller has it (else it is built here). Returns ``(result, artifacts)``; the result is
    JSON-ready: ``{"config", "episodes", "summary", "timings", "utility"}``."""
    if env is None:
        env = make_suite_env(config)
    task = SuiteTask(config, env)
    if config.method == "diva":
        out = pipeline.run(task, method="diva", ranking=config.ranking,
                           planning=config.planning, iteration=config.iteration,
                           record=record, progress=progress)
        learned, episodes, policy = out.learned, out.episodes, out.policy
        ranker, sequences, history = learned.chosen, learned.sequences, learned.history
        extra = learned.record or {"transitions": learned.transitions}
        timings = {"learn_s": out.timings["learn_s"], "evaluate_s": out.timings["evaluate_s"]}
    else:
        ranker, sequences, history, extra = None, [], None, {}
        t0 = time.perf_counter()
        policy = yardstick(env, config)
        t1 = time.perf_counter()
        episodes = task.episodes(policy, record, progress)
        timings = {"learn_s": t1 - t0, "evaluate_s": time.perf_counter() - t1}
    result = {
        "config": {"suite_task": config.name,
                   **dataclasses.asdict(config)},
        "episodes": [{k: e[k] for k in ("seed", "steps", "success", "reached",
                                        "first_success", "return")} for e in episodes],
        "summary": summarize_suite(episodes),
        "timings": timings,
        "utility": None if ranker is None else {
            "sequences": len(sequences), "states": int(sum(len(s) for s in sequences)),
            "constraints": ranker.n_constraints_},
        **extra,
    }
    return result, pipeline.Artifacts(env, ranker, sequences, episodes, policy, history)
