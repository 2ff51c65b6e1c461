"""DIVA on the rider-and-bicycle: learn a utility from Murphy sequences, balance by look-ahead.

One run = new MSS from random states under random control -> RankSVM -> greedy look-ahead
from upright (or from `BicycleConfig.initial_tilt`) until a fall or the step limit: the
pipeline of `diva.study.pipeline` with the bicycle's preset (`BicycleConfig`) and parts
(`MuJoCoBicycleTask` on the MuJoCo bicycle, `diva.tasks.bicycle`; `RandlovTask` on
Randløv's analytic equations, `diva.tasks.randlov`). `BicycleConfig()` is the paper's recipe;
`default_variant(model)` the variant this project found to balance each model
(docs/bicycle.md), `model_free_variant(model)` its model-free one.

Public pieces for benchmarks and recordings: `start_sampler`, `sample_sequences`,
`bicycle_ranker`, `learn` (-> `pipeline.Learned`), `fit_qutility`, `bicycle_run` (the preset's
run: result and artifacts), `run_once` (one stored row), `run_many`.
"""

import dataclasses
import math
import time

import mujoco
import numpy as np
from joblib import delayed
from tqdm.auto import tqdm

from diva import tasks
from diva.actions import reflected_actions
from diva.baselines.steering import SteeringController
from diva.checks import check_int, check_real
from diva.errors import InvalidInputError
from diva.evaluation import evaluate, summarize
from diva.features import feature_indices, select_symmetry
from diva.iteration import Iterate, IterationSettings, Run
from diva.lookahead import GreedyPolicy, LookAhead
from diva.mss import (
    MAX_MSS_STATES,
    behaviour_index,
    check_mss_steps,
    murphy_sequences,
    set_start,
    simulate_sequences,
)
from diva.qutility import (
    QPolicy,
    branch_transitions,
    same_state_pairs,
    trajectory_transitions,
)
from diva.simulator import MuJoCoSimulator, preserved
from diva.study import (
    DIVA_METHODS,
    MAX_RUNS,
    METHODS,
    YARDSTICKS,
    check_iterations,
    parallel,
    pipeline,
    validate_fields,
)
from diva.study import command_line as study_command_line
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
from diva.tasks.bicycle import (
    CONTROL_SYMMETRY,
    FALL_TILT,
    MAX_SPEED,
    MAX_START_RATE,
    MODEL_TIMESTEP,
    MSS_START,
    RIDER_NAMES,
    RIDER_NOISE,
    RIDER_SYMMETRY,
    SPEED,
    STATE_NAMES,
    SYMMETRY,
    WithRider,
    check_timestep,
    control_table,
    rider_start,
    rider_state_vector,
)
from diva.tasks.randlov import DT as RANDLOV_DT
from diva.tasks.randlov import MAX_NOISE, RandlovBicycle

MODELS = ("mujoco", "randlov")


MAX_STEPS = 10_000_000  # control steps per episode (28 simulated hours)


@dataclasses.dataclass
@sections(
    ranking=preset(Ranking, help={"mirror": "symmetry augmentation s -> -s in the ranker",
                                  "constraints": "which within-MSS pairs become ranking "
                                                 "constraints"},
                   constraints="all", n_pairs=2000, gamma=10.0, C=1.0, mirror=False),
    planning=preset(Planning, omit=SAMPLING_FIELDS, depth=2, hold=1),
    model_free=preset(ModelFree, maximum={"transitions": MAX_MSS_STATES},
                      help={"transitions": "diva-mf: transitions along random-control falls",
                            "q_mirror": "diva-mf: mirror the Qutility (s -> -s with "
                                        "steer_left<->steer_right, lean_left<->lean_right)"},
                      transitions=5000, pairs=5000, kappa=0.01, q_gamma=10.0, q_C=1.0),
    iteration=preset(Iteration, omit=("event",), maximum={"iteration_steps": MAX_STEPS},
                     help={"iteration_runs": "iterations: greedy runs per iteration from "
                                             "random leans (tilt up to 7 degrees)",
                           "iteration_steps": "iterations: step limit of each greedy run "
                                              "(a run that lasts is cut: its merit is a "
                                              "bound)"},
                     iteration_runs=8, holdout=4, iteration_steps=1000),
    drex=preset(Drex, help={"drex_demos": "drex: demonstrator episodes from random leans "
                                          "(as rank iteration's runs: tilt up to 7 degrees, "
                                          "each at most --iteration-steps)"}))
