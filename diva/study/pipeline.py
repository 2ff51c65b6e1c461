"""The DIVA pipeline, composed once: bad behaviour -> MSS -> ranker -> (rank iteration) ->
(model-free Qutility) -> policy -> evaluation.

Every study runs it: the hill car, the bicycle on either model and the suite are presets
(a flat config whose stage fields come from `diva.study.sections`) plus a `Task` — the
parts that know their task: where its MSS come from, which state components the utility
sees, how a greedy run goes and ends, how an evaluation episode is scored. `run` takes
both and returns an `Outcome`; `learn` stops after the utility (recordings and figures
use it).
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np
from tqdm.auto import tqdm

from diva.baselines.drex import learn_reward
from diva.baselines.yardsticks import RandomPolicy, RewardPlanner
from diva.errors import InvalidInputError
from diva.evaluation import evaluate
from diva.fast_ranking import make_ranker
from diva.features import FeatureUtility
from diva.iteration import (
    Iterate,
    IterationSettings,
    Run,
    best_iterate,
    iteration_record,
    mss_pairs,
    rank_iteration,
)
from diva.lookahead import GreedyPolicy
from diva.planning import SamplingPlanner
from diva.qutility import QPolicy, Qutility
from diva.study import DIVA_METHODS, ITERATION_SEED, YARDSTICKS
from diva.study.sections import Drex, Iteration, ModelFree, Planning, Ranking


class Task:
    """A study's task-specific parts, for `run` and `learn` (override what differs).

    Attributes:
      seed: the run's seed (the ranker's random state; rank iteration's seeds are drawn
        from it).
      env: the dm_control environment the policy acts in (None where there is none, as on
        Randløv's equations: override `policy` and `episodes` then).
      features: indices of the state components the utility sees (None: all of them).
      symmetry: signs of the task's reflection on those components (None: none), ranked
        when the ranking section says ``mirror``.
      event: rank iteration's event, "goal" (entering the success region) or "fall".
      rollout_starts: each iteration's greedy runs are split evenly over these starts
        (None: the task's own seeded start), in this order, on consecutive seeds.
      iteration_settings: rank iteration's pair counts and margin (its runs and holdout
        come from the iteration section).
      seed_ranges: ``(span, offset)``: held-out runs are seeded at ``ITERATION_SEED +
        [0, span)``, iteration k's runs at ``ITERATION_SEED + offset + [0, span)``, both
        drawn from the run's seed.
    """

    seed: int = 0
    env = None
    features: np.ndarray | None = None
    symmetry: np.ndarray | None = None
    event: str = "goal"
    rollout_starts: tuple = (None,)
    iteration_settings: IterationSettings = IterationSettings()
    seed_ranges: tuple[int, int] = (2**29, 2**29)
    yardsticks: tuple[str, ...] = YARDSTICKS  # the methods `yardstick` serves

    def sequences(self) -> list[np.ndarray]:
        """The Murphy state sequences (full state vectors, later worse)."""
        raise NotImplementedError

    def learned_transitions(self, sequences: list[np.ndarray]) -> int:
        """Control steps run to produce `sequences`."""
        return sum(len(q) - 1 for q in sequences)

    def greedy_runs(self, utility, count: int, seed: int, start) -> list[Run]:
        """`count` runs of the greedy policy on `utility`, seeds ``seed, seed + 1, ...``,
        from `start` (one of `rollout_starts`), each to the event or a step limit."""
        raise NotImplementedError

    def qutility_data(self, model_free: ModelFree) -> tuple[list, dict]:
        """The transitions the Qutility is ranked from, and the `Qutility` keywords the
        task sets (``n_actions``, ``random_state``, ``features``, a mirror)."""
        raise NotImplementedError

    def qutility_pairs(self, model_free: ModelFree, transitions):
        """The transition pairs the Qutility ranks, ``(i, j)``; None (the default): the
        κ-close pairs it draws itself."""
        return None

    def policy(self, utility, qutility, planning: Planning):
        """The policy evaluated: greedy over `qutility` if given, else the planner of
        `planning` over `utility` (the look-ahead, or a sampling planner)."""
        if qutility is not None:
            return QPolicy(self.env, qutility)
        return make_planner(self.env, utility, planning, self.seed)

    def episodes(self, policy, record: bool, progress: bool) -> list[dict]:
        """The evaluation episodes of `policy`."""
        raise NotImplementedError

    # -- D-REX and the yardsticks (methods 'drex', 'hand', 'reward', 'random') ----------
    demonstrator_name = "hand controller"  # what `demonstrator` is, for the tables

    def demonstrator(self, env):
        """The task's demonstrator on `env` (D-REX's, and the 'hand' yardstick): a hand
        controller."""
        raise InvalidInputError(f"{type(self).__name__} has no demonstrator")

    def drex_env(self):
        """The environment D-REX's demonstrations and noisy rollouts run in."""
        return self.env

    def drex_rollouts(self, policy, count: int, seed: int) -> list[dict]:
        """`count` recorded episodes of `policy` in `drex_env` (seeds ``seed, ...``),
        from the task's own starts."""
        return evaluate(self.drex_env(), policy, episodes=count, seed=seed, record=True)

    def yardstick(self, method: str, planning: Planning):
        """The policy of yardstick `method` on `env`: the demonstrator, the planner of
        `planning` over the task's reward, or uniform random actions."""
        if method == "hand":
            return self.demonstrator(self.env)
        if method == "random":
            return RandomPolicy(self.env, seed=self.seed)
        return reward_planner(self.env, planning, self.seed)


