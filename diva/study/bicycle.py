"""DIVA on the rider-and-bicycle: learn a utility from Murphy sequences, balance by look-ahead.

One run = new MSS from random states under random control -> RankSVM -> greedy look-ahead
from upright (or from `BicycleConfig.initial_tilt`) until a fall or the step limit. The
same code runs on the MuJoCo bicycle (`diva.tasks.bicycle`) and on Randløv's analytic
equations (`diva.tasks.randlov`). `BicycleConfig()` is the paper's recipe;
`default_variant(model)` the variant this project found to balance each model
(docs/bicycle.md).

Public pieces for benchmarks and recordings: `start_sampler`, `sample_sequences`,
`bicycle_ranker`, `learn` (-> `Learned`), `fit_qutility`, `run_once`, `run_many`,
`record_run`.
"""

import dataclasses
import math
import time

import numpy as np
from joblib import delayed
from tqdm.auto import tqdm

from diva import tasks
from diva.actions import reflected_actions
from diva.checks import check_int, check_kappa, check_real
from diva.errors import InvalidInputError
from diva.evaluation import evaluate
from diva.fast_ranking import RANKERS, make_ranker
from diva.features import FeatureUtility, feature_indices, select_symmetry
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
from diva.lookahead import MAX_HOLD, GreedyPolicy, LookAhead, check_lookahead
from diva.mss import (
    MAX_MSS_STATES,
    behaviour_index,
    murphy_sequences,
    set_start,
    simulate_sequences,
)
from diva.qutility import QPolicy, Qutility, trajectory_transitions
from diva.ranking import check_constraint_count, constraint_count
from diva.simulator import MuJoCoSimulator, preserved
from diva.study import (
    ITERATION_SEED,
    MAX_RUNS,
    METHODS,
    check_iterations,
    iterations_field,
    parallel,
    validate_fields,
)
from diva.study import config_field as _field
from diva.tasks.bicycle import (
    CONTROL_SYMMETRY,
    FALL_TILT,
    MAX_START_RATE,
    MSS_START,
    STATE_NAMES,
    SYMMETRY,
    action_table,
)
from diva.tasks.randlov import DT as RANDLOV_DT
from diva.tasks.randlov import RandlovBicycle

MODELS = ("mujoco", "randlov")


MAX_STEPS = 10_000_000  # control steps per episode (28 simulated hours)