class BicycleConfig:
    """One DIVA bicycle setting; the defaults are the paper's recipe."""

    model: str = _field("mujoco", "MuJoCo bicycle or Randløv's analytic equations",
                        choices=MODELS)
    mss: int = _field(20, "number of Murphy sequences", maximum=MAX_MSS_STATES)
    length: int = _field(5, "states per MSS, >= 2 (with --until fall: at most)", minimum=2,
                         maximum=MAX_MSS_STATES)
    stride: int = _field(1, "control steps between recorded MSS states")
    until: str = _field("length", "what ends an MSS: its length, or the fall",
                        choices=("length", "fall"))
    behaviour: str = _field("random", "MSS actions: 'random' (uniform) or an action name")
    start_angle: float = _field(MSS_START[0], "MSS starts: θ, ω ~ U[-a, a] (rad)")
    start_rate: float = _field(MSS_START[1], "MSS starts: their rates ~ U[-r, r] (rad/s)")
    features: tuple[str, ...] | None = _field(
        None, "state components the utility sees, comma list of "
        f"{','.join(STATE_NAMES)} (all: every one); the look-ahead simulates the full state")
    actions: str = _field("5", "the paper's 5 actions or Randløv's 9", choices=("5", "9"))
    steps: int = _field(30000, "balance target in control steps of 0.01 s",
                        maximum=MAX_STEPS)
    initial_tilt: float = _field(0.0, "balance episodes start leaning this much (rad, as "
                                      "every angle here; recovery)")
    method: str = _field("diva", "diva: look-ahead; diva-mf: Qutility (no simulator); "
                                 "drex: the D-REX baseline (a reward ranked from the "
                                 "steering controller's noisy clone, planned by the "
                                 "look-ahead); hand: the discrete steering controller; "
                                 "reward: the look-ahead over the task's reward; random: "
                                 "uniform random actions (these four: MuJoCo bicycle)",
                         choices=METHODS)
    q_features: tuple[str, ...] | None = _field(
        None, "diva-mf: state components the Qutility sees (all: every one)")
    q_rider: bool = _field(False, "diva-mf on the MuJoCo bicycle: the Qutility also sees "
                                  "the rider's sideways displacement and its rate, state "
                                  "of the MuJoCo rider that the balance state leaves out", since=6)
    q_box: float = _field(1.0, "diva-mf: the transitions start in the MSS start box scaled "
                               "by this factor (0.5: angles within ±start_angle/2, rates "
                               "within ±start_rate/2)",
                          check=lambda value: check_real("q_box", value, 0.0, low_open=True),
                          since=7)
    speed: float = _field(SPEED, "MuJoCo bicycle: forward speed (m/s; Randløv's 10 km/h)",
                          check=lambda value: check_real("speed (m/s)", value, 0.0,
                                                         MAX_SPEED, low_open=True), since=9)
    rider_noise: float = _field(RIDER_NOISE, "the rider's sideways displacement noise (m, "
                                             "uniform within ±; Randløv's 0.02)",
                                check=lambda value: check_real("rider_noise (m)", value,
                                                               0.0, MAX_NOISE), since=10)
    timestep: float = _field(MODEL_TIMESTEP, "MuJoCo bicycle: physics timestep (s) of the "
                                             "whole run, a whole fraction of the 0.01 s "
                                             "control step (the model's own: 0.002)",
                             check=check_timestep, since=8)

    def validate(self) -> None:
        """Raises `InvalidInputError` naming the first bad field."""
        validate_fields(self)
        actions = control_table(self.actions, 0.0)
        behaviour_index(self.behaviour, tuple(actions))
        # The look-ahead's size by the planning section's one rule: the actions in the
        # chosen table, depth and hold, and the physics steps of each control step
        # (Randløv's equations take one Euler step per control step).
        sub_steps = round(RANDLOV_DT / self.timestep) if self.model == "mujoco" else 1
        self.planning.check(len(actions), sub_steps)
        check_mss_steps(self.mss, self.length, self.stride)
        # The MSS start box must lie inside the task's start region (upright side of a fall).
        check_real("start_angle", self.start_angle, 0.0, FALL_TILT, high_open=True)
        check_real("start_rate", self.start_rate, 0.0, MAX_START_RATE)
        self.ranking.check()
        self.iteration.check()
        self.model_free.check()
        self.drex.check()
        if self.method in ("drex", *YARDSTICKS) and self.model != "mujoco":
            raise InvalidInputError(f"method {self.method!r} runs on the MuJoCo bicycle "
                                    "(--model mujoco)")
        feature_indices(STATE_NAMES, self.features)
        feature_indices(STATE_NAMES, self.q_features)
        # The rankers' memory bounds, checked before any work (mirroring doubles).
        try:
            self.ranking.check_constraints([self.length] * self.mss)
        except InvalidInputError as error:
            raise InvalidInputError(f"--rank-pairs: {error}") from None
        if self.method == "diva-mf":
            self.model_free.check_pairs()
        if self.method == "diva-mf" and self.q_pairs == "same-state":
            n = len(control_table(self.actions, 0.0))
            states, most = self.transitions // n, self.transitions // n * n * (n - 1) // 2
            if states < 1 or self.pairs > most:
                raise InvalidInputError(
                    f"--q-pairs same-state: {self.transitions:,} transitions make "
                    f"{states:,} states of {n} actions and {most:,} same-state pairs; "
                    f"--pairs {self.pairs:,} asks for more")
        check_iterations(self)
        check_real("initial_tilt (rad)", self.initial_tilt, -FALL_TILT, FALL_TILT,
                   low_open=True, high_open=True)
        if self.start_angle * self.q_box >= FALL_TILT or \
                self.start_rate * self.q_box > MAX_START_RATE:
            raise InvalidInputError(
                f"--q-box {self.q_box:g}: the Qutility's start box (angles ±"
                f"{self.start_angle * self.q_box:g} rad, rates ±"
                f"{self.start_rate * self.q_box:g} rad/s) must lie inside the start region "
                f"(angles < {FALL_TILT:.4g} rad, rates <= {MAX_START_RATE:g} rad/s)")
        if self.model != "mujoco" and self.q_rider:
            raise InvalidInputError("--q-rider is the MuJoCo bicycle's: on Randløv's "
                                    "equations the rider's displacement is the action "
                                    "itself, with no state of its own")
        if self.model != "mujoco" and self.speed != SPEED:
            raise InvalidInputError("--speed is the MuJoCo bicycle's; Randløv's equations "
                                    "ride at their own 10 km/h")
        if self.model != "mujoco" and self.timestep != MODEL_TIMESTEP:
            raise InvalidInputError("--timestep is the MuJoCo bicycle's; Randløv's equations "
                                    "step by their own 0.01 s Euler step")

    @property
    def initial_state(self) -> np.ndarray:
        """The balance episode's start (θ, ω, dθ/dt, dω/dt): upright or leaning."""
        return np.array([0.0, self.initial_tilt, 0.0, 0.0])


