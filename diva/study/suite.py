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
import math

import numpy as np
from dm_control.rl import control

from diva import tasks
from diva.actions import action_table, check_action_count, state_vector
from diva.baselines.energy_lqr import EnergyPumpLQR
from diva.baselines.yardsticks import NeutralPolicy, RandomPolicy
from diva.checks import check_real
from diva.errors import InvalidInputError
from diva.evaluation import begin_episode, evaluate, policy_step, summarize
from diva.features import feature_indices, select_symmetry, state_names
from diva.hooks import hook
from diva.iteration import Iterate, IterationSettings, Run
from diva.mss import (
    MAX_MSS_STATES,
    MAX_PERTURBATION,
    murphy_sequences,
    neutral_action,
)
from diva.simulator import MuJoCoSimulator
from diva.study import MAX_RUNS, YARDSTICKS, check_iterations, pipeline, validate_fields
from diva.study import command_line as study_command_line
from diva.study import config_field as _field
from diva.study.sections import (
    SAMPLING_FIELDS,
    Drex,
    Iteration,
    Planning,
    Ranking,
    preset,
    sections,
)
from diva.tasks import suite as suite_tasks
from diva.tasks.generic import factory_function
from diva.tasks.suite import (
    actuator_count,
    check_suite_task,
    declared_settings,
    hanging_state,
)

RECIPES = ("falls", "random", "goal")
UNTIL = ("fall", "length")  # what ends a goal-recipe sequence
STARTS = ("suite", "hanging")
SUITE_METHODS = ("diva", "hand", "reward", "random", "neutral", "drex")
# The hand controller's tasks (one actuator, a swing-up to upright at rest).
HAND_DOMAINS = ("pendulum", "cartpole", "acrobot")


@dataclasses.dataclass
@sections(
    ranking=preset(Ranking, n_pairs=3000, gamma=2.0, C=10.0, mirror=True),
    planning=preset(Planning, depth=1, hold=20, planner="sampling", horizon=20, knots=4),
    iteration=preset(Iteration, maximum={"iteration_steps": MAX_MSS_STATES},
                     help={"iteration_runs": "iterations: greedy runs per iteration (half "
                                             "from the suite's starts, half from near the "
                                             "target)",
                           "holdout": "iterations: held-out suite starts that decide when "
                                      "to stop",
                           "event": "iterations: what a run's steps count to: goal "
                                    "(entering the success region), fall (leaving it), "
                                    "auto (fall for balance tasks, else goal)"},
                     iteration_runs=8, holdout=4, iteration_steps=500),
    drex=preset(Drex, help={"drex_demos": "drex: demonstrator episodes from the suite's "
                                          "starts (the hand controller on pendulum, "
                                          "cartpole and acrobot; elsewhere the reward "
                                          "planner)"}))