@dataclasses.dataclass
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
    mirror: bool = _field(False, "symmetry augmentation s -> -s in the ranker")
    features: tuple[str, ...] | None = _field(
        None, "state components the utility sees, comma list of "
        f"{','.join(STATE_NAMES)} (all: every one); the look-ahead simulates the full state")
    constraints: str = _field("all", "which within-MSS pairs become ranking constraints",
                              choices=("all", "consecutive", "sampled"))
    n_pairs: int = _field(2000, "sampled pairs (--constraints sampled)", flag="rank-pairs")
    ranker: str = _field("exact", "exact kernel RankSVM or the linear-time FastRankSVM",
                         choices=RANKERS)
    gamma: float = _field(10.0, "Gaussian kernel width on states scaled to [0, 1]")
    C: float = _field(1.0, "cost of a violated ranking constraint")
    depth: int = _field(2, "look-ahead depth")
    hold: int = _field(1, "control steps each look-ahead action is held", maximum=MAX_HOLD)
    actions: str = _field("5", "the paper's 5 actions or Randløv's 9", choices=("5", "9"))
    steps: int = _field(30000, "balance target in control steps of 0.01 s",
                        maximum=MAX_STEPS)
    initial_tilt: float = _field(0.0, "balance episodes start leaning this much (degrees; "
                                      "recovery)")
    # Model-free DIVA (method="diva-mf"): a Qutility on transitions along random falls.
    method: str = _field("diva", "diva: look-ahead; diva-mf: Qutility (no simulator)",
                         choices=METHODS)
    transitions: int = _field(5000, "diva-mf: transitions along random-control falls",
                              maximum=MAX_MSS_STATES)
    pairs: int = _field(5000, "diva-mf: kappa-close transition pairs")
    kappa: float = _field(0.01, "diva-mf: closeness, a fraction of the state diameter, in "
                                "(0, 1]", check=check_kappa)
    q_gamma: float = _field(10.0, "diva-mf: kernel width of the Qutility")
    q_C: float = _field(1.0, "diva-mf: cost of a violated Qutility constraint")
    q_hold: int = _field(1, "diva-mf: each transition's action is held this many control "
                            "steps and ranked by the gain over them (1: the paper's late "
                            "variant, gain over two random actions)", maximum=MAX_HOLD)
    q_mirror: bool = _field(False, "diva-mf: mirror the Qutility (s -> -s with "
                                   "steer_left<->steer_right, lean_left<->lean_right)")
    q_features: tuple[str, ...] | None = _field(
        None, "diva-mf: state components the Qutility sees (all: every one)")
    q_ranker: str = _field("exact", "diva-mf: the Qutility's ranker (fast: for many pairs)",
                           choices=RANKERS)
    # Rank policy iteration (method="diva"): U improved from the greedy policy's own falls.
    iterations: int = iterations_field()
    iteration_runs: int = _field(8, "iterations: greedy runs per iteration from random "
                                    "leans (tilt up to 7 degrees)",
                                 maximum=MAX_ITERATION_RUNS)
    holdout: int = _field(4, "iterations: held-out starts that decide when to stop",
                          maximum=MAX_ITERATION_RUNS)
    iteration_steps: int = _field(1000, "iterations: step limit of each greedy run "
                                        "(a run that lasts is cut: its merit is a bound)",
                                  maximum=MAX_STEPS)

    def validate(self) -> None:
        """Raises `InvalidInputError` naming the first bad field."""
        validate_fields(self)
        check_lookahead(len(action_table("5", 0.0)), self.depth, self.hold)
        # The MSS start box must lie inside the task's start region (upright side of a fall).
        check_real("start_angle", self.start_angle, 0.0, FALL_TILT, high_open=True)
        check_real("start_rate", self.start_rate, 0.0, MAX_START_RATE)
        for name in ("gamma", "C", "q_gamma", "q_C"):
            check_real(name, getattr(self, name), 0.0, low_open=True)
        feature_indices(STATE_NAMES, self.features)
        feature_indices(STATE_NAMES, self.q_features)
        # The rankers' memory bounds, checked before any work (mirroring doubles).
        utility = constraint_count([self.length] * self.mss, self.constraints, self.n_pairs)
        for ranker, count, mirror, flag in (
                (self.ranker, utility, self.mirror, "rank-pairs"),
                (self.q_ranker, self.pairs if self.method == "diva-mf" else 0, self.q_mirror,
                 "pairs")):
            try:
                check_constraint_count(count * (2 if mirror else 1), ranker)
            except InvalidInputError as error:
                raise InvalidInputError(f"--{flag}: {error}") from None
        check_iterations(self)
        limit = math.degrees(FALL_TILT)
        check_real("initial_tilt (degrees)", self.initial_tilt, -limit, limit, low_open=True,
                   high_open=True)

    @property
    def initial_state(self) -> np.ndarray:
        """The balance episode's start (θ, ω, dθ/dt, dω/dt): upright or leaning."""
        return np.array([0.0, math.radians(self.initial_tilt), 0.0, 0.0])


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


def start_sampler(config: BicycleConfig):
    """``rng -> state``: the MSS start box, angles ±`start_angle`, rates ±`start_rate`."""
    a, r = config.start_angle, config.start_rate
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
    start = start_sampler(config)
    length = config.length
    if config.model == "mujoco":
        return murphy_sequences(env, n=config.mss, length=length, behaviour=config.behaviour,
                                start=start, seed=rng, stride=config.stride,
                                stop_on_termination=config.until == "fall", simulator=world)
    bike = RandlovBicycle(config.actions, seed=rng.integers(2**63))
    action = behaviour_index(config.behaviour, bike.action_names)

    def reset(rng):
        bike.state[:] = start(rng)

    terminated = bike.fallen if config.until == "fall" else None
    return simulate_sequences(bike, reset, config.mss, length, action, rng,
                              stride=config.stride, terminated=terminated, step=bike.act)


def randlov_episode(config: BicycleConfig, utility, seed: int,
                    qutility=None, start=None, steps: int | None = None
                    ) -> tuple[np.ndarray, np.ndarray]:
    """One balance episode on Randløv's model from `start` (default
    `config.initial_state`), until the fall or `steps` (default `config.steps`): the
    states (the start included) and the actions."""
    real = RandlovBicycle(config.actions, seed=seed)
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