@dataclasses.dataclass
class Learned:
    """What `learn` learned.

    Attributes:
      sequences: the MSS (full states).
      ranker: the ranker fitted to them (on the task's selected components).
      utility: `ranker` as a utility of full state vectors.
      history: the rank-iteration iterates, plain DIVA first (None without iteration).
      chosen: the utility to act on: `history`'s selected iterate, else `utility`.
      record: the JSON-ready iteration record (`diva.iteration.iteration_record`), or {}.
      transitions: control steps run to learn `chosen` (the MSS, and every iteration run).
      utility_s: seconds spent on the MSS and the plain ranker.
      task: the task it was learned on, with its environment and its generator as
        learning left it (what later stages draw from next), or None.
    """

    sequences: list[np.ndarray]
    ranker: object
    utility: object
    history: list[Iterate] | None
    chosen: object
    record: dict
    transitions: int
    utility_s: float
    task: Task | None = None


@dataclasses.dataclass
class Outcome:
    """What `run` did: the `Learned` utility, the Qutility (model-free), the policy, the
    evaluation episodes, seconds per stage, and the transitions used to learn."""

    learned: Learned
    qutility: Qutility | None
    policy: object
    episodes: list[dict]
    timings: dict
    transitions: int


@dataclasses.dataclass
class Artifacts:
    """What a study's run learned and did, for recordings, figures and benchmarks.

    Attributes:
      env: the environment the run used.
      ranker: the utility acted on (None for a yardstick): with rank iteration, the
        iterate selected on the held-out starts.
      sequences: the MSS it was ranked from.
      episodes: the evaluation episodes (with ``states`` and ``actions`` if recorded).
      policy: the policy evaluated (`GreedyPolicy`, `QPolicy`, or a yardstick).
      history: the rank-iteration iterates, plain DIVA first (None without iteration).
    """

    env: object
    ranker: object
    sequences: list
    episodes: list[dict]
    policy: object
    history: list | None = None


def make_planner(env, utility, planning: Planning, seed: int = 0, objective=None):
    """The planner of `planning` on `env` scored by `utility`: `GreedyPolicy`, or a
    `diva.planning.SamplingPlanner` seeded by `seed` (``objective="reward"``: scored by
    the task's reward instead, the yardstick; ``"sum"``: `utility` summed along the plan,
    a learned reward, the greedy look-ahead's through `RewardPlanner`)."""
    if planning.planner == "greedy":
        if objective == "sum":  # a learned reward summed along the look-ahead
            return RewardPlanner(env, depth=planning.depth, hold=planning.hold,
                                 reward=utility)
        return GreedyPolicy(env, utility, depth=planning.depth, hold=planning.hold)
    return SamplingPlanner(env, utility, method=planning.planner, horizon=planning.horizon,
                           knots=planning.knots, samples=planning.samples,
                           noise=planning.noise, iterations=planning.plan_iterations,
                           elites=planning.elites, seed=seed,
                           objective=objective or planning.plan_score)


def reward_planner(env, planning: Planning, seed: int = 0):
    """The planner of `planning` scoring its plans by the task's reward summed along
    them (the yardstick): `RewardPlanner` for the look-ahead, else the sampling planner's
    ``objective="reward"``."""
    if planning.planner == "greedy":
        return RewardPlanner(env, depth=planning.depth, hold=planning.hold)
    return make_planner(env, None, planning, seed, objective="reward")


def make_utility_ranker(ranking: Ranking, task: Task):
    """The unfitted ranker of `ranking` on `task`'s components (mirrored if asked)."""
    symmetry = task.symmetry if ranking.mirror else None
    return make_ranker(ranking.ranker, gamma=ranking.gamma, C=ranking.C,
                       constraints=ranking.constraints, n_pairs=ranking.n_pairs,
                       random_state=task.seed, symmetry=symmetry)