class SuiteConfig:
    """Model-based DIVA on an adapted suite task. The defaults are the goal recipe —
    random actions from goal states, each sequence run to its length, beside zero-control
    falls — with the sampling planner: one setting for every task, chosen over the suite
    table on selection seeds (docs/suite_default.md). `recipe_config(domain=, task=)` adds
    the settings a task declares (`diva.tasks.suite.DECLARED`), as ``diva suite`` does;
    built directly, the config has none. The paper's recipes are named bases
    (`recipe_config("falls")`, ``"random"``)."""

    domain: str = _field("pendulum", "suite domain")
    task: str = _field("swingup", "suite task")
    env: str = _field("", "a user environment factory module:function instead of a suite "
                          "task: the module is imported (its code runs) from the installed "
                          "packages or the working folder, the function called with "
                          "random=SEED returns a dm_control Environment (a task without "
                          "hooks is adapted from its model)")
    method: str = _field("diva", "diva: the planner on the learned utility; hand: "
                                 "the energy-pump + LQR controller on the same actions "
                                 "(pendulum, cartpole, acrobot); reward: the same planner "
                                 "scoring each plan by the task's reward summed along it "
                                 "instead of by U; random: uniform "
                                 "random actions; neutral: always the all-zero control",
                         choices=SUITE_METHODS)
    recipe: str = _field("goal", "falls: the neutral fall and every other action held, from "
                                  "near the target; random: random actions from random "
                                  "states (the paper's bicycle recipe); goal: random actions "
                                  "from random goal states (each sequence until the success "
                                  "region is left, or to its length: --until)",
                         choices=RECIPES)
    mss_length: int = _field(40, "states of the neutral fall (recipe falls) or of each "
                                   "random sequence (recipe random; recipe goal: at most)",
                             minimum=2,
                             maximum=MAX_MSS_STATES)
    until: str = _field("length", "recipe goal: what ends a sequence: leaving the success "
                                "region (fall), or its length (the fall and what follows "
                                "it: a wider utility)", choices=UNTIL)
    push_length: int = _field(0, "states of each non-neutral constant-action sequence "
                                 "from near the target (recipe falls; 0: the neutral fall "
                                 "only), or of each single-actuator push from a goal state "
                                 "(recipe goal; 2 per actuator; 0: none)",
                              minimum=0, maximum=MAX_MSS_STATES)
    random_mss: int = _field(100, "recipes random and goal: number of sequences",
                             maximum=MAX_MSS_STATES)
    neutral_mss: int = _field(10, "recipe goal: zero-control sequences from goal states, "
                                 "beside the random ones (the fall doing nothing)",
                              minimum=0, maximum=MAX_MSS_STATES)
    neutral_length: int = _field(0, "recipe goal: states of each zero-control sequence (0: "
                                    "--mss-length; longer: the fall doing nothing reaches "
                                    "farther from the goal than random actions do)",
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
        if not self.env:
            check_suite_task(self.domain, self.task)
        validate_fields(self)
        if self.method == "hand" and (self.env or self.domain not in HAND_DOMAINS):
            raise InvalidInputError(f"method 'hand' drives {', '.join(HAND_DOMAINS)} only, "
                                    f"got {self.name}")
        if self.starts == "hanging" and (self.env or self.domain not in HAND_DOMAINS):
            raise InvalidInputError(f"starts 'hanging' is defined for {', '.join(HAND_DOMAINS)}"
                                    f" only, got {self.name}")
        check_iterations(self)
        self.drex.check()
        if self.push_length == 1:
            raise InvalidInputError("push_length must be 0 (none) or >= 2 states, got 1")
        self.ranking.check()
        self.iteration.check()
        if self.env:  # last: importing the user's module runs its code
            factory_function(self.env)
        else:  # a user environment's sizes are checked once it is built
            try:
                n_actions = check_action_count(actuator_count(self.domain, self.task))
            except InvalidInputError as error:
                raise InvalidInputError(f"{self.name}: {error}") from None
            self.check_sizes(n_actions)

    @property
    def name(self) -> str:
        """``domain/task``, or the user environment factory."""
        return self.env or f"{self.domain}/{self.task}"

    def check_sizes(self, n_actions: int, n_sub_steps: int = 1) -> None:
        """The planner and the ranking constraints within bounds, with `n_actions`
        actions (3 per actuator, every combination) and `n_sub_steps` physics steps per
        control step; before any work. The random, neutral and hand yardsticks plan
        nothing and rank nothing: only the table's size binds them."""
        if self.method not in ("diva", "reward", "drex"):
            return
        self.planning.check(n_actions, n_sub_steps)
        if self.method != "diva":
            return
        lengths = ([self.mss_length] * self.random_mss if self.recipe == "random"
                   else [self.mss_length] * self.random_mss
                   + [self.neutral_length or self.mss_length] * self.neutral_mss
                   + [self.push_length] * _push_count(n_actions) * bool(self.push_length)
                   if self.recipe == "goal"
                   else [self.mss_length]
                   + [self.push_length] * (n_actions - 1) * bool(self.push_length))
        self.ranking.check_constraints(lengths)


def _push_count(n_actions: int) -> int:
    """The goal recipe's pushes on a table of `n_actions` (3 per actuator, every
    combination): 2 per actuator."""
    return 2 * max(1, round(math.log(max(n_actions, 3), 3)))


# The paper's recipes as they ran before the goal recipe became the default (their pages'
# numbers, docs/suite_results.md and docs/suite_recipes.md): a 1,000-state neutral fall
# with every other action held 300 steps (falls), or 20 sequences of 1,000 random actions
# from random states (random), each planned by the greedy look-ahead holding each action
# 20 steps.
PAPER_FIELDS = {"mss_length": 1000, "push_length": 300, "random_mss": 20, "neutral_mss": 0,
                "until": "fall",
                "planner": "greedy", "horizon": 50, "knots": 5}


def recipe_config(recipe: str = "goal", **changes) -> SuiteConfig:
    """The base setting of a named recipe, with `changes`: ``goal`` is `SuiteConfig`'s
    defaults with the task's declared settings (`diva.tasks.suite.DECLARED`, for the
    ``domain``/``task`` in `changes`); ``falls`` and ``random`` are the paper's recipes as
    documented (greedy look-ahead, `PAPER_FIELDS`). ``diva suite --recipe NAME`` starts
    from it; every other flag overrides one field."""
    if recipe not in RECIPES:
        raise InvalidInputError(f"recipe must be one of {RECIPES}, got {recipe!r}")
    if recipe == "goal":
        declared = ({} if changes.get("env") else
                    declared_settings(changes.get("domain", SuiteConfig.domain),
                                      changes.get("task", SuiteConfig.task)))
        return SuiteConfig(**{**declared, **changes})
    return paper_config(recipe=recipe, **changes)


def paper_config(**changes) -> SuiteConfig:
    """`SuiteConfig` as its defaults were before the goal recipe (`PAPER_FIELDS`, recipe
    falls), with `changes`: what the pages measured on the paper's recipes ran. (The goal
    recipe had no pushes then: with ``recipe="goal"`` the push length is 0 unless given.)"""
    fields = {**PAPER_FIELDS, "recipe": "falls", **changes}
    if fields["recipe"] == "goal" and "push_length" not in changes:
        fields["push_length"] = 0
    return SuiteConfig(**fields)


# Field groups, from the sections that declare them.
RANKING_FIELDS = frozenset(f.name for f in dataclasses.fields(Ranking))
SAMPLING_ONLY = frozenset(SAMPLING_FIELDS) - {"planner"}  # read by sampling/cem only
DREX_FIELDS = frozenset(f.name for f in dataclasses.fields(Drex))
ITERATION_RUN_FIELDS = frozenset(f.name for f in dataclasses.fields(Iteration)) - {
    "iterations"}  # read only with iterations > 0


def unused_fields(config: SuiteConfig) -> set[str]:
    """The fields `config` does not read: another recipe's, another planner's, rank
    iteration's without iterations, and the learning fields of a yardstick (the one rule:
    the CLI refuses such a flag when it is given; `command_line` leaves them out)."""
    unused = set()
    if config.method != "drex":
        unused |= DREX_FIELDS
    elif config.drex_score == "sum":
        unused.add("plan_score")  # the learned reward is summed along the plan
    if config.method != "diva":
        unused |= {"recipe", "mss_length", "until", "push_length", "random_mss",
                   "neutral_mss", "neutral_length", "perturbation", "iterations"} | (
            RANKING_FIELDS - ({"mirror"} if config.method == "drex" else set()))
        if config.method != "drex":  # D-REX's reward sees DIVA's components
            unused.add("features")
    elif config.recipe == "falls":
        unused |= {"random_mss", "neutral_mss", "neutral_length", "until"}
    elif config.recipe == "random":
        unused |= {"push_length", "perturbation", "neutral_mss", "neutral_length", "until"}
    else:
        unused |= {"perturbation"}
    if config.method not in ("diva", "reward", "drex"):
        unused |= {"depth", "hold", "planner"} | SAMPLING_ONLY
    elif config.planner == "greedy":
        unused |= SAMPLING_ONLY
    else:
        unused |= {"depth", "hold"} | (set() if config.planner == "cem"
                                       else {"plan_iterations", "elites"})
        if config.method == "reward":
            unused.add("plan_score")  # the reward planner sums the reward along the plan
    if config.method != "diva" or not config.iterations:
        unused |= ITERATION_RUN_FIELDS
    return unused


def command_line(config: SuiteConfig) -> str:
    """The `diva suite` command that runs `config`: its recipe's base, then one flag per
    field that differs from that base and is read (the inverse of the CLI's flags)."""
    base = recipe_config(config.recipe if config.method == "diva" else "goal",
                         domain=config.domain, task=config.task, env=config.env)
    skip = unused_fields(config) | {"domain", "task", "env", "recipe"}
    head = [f"--env {config.env}" if config.env else f"{config.domain} {config.task}"]
    if config.method == "diva" and config.recipe != "goal":
        head.append(f"--recipe {config.recipe}")
    return study_command_line("suite", config, base, head=head, skip=skip)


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
                                          length=config.neutral_length or config.mss_length,
                                          behaviour="neutral",
                                          start="goal", stop_when=stop, simulator=world,
                                          seed=np.random.default_rng((config.seed, 1)))
        if config.push_length:  # each actuator pushed alone, both ways, from a goal state
            pushes = np.random.default_rng((config.seed, 2))
            for action in single_actuator_actions(env):
                sequences += murphy_sequences(env, n=1, length=config.push_length,
                                              behaviour=action, start="goal",
                                              simulator=world, seed=pushes)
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


