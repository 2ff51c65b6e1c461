"""Sampling planners over continuous controls, scored by DIVA's utility, batched through
`mujoco.rollout`.

The greedy look-ahead (`diva.lookahead`) enumerates a discrete action table, which stops
scaling past two or three actuators (3^6 = 729 leaves for the walker). The field's tool
for many actuators is sampling-based model-predictive control: sample control sequences
around a nominal plan, roll them out in parallel on the simulator, keep the best
(predictive sampling, Howell et al. 2022, "Predictive Sampling: Real-time Behaviour
Synthesis with MuJoCo"; the cross-entropy method, CEM, refits a Gaussian to the best few
and samples again). Here the objective is the utility U:

- a plan is `knots` control vectors over `horizon` control steps, each held for an equal
  share of the horizon (zero-order hold), within the actuators' control range;
- every decision shifts the previous best plan by one control step (warm start), samples
  ``samples - 1`` plans around it (Gaussian, ``noise`` times the half range; the nominal
  itself is sample 0), rolls all out from the current state in one `mujoco.rollout` call
  (a persistent thread pool), and scores each by U at its end (``objective="end"``), by the
  mean of U at the ends of its knots' shares (``"path"``: U along the plan, `knots`
  states of it), by U summed over the state after every control step (``"sum"``: a
  learned reward, D-REX's, planned as the task's reward is), or — the reward planner, the
  yardstick — by the task's own reward summed
  over every control step (``"reward"``; a task's ``batch_reward`` hook, where it has one,
  scores all of them in one call: `diva.tasks.suite_rewards`);
- ``method="cem"`` repeats sample-and-refit `iterations` times around the mean of the
  `elites` best;
- it returns the first control of the best plan (`continuous` policies: `diva.evaluate`
  steps with the vector itself).

The physics is left as it was (the rollout runs on its own `MjData`); leaves equal real
``env.step``s with the same controls for tasks whose `before_step` only sets the controls
(every `dm_control.suite` task; tested).
"""

import math
import os

import mujoco
import numpy as np
from dm_control.rl import control
from mujoco import rollout

from diva.actions import as_environment, observation_vector
from diva.checks import check_choice, check_int, check_real
from diva.errors import InvalidInputError
from diva.hooks import hook
from diva.lookahead import MAX_DECISION_STEPS, as_utility
from diva.simulator import _ROLLOUT_CONTROL, _ROLLOUT_STATE, PhysicsDivergenceError

PLANNERS = ("greedy", "sampling", "cem")  # greedy: the discrete look-ahead (diva.lookahead)
OBJECTIVES = ("end", "path", "sum", "reward")
MAX_PLANNED_STEPS = MAX_DECISION_STEPS  # physics steps rolled out per decision (samples x horizon)


def check_planner(samples, horizon, knots, iterations, elites, n_sub_steps: int = 1
                  ) -> tuple[int, int, int, int, int]:
    """The sampling planner's sizes as ints, within bounds: knots <= horizon, elites <=
    samples, and samples x horizon x iterations x `n_sub_steps` physics steps per decision
    at most `MAX_PLANNED_STEPS` (checked as a product, before any allocation)."""
    samples = check_int("samples", samples)
    horizon = check_int("horizon", horizon)
    knots = check_int("knots", knots, 1, horizon)
    iterations = check_int("plan_iterations", iterations)
    elites = check_int("elites", elites, 1, samples)
    steps = samples * horizon * iterations * int(n_sub_steps)
    if steps > MAX_PLANNED_STEPS:
        raise InvalidInputError(
            f"{samples} samples x {horizon} steps x {iterations} iterations x {n_sub_steps} "
            f"physics steps is {steps:,} physics steps per decision, more than the "
            f"{MAX_PLANNED_STEPS:,} allowed")
    return samples, horizon, knots, iterations, elites