def default_variant(model: str, **changes) -> BicycleConfig:
    """The variant this project found to balance `model` (docs/bicycle.md).

    - ``"randlov"``, the lightest prior: the paper's 20 MSS of 5 states from random states
      under random control, with the states recorded every 10th control step (0.1 s
      apart, so "later is worse" holds in ~80 % of pairs instead of ~55 %) and left-right
      mirroring (s -> -s) in the ranker; look-ahead, gamma, C and constraints are the
      paper's.
    - ``"mujoco"``: the MuJoCo bicycle needs more priors: the utility sees only the tilt
      and its rate (under random control the handlebar swings and self-centres, so
      "later is worse" says little about it, yet it weighs heavily in the choice among the
      look-ahead's leaves, docs/bicycle_diagnosis.md); 100 random-control sequences run
      to the fall, every 10th state, 2,800 sampled within-sequence pairs, mirrored;
      gamma 30, C 100; and a
      depth-1 look-ahead holding each action 5 control steps (0.05 s), re-decided every
      step. On Randløv's equations this variant fails (docs/bicycle.md).
    """
    if model not in MODELS:
        raise InvalidInputError(f"model must be one of {MODELS}, got {model!r}")
    if model == "randlov":
        base = BicycleConfig(model=model, stride=10, mirror=True)
    else:
        base = BicycleConfig(model=model, mss=100, length=101, stride=10, until="fall",
                             mirror=True, features=("tilt", "tilt_rate"),
                             constraints="sampled", n_pairs=2800, gamma=30.0, C=100.0,
                             depth=1, hold=5)
    return dataclasses.replace(base, **changes)