def single_actuator_actions(env) -> list[int]:
    """The action-table indices that drive exactly one actuator (to either bound): the
    goal recipe's pushes, 2 per actuator."""
    _, controls = action_table(env)
    return [i for i, c in enumerate(np.asarray(controls)) if np.count_nonzero(c) == 1]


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
    time_step = begin_episode(env, start, seed, policy)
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

    @property
    def demonstrator_name(self) -> str:
        return ("energy pump + LQR (hand)" if self._hand else
                "reward planner (the same planner on the task's reward)")

    @property
    def _hand(self) -> bool:
        return not self.config.env and self.config.domain in HAND_DOMAINS

    def demonstrator(self, env):
        if self._hand:
            return EnergyPumpLQR(env)
        return yardstick(env, dataclasses.replace(self.config, method="reward"))

    yardsticks = (*YARDSTICKS, "neutral")

    def yardstick(self, method, planning):
        return yardstick(self.env, dataclasses.replace(self.config, method=method))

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
    goal = config.method == "diva"  # the yardsticks need no goal region
    if config.env:
        env = tasks.load_factory(config.env, seed=config.seed, require_goal=goal)
    else:
        env = suite_tasks.load(config.domain, config.task, task_kwargs={"random": config.seed},
                               require_goal=goal)
    steps = float(getattr(env, "_step_limit", math.inf))
    if not math.isfinite(steps):
        raise InvalidInputError(f"{config.name} has no time limit: its episodes would never "
                                "end (build it with a finite time_limit)")
    if config.planner != "greedy" and config.horizon > steps:
        # Each of the episode's decisions would roll out more steps than the episode has.
        raise InvalidInputError(f"--horizon {config.horizon:,} is longer than "
                                f"{config.name}'s episode of {steps:,.0f} control steps")
    if config.features is not None:  # names known once the task is built
        feature_indices(state_names(env.task), config.features)
    # The sizes again on the built task (a user's is first known here), with its own
    # physics steps per control step.
    config.check_sizes(len(action_table(env)[0]),
                       control.compute_n_steps(env.control_timestep(), env.physics.timestep()))
    return env