def fit_qutility(config: BicycleConfig, utility, rng: np.random.Generator, env=None,
                 world: MuJoCoSimulator | None = None):
    """Transitions along random-control falls from the MSS start region (the late variant,
    or each action held `q_hold` steps), and the Qutility ranked by the gain of
    `utility` (on MuJoCo through `world`, the environment's ``through_task``
    simulator)."""
    start = start_sampler(config)
    late = config.q_hold == 1
    if config.model == "mujoco":
        if world is None:
            world = MuJoCoSimulator.from_env(env, through_task=True)
        with preserved(world) as sim:
            transitions = trajectory_transitions(
                sim, lambda rng: set_start(env, start, rng), config.transitions, late=late,
                hold=config.q_hold, terminated=lambda: env.task.fallen(env.physics),
                seed=rng)
    else:
        bike = RandlovBicycle(config.actions, seed=rng.integers(2**63))

        def reset(rng):
            bike.state[:] = start(rng)

        transitions = trajectory_transitions(bike, reset, config.transitions, late=late,
                                             hold=config.q_hold, step=bike.act,
                                             terminated=bike.fallen, seed=rng)
    controls = action_table(config.actions, drive=0.0)
    mirror = {}
    if config.q_mirror:
        mirror = {"symmetry": SYMMETRY, "action_map": reflected_actions(
            np.array(list(controls.values())), CONTROL_SYMMETRY).tolist()}
    qutility = Qutility(n_actions=len(controls), n_pairs=config.pairs, kappa=config.kappa,
                        gamma=config.q_gamma, C=config.q_C, ranker=config.q_ranker,
                        features=(None if config.q_features is None else
                                  feature_indices(STATE_NAMES, config.q_features).tolist()),
                        random_state=int(rng.integers(2**31)), **mirror)
    return qutility.fit(transitions, utility)


def bicycle_ranker(config: BicycleConfig, seed: int):
    """The (unfitted) ranker of `config` on its selected features: exact RankSVM or the
    linear-time FastRankSVM, mirrored through the selected components' symmetry."""
    indices = feature_indices(STATE_NAMES, config.features)
    symmetry = select_symmetry(SYMMETRY, indices) if config.mirror else None
    return make_ranker(config.ranker, gamma=config.gamma, C=config.C,
                       constraints=config.constraints, n_pairs=config.n_pairs,
                       random_state=seed, symmetry=symmetry)


@dataclasses.dataclass
class Learned:
    """Everything run `seed` learns from and learns.

    Attributes:
      env: the MuJoCo environment (None on Randløv's model).
      rng: the run's generator after sampling the MSS (the Qutility draws from it next).
      sequences: the MSS, full 4-D states.
      ranker: the ranker fitted on the selected features of `sequences`.
      utility: `ranker` called on full states (what the look-ahead scores leaves with).
      world: the MuJoCo environment's own-step simulator (None on Randløv's model),
        built once and handed to everything that generates data on it.
    """

    env: object
    rng: np.random.Generator
    sequences: list[np.ndarray]
    ranker: object
    utility: FeatureUtility
    world: MuJoCoSimulator | None = None


def make_env(config: BicycleConfig, seed: int):
    """The MuJoCo bicycle of run `seed`, starting from `config.initial_state`."""
    return tasks.load("bicycle", "balance", {
        "random": seed, "actions": config.actions,
        "initial_state": config.initial_state if config.initial_tilt else None,
        # A hair over the limit so that float rounding cannot cut the last step.
        "time_limit": (config.steps + 0.5) * 0.01})


def learn(config: BicycleConfig, seed: int) -> Learned:
    """The MSS of run `seed` and the utility ranked from them."""
    config.validate()
    rng = np.random.default_rng(seed)
    env = world = None
    if config.model == "mujoco":
        env = make_env(config, seed)
        world = MuJoCoSimulator.from_env(env, through_task=True)
    sequences = sample_sequences(config, rng, env, world)
    indices = feature_indices(STATE_NAMES, config.features)
    ranker = bicycle_ranker(config, seed).fit([s[:, indices] for s in sequences])
    return Learned(env, rng, sequences, ranker, FeatureUtility(ranker, indices), world)


# Each iteration's pairs: fewer than the hill car's, as mirroring doubles them (the exact
# ranker holds 6,000); a margin of 10 steps (0.1 s) between steps-to-fall.
ITERATION_SETTINGS = IterationSettings(local_pairs=1000, global_pairs=1000, mss_pairs=800,
                                       margin=10.0)
_LEAN = np.array([0.05, math.radians(7.0), 0.2, 0.2])  # iteration starts: ±θ, ±ω, ±rates