# The model-free variant of each model (docs/bicycle_mf_goal.md): same-state pairs of
# box states x 5 actions (4,000 states on Randløv's equations, 8,000 on MuJoCo, where
# twice the data balances one run more), each held 3 control steps on Randløv's equations
# (its depth-1 hold-3 look-ahead balances 20/20 on the same utilities) and 5 on MuJoCo (as
# its default look-ahead holds them), as many pairs as transitions, ranked by a mirrored
# quadratic Qutility; its states are drawn in a quarter of the MSS box on Randløv's
# equations and in half of it on MuJoCo (the quadratic form is fitted nearer upright,
# where the balancing runs stay; a quarter is worse on MuJoCo); on MuJoCo it also sees
# the rider's displacement and rate (the look-ahead's choice depends on them).
MODEL_FREE_VARIANT = {
    model: dict(method="diva-mf", q_pairs="same-state", q_mirror=True, q_hold=hold,
                q_ranker="quadratic", transitions=n, pairs=n, **extra)
    for model, hold, n, extra in (("randlov", 3, 20000, {"q_box": 0.25}),
                                  ("mujoco", 5, 40000, {"q_rider": True, "q_box": 0.5}))}


def model_free_variant(model: str, **changes) -> BicycleConfig:
    """`default_variant(model)` with this project's model-free DIVA (method 'diva-mf'):
    every action tried from each of 4,000 states near upright (8,000 on MuJoCo), held 3
    control steps on Randløv's equations and 5 on the MuJoCo bicycle, 20,000 pairs of one
    state's outcomes (40,000 on MuJoCo) ranked by the gain of the model's utility, the
    Qutility mirrored and quadratic in (state, action), its states drawn in a quarter of
    the MSS start box on Randløv's equations and in half of it on MuJoCo (``q_box``), on
    MuJoCo with the rider's displacement and rate among its inputs (``q_rider``;
    docs/bicycle_mf_goal.md)."""
    if model not in MODELS:
        raise InvalidInputError(f"model must be one of {MODELS}, got {model!r}")
    return default_variant(model, **{**MODEL_FREE_VARIANT[model], **changes})


RECIPES = ("diva", "model-free", "paper")


def recipe_config(recipe: str, model: str) -> BicycleConfig:
    """The base setting of `recipe` on `model`: this project's variant
    (`default_variant`), its model-free variant (`model_free_variant`), or the paper's
    recipe (`BicycleConfig`)."""
    if recipe not in RECIPES:
        raise InvalidInputError(f"recipe must be one of {RECIPES}, got {recipe!r}")
    if recipe == "paper":
        if model not in MODELS:
            raise InvalidInputError(f"model must be one of {MODELS}, got {model!r}")
        return BicycleConfig(model=model)
    return (default_variant if recipe == "diva" else model_free_variant)(model)


def command_line(config: BicycleConfig, recipe: str = "diva", runs: int | None = None,
                 seed: int | None = None) -> str:
    """The `diva bicycle` command that runs `config`: ``--model``, ``--recipe`` (its base,
    `recipe_config`), one flag per field that differs from that base, then ``--runs`` and
    ``--seed`` where given."""
    head = [f"--model {config.model}"] + ([f"--recipe {recipe}"] if recipe != "diva" else [])
    tail = ([f"--runs {runs}"] if runs is not None else []) + (
        [f"--seed {seed}"] if seed is not None else [])
    return study_command_line("bicycle", config, recipe_config(recipe, config.model),
                              head=head, skip=("model",), tail=tail)


def start_sampler(config: BicycleConfig, scale: float = 1.0):
    """``rng -> state``: the MSS start box, angles ±`start_angle`, rates ±`start_rate`,
    each bound times `scale`."""
    a, r = config.start_angle * scale, config.start_rate * scale
    low, high = np.array([-a, -a, -r, -r]), np.array([a, a, r, r])
    return lambda rng: rng.uniform(low, high)


def label_truthfulness(sequences) -> float:
    """Fraction of within-sequence pairs (earlier, later) in which |tilt| grew."""
    grew, total = 0, 0
    for seq in sequences:
        i, j = np.triu_indices(len(seq), k=1)
        grew += int(np.sum(np.abs(seq[j, 1]) > np.abs(seq[i, 1])))
        total += len(i)
    return grew / total if total else float("nan")


def sample_sequences(config: BicycleConfig, rng: np.random.Generator, env=None,
                     world: MuJoCoSimulator | None = None) -> list[np.ndarray]:
    """The MSS of `config` (full 4-D states), on `env` (the MuJoCo model; through `world`,
    its ``through_task`` simulator, if given) or on a fresh Randløv bicycle seeded from
    `rng`."""
    return bicycle_task(config, 0, rng, env, world).sequences()