def yardstick(env, config: SuiteConfig):
    """The policy of a yardstick method of `config` (reward, random, neutral, hand) on
    `env`: the same actions, look-ahead and starts as DIVA's."""
    if config.method == "reward":
        return pipeline.reward_planner(env, config.planning, config.seed)
    if config.method == "random":
        return RandomPolicy(env, seed=config.seed)
    if config.method == "neutral":
        return NeutralPolicy(env)
    return EnergyPumpLQR(env)


@dataclasses.dataclass
class SuiteAgent:
    """DIVA learned once on a suite task or a user's (`learn_suite`): the environment, the
    Murphy sequences, the utility U over full state vectors, and the planners over it.

    ``planner()`` is DIVA's planner of the config (a new one each call: its own warm start
    and noise stream); ``yardstick(method)`` the reward planner, random or neutral policy
    on the same environment and planner settings. Run either with `diva.evaluate` (its
    ``starts=`` and ``on_step=`` set the start and disturb the episode)."""

    config: SuiteConfig
    env: control.Environment
    sequences: list
    utility: object

    def planner(self):
        """DIVA's planner over `utility` (`Planning` of the config)."""
        return pipeline.make_planner(self.env, self.utility, self.config.planning,
                                     self.config.seed)

    def yardstick(self, method: str):
        """The policy of yardstick `method` (reward, random, neutral, hand) on `env`."""
        if method not in SUITE_METHODS[1:]:
            raise InvalidInputError(f"a yardstick is one of {SUITE_METHODS[1:]}, got {method!r}")
        return yardstick(self.env, dataclasses.replace(self.config, method=method))

    def score(self, states) -> np.ndarray:
        """U of state vectors ``(n, d)`` (higher: better)."""
        return np.asarray(self.utility.decision_function(np.atleast_2d(states)), dtype=float)


