"""DIVA on the rider-and-bicycle: learn a utility from Murphy sequences, balance by look-ahead.

One run = new MSS from random states under random control -> RankSVM -> greedy look-ahead
from upright until a fall or the step limit. The same code runs on the MuJoCo bicycle
(`diva.tasks.bicycle`) and on Randløv's analytic equations (`diva.tasks.randlov`).
`BicycleConfig()` is the paper's recipe; `default_variant()` the variant this project
found to balance (docs/bicycle.md).
"""

import dataclasses
import math
import time

import numpy as np
from joblib import Parallel, delayed
from tqdm.auto import tqdm

from diva import tasks
from diva.evaluation import evaluate
from diva.fast_ranking import FastRankSVM
from diva.lookahead import GreedyPolicy, LookAhead
from diva.mss import behaviour_index, murphy_sequences, set_start, simulate_sequences
from diva.qutility import QPolicy, Qutility, trajectory_transitions
from diva.ranking import RankSVM
from diva.simulator import MuJoCoSimulator
from diva.tasks.randlov import DT as RANDLOV_DT
from diva.tasks.randlov import RandlovBicycle

MODELS = ("mujoco", "randlov")


@dataclasses.dataclass
class BicycleConfig:
    """One DIVA bicycle setting; the defaults are the paper's recipe."""

    model: str = "mujoco"  # "mujoco" or "randlov"
    mss: int = 20  # number of Murphy sequences
    length: int = 5  # states per sequence (with until="fall": at most)
    stride: int = 1  # control steps between recorded states
    until: str = "length"  # "length" (fixed length) or "fall" (run until the fall)
    behaviour: str = "random"  # MSS actions: "random" (uniform) or an action name
    start_angle: float = 0.05  # MSS starts: θ, ω ~ U[-a, a] (rad) ...
    start_rate: float = 0.2  # ... and their rates ~ U[-r, r] (rad/s)
    mirror: bool = False  # symmetry augmentation s -> -s in the ranker
    constraints: str = "all"  # within-sequence pairs: "all", "consecutive", "sampled"
    n_pairs: int = 2000  # for constraints="sampled"
    ranker: str = "exact"  # "exact" (RankSVM) or "fast" (FastRankSVM)
    gamma: float = 10.0  # kernel width on states scaled to [0, 1]
    C: float = 1.0
    depth: int = 2  # look-ahead depth
    hold: int = 1  # control steps each look-ahead action is held
    actions: str = "5"  # "5" (paper) or "9" (Randløv)
    steps: int = 30000  # balance target (control steps of 0.01 s)
    # Model-free DIVA (method="diva-mf"): a Qutility on (s, a, s', a', s'') transitions.
    method: str = "diva"  # "diva" (look-ahead) or "diva-mf" (Qutility, no simulator)
    transitions: int = 5000  # consecutive transitions along random-control falls
    pairs: int = 5000  # the paper's 5,000 κ-close pairs
    kappa: float = 0.01  # the paper's 1 % of the diameter
    q_gamma: float = 10.0
    q_C: float = 1.0

    def validate(self) -> None:
        """Raises ValueError naming the first bad field."""
        if self.model not in MODELS:
            raise ValueError(f"model must be one of {MODELS}, got {self.model!r}")
        if self.method not in ("diva", "diva-mf"):
            raise ValueError(f"method must be 'diva' or 'diva-mf', got {self.method!r}")
        if not (isinstance(self.kappa, int | float) and 0.0 < self.kappa <= 1.0):
            raise ValueError(f"kappa must be in (0, 1], got {self.kappa!r}")
        if self.ranker not in ("exact", "fast"):
            raise ValueError(f"ranker must be 'exact' or 'fast', got {self.ranker!r}")
        if self.until not in ("length", "fall"):
            raise ValueError(f"until must be 'length' or 'fall', got {self.until!r}")
        for name in ("mss", "length", "stride", "n_pairs", "depth", "hold", "steps",
                     "transitions", "pairs"):
            value = getattr(self, name)
            minimum = 2 if name == "length" else 1
            if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
                raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
        for name in ("start_angle", "start_rate", "gamma", "C"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value >= 0):
                raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")


def default_variant(**changes) -> BicycleConfig:
    """The lightest-prior variant found to balance Randløv's bicycle (docs/bicycle.md): the
    paper's 20 MSS of 5 states from random states under random control, but with the
    states recorded every 10th control step (0.1 s apart, so "later is worse" holds in
    ~80 % of pairs instead of ~55 %), and left-right mirroring (s -> -s) in the ranker.
    Look-ahead, gamma, C and constraints are the paper's."""
    return dataclasses.replace(BicycleConfig(stride=10, mirror=True), **changes)


def _start_sampler(config: BicycleConfig):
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


def _sequences(config: BicycleConfig, rng: np.random.Generator, env=None):
    start = _start_sampler(config)
    length = config.length
    if config.model == "mujoco":
        return murphy_sequences(env, n=config.mss, length=length, behaviour=config.behaviour,
                                start=start, seed=rng, stride=config.stride,
                                stop_on_termination=config.until == "fall")
    bike = RandlovBicycle(config.actions, seed=rng.integers(2**63))
    action = behaviour_index(config.behaviour, bike.action_names)

    def reset(rng):
        bike.state[:] = start(rng)

    terminated = bike.fallen if config.until == "fall" else None
    return simulate_sequences(bike, reset, config.mss, length, action, rng,
                              stride=config.stride, terminated=terminated, step=bike.act)