def randlov_episode(config: BicycleConfig, utility, seed: int,
                    qutility=None, start=None, steps: int | None = None
                    ) -> tuple[np.ndarray, np.ndarray]:
    """One balance episode on Randløv's model from `start` (default
    `config.initial_state`), until the fall or `steps` (default `config.steps`): the
    states (the start included) and the actions."""
    real = RandlovBicycle(config.actions, noise=config.rider_noise, seed=seed)
    real.state[:] = config.initial_state if start is None else start
    planner = RandlovBicycle(config.actions, noise=0.0)
    lookahead = LookAhead(planner, utility, depth=config.depth, hold=config.hold)
    states, actions = [real.state_vector()], []
    for _ in range(config.steps if steps is None else steps):
        if qutility is not None:  # model-free: no simulator at decision time
            action = int(qutility.best_actions(real.state[None, :])[0])
        else:
            planner.state[:] = real.state
            action = lookahead.best_action()
        actions.append(action)
        real.act(action)
        states.append(real.state_vector())
        if real.fallen():
            break
    return np.array(states), np.array(actions, dtype=int)


def make_env(config: BicycleConfig, seed: int):
    """The MuJoCo bicycle of run `seed`, starting from `config.initial_state`."""
    return tasks.load("bicycle", "balance", {
        "random": seed, "actions": config.actions, "speed": config.speed,
        "noise": config.rider_noise,
        "initial_state": config.initial_state if config.initial_tilt else None,
        # The model's own timestep is not set again: the same physics, bit for bit.
        "timestep": None if config.timestep == MODEL_TIMESTEP else config.timestep,
        # A hair over the limit so that float rounding cannot cut the last step.
        "time_limit": (config.steps + 0.5) * 0.01})


# Each iteration's pairs: fewer than the hill car's, as mirroring doubles them (the exact
# ranker holds 6,000); a margin of 10 steps (0.1 s) between steps-to-fall.
ITERATION_SETTINGS = IterationSettings(local_pairs=1000, global_pairs=1000, mss_pairs=800,
                                       margin=10.0)
_LEAN = np.array([0.05, math.radians(7.0), 0.2, 0.2])  # iteration starts: ±θ, ±ω, ±rates