class SamplingPlanner:
    """``policy(time_step) -> control vector``: predictive sampling or CEM over the
    actuators' controls, scored by `utility` (see the module doc).

    Args:
      env: a dm_control `Environment` (planned from ``env.physics`` as it is when called).
      utility: batch utility ``(n, d) -> (n,)`` or a fitted ranker, on the task's state
        vectors (unused with ``objective="reward"``).
      method: "sampling" (predictive sampling) or "cem".
      horizon: control steps each plan spans.
      knots: control vectors per plan (zero-order hold, equal shares of the horizon).
      samples: plans rolled out per iteration (the nominal included).
      noise: standard deviation of the samples around the nominal, a fraction of each
        actuator's half range.
      iterations: CEM's sample-and-refit rounds (predictive sampling: 1).
      elites: CEM's plans the Gaussian is refitted to (unused by predictive sampling).
      objective: "end", "path", "sum" or "reward" (see the module doc).
      seed: seed of the samples.
      nthread: rollout threads (None: the cores; 0: the calling thread only).
    """

    continuous = True

    def __init__(self, env, utility=None, *, method: str = "sampling", horizon: int = 50,
                 knots: int = 5, samples: int = 32, noise: float = 0.5,
                 iterations: int = 1, elites: int = 4, objective: str = "end",
                 seed: int = 0, nthread: int | None = None):
        self.env = env = as_environment(env)
        self.method = check_choice("method", method, PLANNERS[1:])
        self.objective = check_choice("objective", objective, OBJECTIVES)
        self.noise = check_real("noise", noise, 0.0)
        physics = env.physics
        self._model, self._data = physics.model.ptr, physics.data.ptr
        self.n_sub_steps = control.compute_n_steps(env.control_timestep(), physics.timestep())
        if self.method == "sampling":  # one round; no elites
            iterations, elites = 1, min(check_int("elites", elites),
                                        check_int("samples", samples))
        (self.samples, self.horizon, self.knots, self.iterations,
         self.elites) = check_planner(samples, horizon, knots, iterations, elites,
                                      self.n_sub_steps)
        if utility is None and self.objective != "reward":
            raise InvalidInputError(f"objective {objective!r} needs a utility")
        self.utility = None if utility is None else as_utility(utility)
        spec = env.action_spec()
        self.low = np.asarray(spec.minimum, dtype=float) * np.ones(spec.shape)
        self.high = np.asarray(spec.maximum, dtype=float) * np.ones(spec.shape)
        if not (np.all(np.isfinite(self.low)) and np.all(np.isfinite(self.high))):
            raise InvalidInputError("the sampling planner needs bounded controls (the "
                                    f"action spec is [{self.low}, {self.high}])")
        self._scale = (self.high - self.low) / 2
        self.seed = int(seed)
        self.reset()
        model = self._model
        threads = (os.cpu_count() or 1) if nthread is None else check_int("nthread",
                                                                          nthread, 0)
        self._runner = rollout.Rollout(nthread=threads)
        self._scratch = [mujoco.MjData(model) for _ in range(max(threads, 1))]
        self._state_size = mujoco.mj_stateSize(model, _ROLLOUT_STATE)
        self._control_size = mujoco.mj_stateSize(model, _ROLLOUT_CONTROL)
        self._dt = float(model.opt.timestep)
        # Knot k of a plan covers control steps [k H / K, (k + 1) H / K).
        self._knot_of_step = (np.arange(self.horizon) * self.knots) // self.horizon
        self._knot_ends = np.flatnonzero(np.diff(self._knot_of_step, append=self.knots))
        self._states_fn = hook(env.task, "state_vectors") if model.na == 0 else None
        self._batch_reward = hook(env.task, "batch_reward")
        self._state_fn = hook(env.task, "state_vector")

    def reset(self, episode_seed: int | None = None) -> None:
        """Starts an episode: the nominal plan back at zero controls and the samples' noise
        stream seeded from (`seed`, `episode_seed`), so that an episode's decisions do
        not depend on the episodes before it (`diva.evaluate` calls it at every reset).
        Without `episode_seed`, the stream of `seed` alone (as constructed)."""
        self._rng = np.random.default_rng(self.seed if episode_seed is None
                                          else [self.seed, int(episode_seed)])
        self.nominal = np.clip(np.zeros((self.knots, len(self.low))), self.low, self.high)

    def close(self) -> None:
        """Stops the rollout thread pool."""
        self._runner.close()

    # -- plans ----------------------------------------------------------------------------
    def shifted(self) -> np.ndarray:
        """The nominal plan moved one control step on (the warm start): each knot takes
        the previous plan's control one step after its own start (the last one held)."""
        starts = (np.arange(self.knots) * self.horizon + self.knots - 1) // self.knots
        later = np.minimum(starts + 1, self.horizon - 1)
        return self.nominal[self._knot_of_step[later]]

    def controls(self, plans: np.ndarray) -> np.ndarray:
        """Per-control-step controls ``(n, horizon, nu)`` of knot plans ``(n, K, nu)``."""
        return plans[:, self._knot_of_step]

    def rollout(self, plans: np.ndarray) -> np.ndarray:
        """The states (`mjSTATE_FULLPHYSICS` rows) at the end of every control step of each
        plan, ``(n, horizon, nstate)``, rolled out from the physics' current state, which
        is left as it was."""
        model, data = self._model, self._data
        n, steps = len(plans), self.horizon * self.n_sub_steps
        start = np.empty((n, self._state_size))
        mujoco.mj_getState(model, data, start[0], _ROLLOUT_STATE)
        start[1:] = start[0]
        applied = np.empty(self._control_size)
        mujoco.mj_getState(model, data, applied, _ROLLOUT_CONTROL)
        controls = np.empty((n, steps, self._control_size))
        controls[:] = applied  # the applied forces held, as env.step holds them
        controls[:, :, :model.nu] = np.repeat(self.controls(plans), self.n_sub_steps, axis=1)
        warm = np.repeat(data.qacc_warmstart[None, :], n, axis=0)
        out = np.empty((n, steps, self._state_size))
        self._runner.rollout([model] * n, self._scratch, start, controls,
                             control_spec=_ROLLOUT_CONTROL, skip_checks=True, nstep=steps,
                             initial_warmstart=warm, state=out)
        t0 = float(start[0, 0])
        if float(out[:, -1, 0].min()) < t0 + (steps - 0.5) * self._dt:  # MuJoCo reset a run
            raise PhysicsDivergenceError("MuJoCo reported an unstable simulation in a "
                                         "sampled plan and reset the data")
        return out[:, self.n_sub_steps - 1::self.n_sub_steps]

    # -- scores ---------------------------------------------------------------------------
    def state_vectors(self, rows: np.ndarray) -> np.ndarray:
        """The task's state vectors of FULLPHYSICS rows ``(m, nstate)``."""
        model = self._model
        nq, nv = model.nq, model.nv
        if self._states_fn is not None:
            return np.asarray(self._states_fn(self.env.physics, rows[:, 1:1 + nq],
                                              rows[:, 1 + nq:1 + nq + nv]), dtype=float)
        if self._state_fn is None:  # the flattened observation, as `diva.state_vector`
            return self._each(rows, lambda physics: observation_vector(
                self.env.task.get_observation(physics)))
        # A task's state vector reads qpos, qvel and act (as `MuJoCoSimulator.held_leaves`
        # assumes): no forward pass per row.
        return self._each(rows, self._state_fn, forward=False)

    def _each(self, rows: np.ndarray, read, controls: np.ndarray | None = None,
              forward: bool = True) -> np.ndarray:
        """``read(physics)`` with the physics put at each row (and its control; `forward`:
        its derived quantities computed), then put back."""
        model, data, physics = self._model, self._data, self.env.physics
        saved = np.empty(mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_INTEGRATION))
        mujoco.mj_getState(model, data, saved, mujoco.mjtState.mjSTATE_INTEGRATION)
        values = []
        try:
            for i, row in enumerate(rows):
                mujoco.mj_setState(model, data, row, _ROLLOUT_STATE)
                if controls is not None:
                    data.ctrl[:] = controls[i]
                if forward:
                    mujoco.mj_forward(model, data)
                values.append(read(physics))
        finally:
            mujoco.mj_setState(model, data, saved, mujoco.mjtState.mjSTATE_INTEGRATION)
            mujoco.mj_forward(model, data)
        return np.array(values, dtype=float)

    def scores(self, plans: np.ndarray) -> np.ndarray:
        """Each plan's score (higher is better) under the objective."""
        states = self.rollout(plans)
        n, horizon, size = states.shape
        if self.objective == "end":
            return self.utility(self.state_vectors(states[:, -1]))
        if self.objective == "path":  # U at the end of each knot's share, averaged
            ends = states[:, self._knot_ends]
            values = self.utility(self.state_vectors(ends.reshape(-1, size)))
            return np.asarray(values, dtype=float).reshape(n, self.knots).mean(axis=1)
        if self.objective == "sum":  # a learned reward of every control step's state
            values = self.utility(self.state_vectors(states.reshape(-1, size)))
            return np.asarray(values, dtype=float).reshape(n, horizon).sum(axis=1)
        task = self.env.task
        rows, controls = states.reshape(n * horizon, size), self.controls(plans).reshape(
            n * horizon, -1)
        if self._batch_reward is not None:  # the task's reward over the batch at once
            rewards = self._batch_reward(self._model, self._scratch[0], rows, controls,
                                         _ROLLOUT_STATE)
        else:
            rewards = self._each(rows, lambda physics: float(task.get_reward(physics)),
                                 controls)
        return rewards.reshape(n, horizon).sum(axis=1)

    # -- deciding -------------------------------------------------------------------------
    def plan(self) -> np.ndarray:
        """Plans from the physics' current state; the best plan becomes the nominal, and
        its knots ``(K, nu)`` are returned."""
        mean = self.shifted()
        spread = np.broadcast_to(self.noise * self._scale, mean.shape).copy()
        best, best_score = mean, -math.inf
        for _ in range(self.iterations):
            noise = self._rng.standard_normal((self.samples - 1, *mean.shape))
            plans = np.concatenate([mean[None], mean + noise * spread])
            plans = np.clip(plans, self.low, self.high)
            scores = self.scores(plans)
            if not np.all(np.isfinite(scores)):
                raise PhysicsDivergenceError("a sampled plan scored a non-finite value")
            top = int(np.argmax(scores))
            if scores[top] > best_score:
                best, best_score = plans[top], float(scores[top])
            if self.method == "cem":
                elite = plans[np.argsort(scores)[::-1][: self.elites]]
                mean = elite.mean(axis=0)
                # A floor keeps the search alive once the elites agree.
                spread = np.maximum(elite.std(axis=0), 0.05 * self.noise * self._scale)
        self.nominal = best
        self.last_score = best_score  # the best plan's predicted score (recordings show it)
        return best

    def __call__(self, time_step=None) -> np.ndarray:
        del time_step  # planned from the physics, which holds the full state
        return self.plan()[0].copy()