def _randlov_episode(config: BicycleConfig, ranker, seed: int,
                     qutility=None) -> tuple[np.ndarray, np.ndarray]:
    """One balance episode on Randløv's model from upright, until the fall or
    `config.steps`: the states (the start included) and the actions."""
    real = RandlovBicycle(config.actions, seed=seed)
    planner = RandlovBicycle(config.actions, noise=0.0)
    lookahead = LookAhead(planner, ranker, depth=config.depth, hold=config.hold)
    states, actions = [real.state_vector()], []
    for _ in range(config.steps):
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


def _qutility(config: BicycleConfig, ranker, rng: np.random.Generator, env=None):
    """Late-variant transitions along random-control falls from the MSS start region, and
    the Qutility ranked by the gain of `ranker`."""
    start = _start_sampler(config)
    if config.model == "mujoco":
        sim = MuJoCoSimulator.from_env(env, through_task=True)
        saved = sim.new_buffer()
        sim.save(saved)
        try:
            transitions = trajectory_transitions(
                sim, lambda rng: set_start(env, start, rng), config.transitions, late=True,
                terminated=lambda: env.task.fallen(env.physics), seed=rng)
        finally:
            sim.restore(saved)
    else:
        bike = RandlovBicycle(config.actions, seed=rng.integers(2**63))

        def reset(rng):
            bike.state[:] = start(rng)

        transitions = trajectory_transitions(bike, reset, config.transitions, late=True,
                                             step=bike.act, terminated=bike.fallen, seed=rng)
    qutility = Qutility(n_actions=len(RandlovBicycle(config.actions).controls),
                        n_pairs=config.pairs, kappa=config.kappa, gamma=config.q_gamma,
                        C=config.q_C, random_state=int(rng.integers(2**31)))
    return qutility.fit(transitions, ranker)


def make_ranker(config: BicycleConfig, seed: int):
    """The (unfitted) ranker of `config`: exact RankSVM or the linear-time FastRankSVM."""
    kind = RankSVM if config.ranker == "exact" else FastRankSVM
    symmetry = RandlovBicycle.symmetry if config.mirror else None
    return kind(gamma=config.gamma, C=config.C, constraints=config.constraints,
                n_pairs=config.n_pairs, random_state=seed, symmetry=symmetry)


def _learn(config: BicycleConfig, seed: int):
    """The environment (MuJoCo model only, else None), the run's RNG after sampling, the
    MSS and the ranker fitted to them: everything run `seed` learns from."""
    rng = np.random.default_rng(seed)
    env = None
    if config.model == "mujoco":
        env = tasks.load("bicycle", "balance", {
            "random": seed, "actions": config.actions,
            # A hair over the limit so that float rounding cannot cut the last step.
            "time_limit": (config.steps + 0.5) * 0.01})
    sequences = _sequences(config, rng, env)
    ranker = make_ranker(config, seed).fit(sequences)
    return env, rng, sequences, ranker


def run_once(config: BicycleConfig, seed: int) -> dict:
    """One run: learn a utility from fresh MSS (seeded by `seed`), balance from upright."""
    config.validate()
    t0 = time.perf_counter()
    env, rng, sequences, ranker = _learn(config, seed)
    qutility = _qutility(config, ranker, rng, env) if config.method == "diva-mf" else None
    t1 = time.perf_counter()
    if config.model == "mujoco":
        policy = (GreedyPolicy(env, ranker, depth=config.depth, hold=config.hold)
                  if qutility is None else QPolicy(env, qutility))
        (episode,) = evaluate(env, policy, episodes=1, seed=seed)
        steps = min(episode["steps"], config.steps)
        success = episode["success"] and steps >= config.steps
    else:
        _, actions = _randlov_episode(config, ranker, seed, qutility)
        steps = len(actions)
        success = steps >= config.steps
    t2 = time.perf_counter()
    extra = {} if qutility is None else {"pair_sampling": qutility.pair_stats_}
    extra["support_vectors"] = len(getattr(ranker, "dual_coef_", ()))
    return {"seed": int(seed), "steps": int(steps), "success": bool(success), **extra,
            "mss_states": int(sum(len(s) for s in sequences)),
            "label_truthfulness": label_truthfulness(sequences),
            "learn_s": t1 - t0, "balance_s": t2 - t1}


def record_run(config: BicycleConfig, seed: int, path) -> str:
    """Reruns run `seed` (the same utility) and writes a rerun recording of its episode:
    a 3D replay on the MuJoCo model, the balance state and actions on either model."""
    from diva.viz.recording import bicycle_poses, record_bicycle, record_states

    config.validate()
    if config.method != "diva":
        raise ValueError("--rrd records model-based bicycle runs only (method 'diva'), "
                         f"got method {config.method!r}")
    env, _, _, ranker = _learn(config, seed)
    meta = {"task": "bicycle/balance", **dataclasses.asdict(config), "seed": seed}
    if config.model == "mujoco":
        policy = GreedyPolicy(env, ranker, depth=config.depth, hold=config.hold)
        poses, states, actions = bicycle_poses(env, policy, config.steps, seed=seed)
        return str(record_bicycle(path, env, poses, states, actions,
                                  ranker.decision_function, meta))
    states, actions = _randlov_episode(config, ranker, seed)
    return str(record_states(path, states, actions, RANDLOV_DT, ranker.decision_function,
                             meta))


def run_many(config: BicycleConfig, runs: int, seed: int = 0, n_jobs: int = -1,
             progress: bool = False) -> dict:
    """`runs` independent runs (seeds ``seed .. seed + runs - 1``) over the cores; returns
    ``{"config", "episodes", "summary"}``."""
    config.validate()
    if isinstance(runs, bool) or not isinstance(runs, int) or runs < 1:
        raise ValueError(f"runs must be an integer >= 1, got {runs!r}")
    seeds = range(seed, seed + runs)
    start = time.perf_counter()
    jobs = Parallel(n_jobs=n_jobs, return_as="generator")(
        delayed(run_once)(config, s) for s in seeds)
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