def _as_utility(ranker, task: Task):
    return ranker if task.features is None else FeatureUtility(ranker, task.features)


def iterate(task: Task, ranking: Ranking, iteration: Iteration, utility, sequences,
            stop: bool = True, progress: bool = False) -> list[Iterate]:
    """Rank policy iteration (`diva.iteration.rank_iteration`) from the plain `utility`
    ranked from `sequences`: each iteration's greedy runs over `task.rollout_starts`, a
    fixed held-out set of the task's own starts, seeds as `Task.seed_ranges` says."""
    rng = np.random.default_rng([task.seed, 1])
    span, offset = task.seed_ranges
    holdout_seed = ITERATION_SEED + int(rng.integers(span))

    def rollouts(candidate, k):
        seed = ITERATION_SEED + offset + int(np.random.default_rng([task.seed, 2, k])
                                            .integers(span))
        n, parts = iteration.iteration_runs, len(task.rollout_starts)
        counts = [n // parts] * (parts - 1) + [n - (parts - 1) * (n // parts)]
        runs = []
        for start, count in zip(task.rollout_starts, counts, strict=True):
            runs += task.greedy_runs(candidate, count, seed, start)
            seed += count
        return runs

    def fit(better, worse):
        return _as_utility(make_utility_ranker(ranking, task).fit_pairs(better, worse), task)

    return rank_iteration(
        utility, mss_pairs(sequences, ranking.constraints, ranking.n_pairs, rng,
                           features=task.features),
        rollouts=rollouts,
        holdout=lambda candidate: task.greedy_runs(candidate, iteration.holdout,
                                                   holdout_seed, None),
        fit=fit, kind=task.event, iterations=iteration.iterations,
        transitions=task.learned_transitions(sequences),
        settings=dataclasses.replace(task.iteration_settings, runs=iteration.iteration_runs,
                                     holdout=iteration.holdout),
        rng=rng, features=task.features, stop=stop, progress=progress)


def learn(task: Task, ranking: Ranking, iteration: Iteration | None = None,
          progress: bool = False, stop: bool = True) -> Learned:
    """The MSS of `task`, the utility ranked from them, and — if `iteration` asks for
    iterations — rank policy iteration from it."""
    t0 = time.perf_counter()
    # The two stages of learning U, shown as they run (seconds to a minute on the suite).
    # Closed before an error propagates, so that the error's line starts a line of its own.
    with tqdm(total=2, desc="learning U: Murphy sequences", disable=not progress,
              leave=False) as stages:
        sequences = task.sequences()
        stages.update()
        stages.set_description(f"learning U: ranking {sum(len(q) for q in sequences):,} "
                               "states")
        ranker = make_utility_ranker(ranking, task).fit(
            sequences if task.features is None else [q[:, task.features] for q in sequences])
        stages.update()
    utility = _as_utility(ranker, task)
    utility_s = time.perf_counter() - t0
    history, chosen, record = None, utility, {}
    transitions = task.learned_transitions(sequences)
    if iteration is not None and iteration.iterations:
        history = iterate(task, ranking, iteration, utility, sequences, stop, progress)
        chosen = best_iterate(history).utility
        record = iteration_record(history)
        transitions = record["transitions"]
    return Learned(sequences, ranker, utility, history, chosen, record, transitions, utility_s,
                   task)


def fit_qutility(task: Task, model_free: ModelFree, utility) -> Qutility:
    """The Qutility of `model_free` on `task`'s transitions, ranked by the gain of
    `utility`."""
    transitions, keywords = task.qutility_data(model_free)
    qutility = Qutility(n_pairs=model_free.pairs, kappa=model_free.kappa,
                        gamma=model_free.q_gamma, C=model_free.q_C,
                        action_scale=model_free.q_action_scale,
                        ranker=model_free.q_ranker, **keywords)
    return qutility.fit(transitions, utility,
                        pairs=task.qutility_pairs(model_free, transitions))


def learn_drex(task: Task, drex: Drex, ranking: Ranking, progress: bool = False) -> Learned:
    """D-REX's reward on `task` (`diva.baselines.drex.learn_reward`): the task's
    demonstrator, its clone (or itself) rolled out at each noise level, the reward on the
    components DIVA's utility sees, mirrored where `ranking` mirrors. As a `Learned`:
    the noisy rollouts' states stand where the MSS do; ``record["drex"]`` says what it
    learned from."""
    t0 = time.perf_counter()
    env = task.drex_env()
    with tqdm(total=1, desc="learning the D-REX reward", disable=not progress,
              leave=False) as bar:
        found = learn_reward(
            env, task.demonstrator(env), rollout=task.drex_rollouts,
            demonstrations=drex.drex_demos, rollouts=drex.drex_rollouts,
            snippet=drex.drex_snippet, pairs=drex.drex_pairs, gamma=drex.drex_gamma,
            C=drex.drex_C, clone=drex.drex_policy == "cloned", features=task.features,
            symmetry=task.symmetry if ranking.mirror else None, seed=task.seed)
        bar.update()
    record = {"drex": {"demonstrator": task.demonstrator_name, **found.record()}}
    return Learned([e["states"] for e in found.rollouts], found.reward, found.utility, None,
                   found.utility, record, found.transitions, time.perf_counter() - t0)


def run(task: Task, *, method: str, ranking: Ranking, planning: Planning,
        iteration: Iteration | None = None, model_free: ModelFree | None = None,
        drex: Drex | None = None, record: bool = False, progress: bool = False) -> Outcome:
    """The whole pipeline on `task`: `learn`, then (``method="diva-mf"``) the Qutility,
    the policy, and its evaluation episodes (with their states if `record`). Method
    ``"drex"`` learns D-REX's reward instead of U (`learn_drex`) and plans on it; a
    yardstick (one of `Task.yardsticks`: ``"hand"``, ``"reward"``, ``"random"``, served by
    `Task.yardstick`) learns nothing."""
    if method not in (*DIVA_METHODS, "drex", *task.yardsticks):
        raise InvalidInputError(f"method must be one of "
                                f"{(*DIVA_METHODS, 'drex', *task.yardsticks)}, got {method!r}")
    t0 = time.perf_counter()
    if method in task.yardsticks:
        learned = Learned([], None, None, None, None, {}, 0, 0.0)
        policy, qutility = task.yardstick(method, planning), None
        transitions = 0
    elif method == "drex":
        drex = drex or Drex()
        learned = learn_drex(task, drex, ranking, progress)
        qutility, transitions = None, learned.transitions
        policy = make_planner(task.env, learned.chosen, planning, task.seed,
                              objective="sum" if drex.drex_score == "sum" else None)
    else:
        learned = learn(task, ranking, iteration, progress)
        qutility, transitions = None, learned.transitions
        if method == "diva-mf":
            qutility = fit_qutility(task, model_free, learned.chosen)
            transitions += model_free.transitions
        policy = task.policy(learned.chosen, qutility, planning)
    t1 = time.perf_counter()
    episodes = task.episodes(policy, record, progress)
    t2 = time.perf_counter()
    return Outcome(learned, qutility, policy, episodes,
                   {"utility_s": learned.utility_s, "learn_s": t1 - t0,
                    "evaluate_s": t2 - t1}, transitions)


# The keys every preset's result holds (`result`), in this order; a method adds its own
# after them: rank iteration's record, D-REX's, the Qutility's pair statistics.
RESULT_KEYS = ("task", "config", "episodes", "summary", "timings", "utility", "transitions")


def utility_record(learned: Learned) -> dict | None:
    """What the utility acted on was ranked from: its sequences (the MSS, or D-REX's
    rollouts) and their states, its constraints and support states (0 for the
    linear-time ranker); None for a yardstick, which has none."""
    chosen = learned.chosen
    if chosen is None:
        return None
    inner = chosen.utility if isinstance(chosen, FeatureUtility) else chosen
    return {"sequences": len(learned.sequences),
            "states": int(sum(len(s) for s in learned.sequences)),
            "constraints": int(chosen.n_constraints_),
            "support_vectors": len(getattr(inner, "dual_coef_", ()))}


def result(task: str, config: dict, outcome: Outcome, episode_keys: tuple[str, ...],
           summary: dict) -> dict:
    """A preset's JSON-ready result of `outcome` (the schema every preset shares):
    ``task`` (its name), ``config`` (its fields), ``episodes`` (`episode_keys` of each),
    ``summary``, ``timings`` (seconds per stage), ``utility`` (`utility_record`),
    ``transitions`` (control steps learned from), then the method's own records."""
    learned = outcome.learned
    extra = {k: v for k, v in learned.record.items() if k != "transitions"}
    if outcome.qutility is not None:
        extra["pair_sampling"] = outcome.qutility.pair_stats_
    return {"task": task, "config": config,
            "episodes": [{k: e[k] for k in episode_keys} for e in outcome.episodes],
            "summary": summary, "timings": dict(outcome.timings),
            "utility": utility_record(learned), "transitions": outcome.transitions, **extra}


def artifacts(task: Task, outcome: Outcome) -> Artifacts:
    """The `Artifacts` of `outcome` on `task` (what a recording draws)."""
    learned = outcome.learned
    return Artifacts(task.env, learned.chosen, learned.sequences, outcome.episodes,
                     outcome.policy, learned.history)