class BicycleTask(pipeline.Task):
    """The bicycle's parts of the pipeline, on either model: the MSS from the start box
    under `config.behaviour`, the utility on the selected components (mirrored through
    their symmetry), greedy runs from random leans to the fall, transitions along
    random-control falls, one balance episode from `config.initial_state`.

    The run's generator `rng` (``default_rng(seed)`` unless given) draws the MSS, then the
    Qutility's transitions and seed; rank iteration's seeds are drawn from `seed`."""

    event = "fall"
    iteration_settings = ITERATION_SETTINGS
    world: MuJoCoSimulator | None = None  # the MuJoCo model's own-step simulator

    def __init__(self, config: BicycleConfig, seed: int, rng=None):
        self.config, self.seed = config, seed
        self.rng = np.random.default_rng(seed) if rng is None else rng
        self.features = feature_indices(STATE_NAMES, config.features)
        self.symmetry = select_symmetry(SYMMETRY, self.features)
        self.start = start_sampler(config)
        self.q_start = start_sampler(config, config.q_box)  # the Qutility's transitions
        self.short = dataclasses.replace(config, steps=config.iteration_steps,
                                         initial_tilt=0.0)  # the iteration's runs

    def learned_transitions(self, sequences):
        return sum((len(q) - 1) * self.config.stride for q in sequences)

    def greedy_runs(self, utility, count, seed, start):
        runner = self.greedy_runner(utility)
        out = []
        for episode_seed in range(seed, seed + count):
            lean = np.random.default_rng(episode_seed).uniform(-_LEAN, _LEAN)
            out.append(runner(episode_seed, lean))
        return out

    def qutility_data(self, model_free):
        c = self.config
        transitions = self.transitions(model_free)
        controls = control_table(c.actions, drive=0.0)
        features = None
        if c.q_features is not None:
            features = feature_indices(STATE_NAMES, c.q_features).tolist()
            if c.q_rider:  # the rider's components come after the balance state
                first = len(STATE_NAMES)
                features += list(range(first, first + len(RIDER_NAMES)))
        keywords = {"n_actions": len(controls), "features": features}
        if model_free.q_mirror:
            symmetry = SYMMETRY + (RIDER_SYMMETRY if c.q_rider else ())
            keywords |= {"symmetry": symmetry, "action_map": reflected_actions(
                np.array(list(controls.values())), CONTROL_SYMMETRY).tolist()}
        return transitions, {**keywords, "random_state": int(self.rng.integers(2**31))}

    def qutility_pairs(self, model_free, transitions):
        if model_free.q_pairs == "close":
            return None
        n = len(control_table(self.config.actions, 0.0))
        return same_state_pairs(len(transitions) // n, n, model_free.pairs, self.rng)

    def greedy_runner(self, utility):
        """``(seed, start) -> Run``: one greedy run on `utility` of at most
        `config.iteration_steps`, to the fall."""
        raise NotImplementedError

    def transitions(self, model_free: ModelFree) -> list:
        """Transitions along random-control falls from the MSS start box (the late
        variant, or each action held `q_hold` steps); with same-state pairs, every action
        held `q_hold` steps from each of ``transitions // n_actions`` states drawn in the
        box (`diva.qutility.branch_transitions`)."""
        raise NotImplementedError


class MuJoCoBicycleTask(BicycleTask):
    """`BicycleTask` on the MuJoCo bicycle (`diva.tasks.bicycle`)."""

    def __init__(self, config: BicycleConfig, seed: int, rng=None, env=None,
                 world: MuJoCoSimulator | None = None):
        super().__init__(config, seed, rng)
        self.env = make_env(config, seed) if env is None else env
        self.world = (MuJoCoSimulator.from_env(self.env, through_task=True) if world is None
                      else world)
        self._short_env = None

    def sequences(self):
        c = self.config
        return murphy_sequences(self.env, n=c.mss, length=c.length, behaviour=c.behaviour,
                                start=self.start, seed=self.rng, stride=c.stride,
                                stop_on_termination=c.until == "fall", simulator=self.world)

    def greedy_runner(self, utility):
        if self._short_env is None:
            self._short_env = make_env(self.short, self.seed)
        env = self._short_env
        policy = GreedyPolicy(env, utility, depth=self.config.depth, hold=self.config.hold)

        def run(seed, start):
            (done,) = evaluate(env, policy, episodes=1, seed=seed, record=True,
                               starts=[start])
            return Run(done["states"], bool(env.task.fallen(env.physics)))

        return run

    def transitions(self, model_free):
        env = self.env
        # Exact labels: the look-ahead's nominal simulator on the same physics.
        exact = MuJoCoSimulator.from_env(env) if model_free.q_labels == "exact" else None
        reset = lambda rng: set_start(env, self.q_start, rng)  # noqa: E731
        terminated = lambda: env.task.fallen(env.physics)  # noqa: E731
        if self.config.q_rider:
            reset = rider_start(env, reset)
        with preserved(self.world) as world:
            sim = WithRider(world, env.physics) if self.config.q_rider else world
            if model_free.q_pairs == "same-state":
                return branch_transitions(sim, reset, model_free.transitions // sim.n_actions,
                                          hold=model_free.q_hold, terminated=terminated,
                                          seed=self.rng, exact=exact)
            return trajectory_transitions(
                sim, reset, model_free.transitions, late=model_free.q_hold == 1,
                hold=model_free.q_hold, terminated=terminated, seed=self.rng, exact=exact)

    def policy(self, utility, qutility, planning):
        if qutility is not None and self.config.q_rider:
            return QPolicy(self.env, qutility, observe=rider_state_vector)
        return super().policy(utility, qutility, planning)

    demonstrator_name = "discrete steering controller (hand)"

    def demonstrator(self, env):
        return SteeringController(env)

    def drex_env(self):
        if self._short_env is None:
            self._short_env = make_env(self.short, self.seed)
        return self._short_env

    def drex_rollouts(self, policy, count, seed):
        # From random leans, as rank iteration's runs, each to the fall or its step limit.
        leans = [np.random.default_rng(seed + i).uniform(-_LEAN, _LEAN) for i in range(count)]
        return evaluate(self.drex_env(), policy, episodes=count, seed=seed, record=True,
                        starts=leans)

    def episodes(self, policy, record, progress):
        poses = []  # with `record`: every body's pose before each decision, and at the end
        (episode,) = evaluate(self.env, policy, episodes=1, seed=self.seed, record=record,
                              on_step=(lambda env, _: poses.append(body_poses(env)))
                              if record else None)
        steps = min(episode["steps"], self.config.steps)
        done = {"seed": self.seed, "steps": steps,
                "success": episode["success"] and steps >= self.config.steps}
        if record:
            poses.append(body_poses(self.env))
            positions, quaternions = (np.array(p) for p in zip(*poses, strict=True))
            done |= {"states": episode["states"], "actions": episode["actions"],
                     "poses": (positions, quaternions)}
        return [done]


def body_poses(env) -> tuple[np.ndarray, np.ndarray]:
    """Every body's position ``(nbody, 3)`` and quaternion ``(nbody, 4)`` in `env` now
    (kinematics of the current state: the physics itself is not changed)."""
    model, data = env.physics.model.ptr, env.physics.data.ptr
    mujoco.mj_kinematics(model, data)
    return data.xpos.copy(), data.xquat.copy()


@dataclasses.dataclass
class RandlovPolicy:
    """What a balance episode on Randløv's equations acts on (`randlov_episode`): greedy
    over `qutility` if given, else the look-ahead over `utility` on a noiseless copy."""

    utility: object
    qutility: object = None


class RandlovTask(BicycleTask):
    """`BicycleTask` on Randløv's equations (`diva.tasks.randlov`): no dm_control
    environment; the look-ahead plans on a noiseless copy."""

    def _bike(self) -> RandlovBicycle:
        return RandlovBicycle(self.config.actions, noise=self.config.rider_noise,
                              seed=self.rng.integers(2**63))

    def sequences(self):
        c = self.config
        bike = self._bike()
        action = behaviour_index(c.behaviour, bike.action_names)

        def reset(rng):
            bike.state[:] = self.start(rng)

        terminated = bike.fallen if c.until == "fall" else None
        return simulate_sequences(bike, reset, c.mss, c.length, action, self.rng,
                                  stride=c.stride, terminated=terminated, step=bike.act)

    def greedy_runner(self, utility):
        def run(seed, start):
            states, _ = randlov_episode(self.short, utility, seed, start=start)
            return Run(states, len(states) - 1 < self.short.steps)

        return run

    def transitions(self, model_free):
        bike = self._bike()

        def reset(rng):
            bike.state[:] = self.q_start(rng)

        # Exact labels: the bike's own noise-free step (`act` adds the rider's noise).
        exact = bike if model_free.q_labels == "exact" else None
        if model_free.q_pairs == "same-state":
            return branch_transitions(bike, reset, model_free.transitions // bike.n_actions,
                                      hold=model_free.q_hold, step=bike.act,
                                      terminated=bike.fallen, seed=self.rng, exact=exact)
        return trajectory_transitions(bike, reset, model_free.transitions,
                                      late=model_free.q_hold == 1, hold=model_free.q_hold,
                                      step=bike.act, terminated=bike.fallen, seed=self.rng,
                                      exact=exact)

    def policy(self, utility, qutility, planning):
        return RandlovPolicy(utility, qutility)

    def episodes(self, policy, record, progress):
        states, actions = randlov_episode(self.config, policy.utility, self.seed,
                                          policy.qutility)
        steps = len(actions)
        done = {"seed": self.seed, "steps": steps, "success": steps >= self.config.steps}
        return [done | {"states": states, "actions": actions} if record else done]


def bicycle_task(config: BicycleConfig, seed: int, rng=None, env=None,
                 world: MuJoCoSimulator | None = None) -> BicycleTask:
    """The `BicycleTask` of `config`'s model for run `seed` (on MuJoCo: on `env` through
    `world`, built here if not given)."""
    if config.model == "mujoco":
        return MuJoCoBicycleTask(config, seed, rng, env, world)
    return RandlovTask(config, seed, rng)


def fit_qutility(config: BicycleConfig, utility, rng: np.random.Generator, env=None,
                 world: MuJoCoSimulator | None = None):
    """Transitions along random-control falls from the MSS start region (the late variant,
    or each action held `q_hold` steps), and the Qutility ranked by the gain of
    `utility` (on MuJoCo through `world`, the environment's ``through_task``
    simulator)."""
    task = bicycle_task(config, 0, rng, env, world)
    return pipeline.fit_qutility(task, config.model_free, utility)


def bicycle_ranker(config: BicycleConfig, seed: int):
    """The (unfitted) ranker of `config` on its selected features: exact RankSVM or the
    linear-time FastRankSVM, mirrored through the selected components' symmetry."""
    return pipeline.make_utility_ranker(config.ranking, BicycleTask(config, seed))


def learn(config: BicycleConfig, seed: int) -> pipeline.Learned:
    """The MSS of run `seed` and the utility ranked from them (`pipeline.Learned`; its
    `task` holds the environment, the run's generator after the MSS — the Qutility draws
    from it next — and on MuJoCo the own-step simulator `world`, built once)."""
    config.validate()
    return pipeline.learn(bicycle_task(config, seed), config.ranking)


def iterate_bicycle_utility(config: BicycleConfig, learned: pipeline.Learned, seed: int,
                            stop: bool = True, progress: bool = False) -> list[Iterate]:
    """Rank policy iteration (`diva.iteration`, the fall as the event) from run `seed`'s
    plain utility: greedy runs of at most `config.iteration_steps` from random leans, a
    fixed held-out set of leans. Their seeds are drawn from `seed` above 2**31, apart
    from every balance episode's seed."""
    done = learned.task
    task = bicycle_task(config, seed, done.rng, done.env, done.world)
    return pipeline.iterate(task, config.ranking, config.iteration, learned.utility,
                            learned.sequences, stop=stop, progress=progress)


TASK = "bicycle/balance"


def _outcome(config: BicycleConfig, seed: int, record: bool = False,
             progress: bool = False) -> tuple[BicycleTask, pipeline.Outcome]:
    config.validate()
    task = bicycle_task(config, seed)
    return task, pipeline.run(task, method=config.method, ranking=config.ranking,
                              planning=config.planning, iteration=config.iteration,
                              model_free=config.model_free, drex=config.drex, record=record,
                              progress=progress)


def _result(config: BicycleConfig, out: pipeline.Outcome) -> dict:
    truth = (label_truthfulness(out.learned.sequences)  # of the MSS: D-REX's rollouts
             if config.method in DIVA_METHODS else None)  # and the yardsticks have none
    return pipeline.result(TASK, dataclasses.asdict(config), out, ("seed", "steps", "success"),
                           summarize(out.episodes) | {"label_truthfulness": truth})


def bicycle_run(config: BicycleConfig, seed: int = 0, *, record: bool = False,
                progress: bool = False) -> tuple[dict, pipeline.Artifacts]:
    """One run: learn a utility from fresh MSS (seeded by `seed`), balance from upright.

    Returns ``(result, artifacts)`` as `diva.study.hill_car.hill_car_run` does (one
    episode; the summary adds the MSS's label truthfulness); with `record`, the episode
    holds its states and actions and, on MuJoCo, every body's poses (``poses``)."""
    task, out = _outcome(config, seed, record, progress)
    return _result(config, out), pipeline.artifacts(task, out)


def run_once(config: BicycleConfig, seed: int) -> dict:
    """One run of `bicycle_run` as one flat row (the stored bicycle rows' fields): seed,
    steps, success, the method's records, the plain ranker's support states, MSS states,
    label truthfulness, transitions, seconds learning and balancing."""
    _, out = _outcome(config, seed)
    result = _result(config, out)
    (episode,) = result["episodes"]
    return {"seed": int(seed), "steps": int(episode["steps"]),
            "success": bool(episode["success"]),
            **{k: v for k, v in result.items() if k not in pipeline.RESULT_KEYS},
            "support_vectors": len(getattr(out.learned.ranker, "dual_coef_", ())),
            "mss_states": int(sum(len(s) for s in out.learned.sequences)),
            "label_truthfulness": result["summary"]["label_truthfulness"],
            "transitions": out.transitions,
            "learn_s": out.timings["learn_s"], "balance_s": out.timings["evaluate_s"]}


def run_many(config: BicycleConfig, runs: int, seed: int = 0, n_jobs: int = -1,
             progress: bool = False) -> dict:
    """`runs` independent runs (seeds ``seed .. seed + runs - 1``) over the cores; returns
    ``{"config", "episodes", "summary"}``."""
    config.validate()
    runs = check_int("runs", runs, 1, MAX_RUNS)
    seeds = range(seed, seed + runs)
    start = time.perf_counter()
    jobs = parallel((delayed(run_once)(config, s) for s in seeds), n_jobs)
    episodes = list(tqdm(jobs, total=runs, desc="bicycle runs", disable=not progress,
                         leave=False))
    steps = [e["steps"] for e in episodes]
    return {
        "task": TASK, "config": dataclasses.asdict(config),
        "episodes": episodes,
        "summary": {
            "runs": runs,
            "balanced": sum(e["success"] for e in episodes),
            "success_rate": float(np.mean([e["success"] for e in episodes])),
            "median_steps": float(np.median(steps)),
            "label_truthfulness": (None if config.method not in DIVA_METHODS else
                                   float(np.mean([e["label_truthfulness"]
                                                  for e in episodes]))),
            "wall_s": time.perf_counter() - start,
        },
    }