def learn_suite(config: SuiteConfig, env=None) -> SuiteAgent:
    """Learns U once on the task of `config` (method 'diva', no rank iteration) and
    returns the `SuiteAgent` holding it; `env`: an environment `make_suite_env` built."""
    if config.method != "diva":
        raise InvalidInputError(f"learn_suite learns DIVA's utility: method must be 'diva', "
                                f"got {config.method!r}")
    env = make_suite_env(config) if env is None else env
    learned = pipeline.learn(SuiteTask(config, env), config.ranking)
    return SuiteAgent(config, env, learned.sequences, learned.utility)


def suite_run(config: SuiteConfig, seed: int | None = None, *, record: bool = False,
              progress: bool = False, env=None) -> tuple[dict, pipeline.Artifacts]:
    """Learns a utility on the suite task of `config` and evaluates its planner, or runs a
    yardstick (`seed`: instead of `config.seed`). `env`: the environment
    `make_suite_env(config)` built, if the caller has it (else it is built here).
    Returns ``(result, artifacts)`` as `diva.study.hill_car.hill_car_run` does; the
    result's task is the config's name (``cartpole/balance``, or the user's factory)."""
    if seed is not None:
        config = dataclasses.replace(config, seed=seed)
    if env is None:
        env = make_suite_env(config)
    task = SuiteTask(config, env)
    out = pipeline.run(task, method=config.method, ranking=config.ranking,
                       planning=config.planning, iteration=config.iteration,
                       drex=config.drex, record=record, progress=progress)
    # A user environment's result carries no suite domain and task (unread defaults).
    fields = {k: v for k, v in dataclasses.asdict(config).items()
              if not (config.env and k in ("domain", "task"))}
    result = pipeline.result(config.name, fields, out,
                             ("seed", "steps", "success", "reached", "first_success",
                              "return"), summarize_suite(out.episodes))
    return result, pipeline.artifacts(task, out)