def iterate_bicycle_utility(config: BicycleConfig, learned: Learned, seed: int,
                            stop: bool = True, progress: bool = False) -> list[Iterate]:
    """Rank policy iteration (`diva.iteration`, the fall as the event) from run `seed`'s
    plain utility: greedy runs of at most `config.iteration_steps` from random leans, a
    fixed held-out set of leans. Their seeds are drawn from `seed` above 2**31, apart
    from every balance episode's seed."""
    rng = np.random.default_rng([seed, 1])
    indices = feature_indices(STATE_NAMES, config.features)
    short = dataclasses.replace(config, steps=config.iteration_steps, initial_tilt=0.0)
    env = make_env(short, seed) if config.model == "mujoco" else None

    def runs(utility, count, base):
        out = []
        policy = (GreedyPolicy(env, utility, depth=config.depth, hold=config.hold)
                  if config.model == "mujoco" else None)
        for i in range(count):
            episode_seed = ITERATION_SEED + base + i
            start = np.random.default_rng(episode_seed).uniform(-_LEAN, _LEAN)
            if config.model == "mujoco":
                (done,) = evaluate(env, policy, episodes=1, seed=episode_seed, record=True,
                                   starts=[start])
                states = done["states"]
                fell = bool(env.task.fallen(env.physics))
            else:
                states, _ = randlov_episode(short, utility, episode_seed, start=start)
                fell = len(states) - 1 < short.steps
            out.append(Run(states, fell))
        return out

    holdout_base = int(rng.integers(2**29))
    sequences = learned.sequences

    def fit(b, w):
        return FeatureUtility(bicycle_ranker(config, seed).fit_pairs(b, w), indices)

    return rank_iteration(
        learned.utility,
        mss_pairs(sequences, config.constraints, config.n_pairs, rng, features=indices),
        rollouts=lambda utility, k: runs(
            utility, config.iteration_runs,
            2**29 + int(np.random.default_rng([seed, 2, k]).integers(2**29))),
        holdout=lambda utility: runs(utility, config.holdout, holdout_base), fit=fit,
        kind="fall", iterations=config.iterations,
        transitions=sum((len(q) - 1) * config.stride for q in sequences),
        settings=dataclasses.replace(ITERATION_SETTINGS, runs=config.iteration_runs,
                                     holdout=config.holdout),
        rng=rng, features=indices, stop=stop, progress=progress)


def run_once(config: BicycleConfig, seed: int) -> dict:
    """One run: learn a utility from fresh MSS (seeded by `seed`), balance from upright."""
    config.validate()
    t0 = time.perf_counter()
    learned = learn(config, seed)
    env = learned.env
    qutility = (fit_qutility(config, learned.utility, learned.rng, env, learned.world)
                if config.method == "diva-mf" else None)
    utility, extra = learned.utility, {}
    if config.iterations:
        history = iterate_bicycle_utility(config, learned, seed)
        utility = best_iterate(history).utility
        extra = iteration_record(history)
    t1 = time.perf_counter()
    if config.model == "mujoco":
        policy = (GreedyPolicy(env, utility, depth=config.depth, hold=config.hold)
                  if qutility is None else QPolicy(env, qutility))
        (episode,) = evaluate(env, policy, episodes=1, seed=seed)
        steps = min(episode["steps"], config.steps)
        success = episode["success"] and steps >= config.steps
    else:
        _, actions = randlov_episode(config, utility, seed, qutility)
        steps = len(actions)
        success = steps >= config.steps
    t2 = time.perf_counter()
    if qutility is not None:
        extra["pair_sampling"] = qutility.pair_stats_
    extra["support_vectors"] = len(getattr(learned.ranker, "dual_coef_", ()))
    return {"seed": int(seed), "steps": int(steps), "success": bool(success), **extra,
            "mss_states": int(sum(len(s) for s in learned.sequences)),
            "label_truthfulness": label_truthfulness(learned.sequences),
            "learn_s": t1 - t0, "balance_s": t2 - t1}


def record_run(config: BicycleConfig, seed: int, path) -> str:
    """Reruns run `seed` (the same utility) and writes a rerun recording of its episode:
    a 3D replay on the MuJoCo model, the balance state and actions on either model."""
    from diva.viz.recording import bicycle_poses, record_bicycle, record_states

    config.validate()
    if config.method != "diva":
        raise InvalidInputError("--rrd records model-based bicycle runs only (method 'diva'), "
                                f"got method {config.method!r}")
    learned = learn(config, seed)
    chosen = learned.utility
    if config.iterations:
        chosen = best_iterate(iterate_bicycle_utility(config, learned, seed)).utility
    utility = chosen.decision_function
    meta = {"task": "bicycle/balance", **dataclasses.asdict(config), "seed": seed}
    if config.model == "mujoco":
        env = learned.env
        policy = GreedyPolicy(env, chosen, depth=config.depth, hold=config.hold)
        poses, states, actions = bicycle_poses(env, policy, config.steps, seed=seed)
        return str(record_bicycle(path, env, poses, states, actions, utility, meta))
    states, actions = randlov_episode(config, chosen, seed)
    return str(record_states(path, states, actions, RANDLOV_DT, utility, meta))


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
        "config": {"task": "bicycle/balance", "method": "diva", **dataclasses.asdict(config)},
        "episodes": episodes,
        "summary": {
            "runs": runs,
            "balanced": sum(e["success"] for e in episodes),
            "success_rate": float(np.mean([e["success"] for e in episodes])),
            "median_steps": float(np.median(steps)),
            "label_truthfulness": float(np.mean([e["label_truthfulness"] for e in episodes])),
            "wall_s": time.perf_counter() - start,
        },
    }
