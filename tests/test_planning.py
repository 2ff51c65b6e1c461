"""The sampling planner: its rollouts are real steps, its warm start and seed are exact,
its sizes are checked before any work."""

import dataclasses

import numpy as np
import pytest

import diva
from diva import tasks
from diva.planning import SamplingPlanner, check_planner


def _env(domain="cartpole", task="swingup", seed=3):
    env = tasks.load(domain, task, task_kwargs={"random": seed})
    env.reset()
    return env


def _distance_utility(states):  # a stand-in utility: any batch function of states
    return -np.abs(np.asarray(states)).sum(axis=1)


def test_rollout_states_equal_real_env_steps_and_leave_the_physics_alone():
    env = _env()
    planner = SamplingPlanner(env, _distance_utility, horizon=12, knots=3, samples=4,
                              nthread=0)
    plans = np.random.default_rng(0).uniform(-1, 1, size=(4, 3, 1))
    before = env.physics.get_state().copy()
    states = planner.rollout(plans)
    assert np.array_equal(env.physics.get_state(), before)
    nq, nv = env.physics.model.nq, env.physics.model.nv
    for control in planner.controls(plans)[2]:  # the third plan, stepped for real
        env.step(control)
    final = states[2, -1]
    assert np.array_equal(final[1:1 + nq], env.physics.data.qpos)
    assert np.array_equal(final[1 + nq:1 + nq + nv], env.physics.data.qvel)


def test_reward_objective_sums_the_rewards_that_env_step_returns():
    env = _env("point_mass", "easy")
    planner = SamplingPlanner(env, objective="reward", horizon=8, knots=2, samples=3,
                              nthread=1)
    plans = np.random.default_rng(1).uniform(-1, 1, size=(3, 2, 2))
    scores = planner.scores(plans)
    real = sum(env.step(c).reward for c in planner.controls(plans)[1])
    assert scores[1] == pytest.approx(real, rel=1e-12)


def test_one_sample_without_noise_keeps_the_shifted_nominal_plan():
    env = _env()
    planner = SamplingPlanner(env, _distance_utility, horizon=10, knots=5, samples=1,
                              noise=0.0, nthread=0)
    planner.nominal = np.array([[0.9], [-0.4], [0.2], [0.0], [-1.0]])
    # Knots span 2 steps each: one step on, each knot takes the second step of its own.
    expected = planner.shifted()
    assert np.array_equal(expected, planner.nominal)
    assert np.array_equal(planner.plan(), expected)
    assert planner(None)[0] == 0.9  # the first control of the kept plan


def test_same_seed_same_controls():
    runs = []
    for _ in range(2):
        env = _env()
        planner = SamplingPlanner(env, _distance_utility, horizon=20, knots=4, samples=8,
                                  seed=5, method="cem", iterations=2, elites=3, nthread=2)
        runs.append([env.step(planner(None)).reward for _ in range(4)])
    assert runs[0] == runs[1]


def test_evaluate_steps_a_continuous_policy_and_records_its_controls():
    env = _env("point_mass", "easy")
    planner = SamplingPlanner(env, _distance_utility, horizon=5, knots=1, samples=4,
                              nthread=0)
    env._step_limit = 6  # a short episode: dm_control counts steps against this
    (episode,) = diva.evaluate(env, planner, episodes=1, seed=0, record=True)
    assert episode["actions"].shape == (episode["steps"], 2)
    assert episode["actions"].dtype == float and np.all(np.abs(episode["actions"]) <= 1)


def test_sizes_are_refused_as_a_product_before_any_allocation():
    with pytest.raises(diva.InvalidInputError, match="physics steps per decision"):
        check_planner(samples=10_000, horizon=10_000, knots=5, iterations=1, elites=4)
    with pytest.raises(diva.InvalidInputError, match="knots"):
        check_planner(samples=8, horizon=5, knots=6, iterations=1, elites=4)
    with pytest.raises(diva.InvalidInputError, match="elites"):
        check_planner(samples=8, horizon=50, knots=5, iterations=2, elites=9)


def test_walker_stand_runs_the_pipeline_with_the_sampling_planner_and_records(tmp_path):
    from rerun.chunk import RrdReader

    from diva.hooks import hook
    from diva.study.suite import SuiteConfig, suite_run
    from diva.tasks.suite import DECLARED
    from diva.viz.recording import record

    assert ("walker", "stand") in DECLARED
    names = hook(tasks.load("walker", "stand").task, "state_names")
    config = SuiteConfig(domain="walker", task="stand", recipe="goal", random_mss=10,
                         mss_length=50, n_pairs=200, planner="sampling", horizon=4, knots=2,
                         samples=4, episodes=1, seed=1, features=names[:1] + names[2:])
    result, artifacts = suite_run(config, record=True)  # U without rootx, recorded
    assert result["utility"]["constraints"] > 0
    env = artifacts.env
    # Every MSS starts standing (and ends on leaving the standing region).
    standing = hook(env.task, "success")
    for sequence in artifacts.sequences:
        with env.physics.reset_context():
            hook(env.task, "set_state")(env.physics, sequence[0])
        assert standing(env.physics)
    (episode,) = artifacts.episodes
    assert episode["actions"].shape == (1000, 6) and result["summary"]["episodes"] == 1
    path = record(tmp_path / "walker.rrd", result, artifacts)
    rows: dict = {}
    for chunk in RrdReader(str(path)).store().stream().to_chunks():
        rows[chunk.entity_path] = rows.get(chunk.entity_path, 0) + chunk.num_rows
    assert rows["/episode/0/control/right_hip"] == 1 + 1000  # its series style, 1000 steps
    assert rows["/world/torso"] == 1001  # the walker drawn from its model, every step
    # U along the episode, the return so far and the planner's predicted score per
    # decision, and U on a 2-D slice through the episode (an 18-component state).
    assert rows["/episode/0/utility"] == rows["/episode/0/return"] == 1 + 1001
    assert rows["/episode/0/predicted"] == 1 + 1000
    assert "/phase/utility" in rows and "/phase/trajectory/0" in rows


def test_a_plan_too_large_for_the_tasks_physics_steps_is_one_line_before_work(cli_error):
    # 3,000 x 1,000 passes alone; the walker's 10 physics steps per control step do not.
    code, err = cli_error(["suite", "walker", "stand", "--planner", "sampling", "--samples",
                           "3000", "--horizon", "1000"])
    assert code == 2 and err.count("\n") == 1
    assert "x 10 physics steps is 30,000,000 physics steps per decision" in err


def test_path_score_is_the_mean_utility_at_the_end_of_each_knots_share():
    env = _env()
    planner = SamplingPlanner(env, _distance_utility, horizon=7, knots=3, samples=2,
                              objective="path", nthread=0)
    plans = np.random.default_rng(2).uniform(-1, 1, size=(2, 3, 1))
    score = planner.scores(plans)[0]
    ends = []
    for t, control in enumerate(planner.controls(plans)[0]):
        env.step(control)
        if t in (2, 4, 6):  # knots cover steps [0, 3), [3, 5), [5, 7)
            ends.append(hook_state(env))
    assert score == pytest.approx(np.mean(_distance_utility(np.array(ends))), rel=1e-12)


def hook_state(env):
    from diva.hooks import hook

    return hook(env.task, "state_vector")(env.physics)


def test_walker_goal_sequences_run_their_length_and_the_utility_ignores_left_out_features():
    from diva.features import state_names
    from diva.study import pipeline
    from diva.study.suite import SuiteTask, make_suite_env, paper_config

    common = dict(domain="walker", task="stand", recipe="goal", random_mss=4, mss_length=30,
                  n_pairs=200, seed=3)
    env = make_suite_env(paper_config(**common))
    names = state_names(env.task)
    short = SuiteTask(paper_config(**common), env).sequences()
    assert min(len(s) for s in short) < 30  # random torques leave the standing region
    kept = tuple(n for n in names if n != "rootx")
    config = paper_config(**common, until="length", features=kept)
    task = SuiteTask(config, env)
    learned = pipeline.learn(task, config.ranking)
    assert [len(s) for s in learned.sequences] == [30] * 4  # the fall and what follows
    both = SuiteTask(dataclasses.replace(config, neutral_mss=2), env).sequences()
    assert len(both) == 6  # the zero-torque falls added, the random ones unchanged
    for a, b in zip(both, learned.sequences, strict=False):
        np.testing.assert_array_equal(a, b)
    assert learned.ranker.n_features_in_ == len(names) - 1
    states = np.concatenate(learned.sequences)
    moved = states.copy()
    moved[:, names.index("rootx")] += 5.0  # walked 5 m on: the same value
    u = learned.utility.decision_function(states)
    np.testing.assert_array_equal(u, learned.utility.decision_function(moved))
    assert np.ptp(u) > 0
    assert learned.utility.n_constraints_ == learned.ranker.n_constraints_ > 0


def test_an_episode_reruns_alone_the_planner_reset_from_its_seed():
    # Episodes are independent: the planner's warm start and noise stream restart from
    # the episode's seed, so episode k of a longer run is episode k run alone.
    env = tasks.load("cartpole", "balance",
                     task_kwargs={"random": 0, "time_limit": 0.5})  # 50 control steps

    def planner():
        return SamplingPlanner(env, _distance_utility, horizon=6, knots=2, samples=6,
                               seed=4, nthread=0)

    several = diva.evaluate(env, planner(), episodes=3, seed=20, record=True)
    alone = diva.evaluate(env, planner(), episodes=1, seed=22, record=True)[0]
    assert several[2]["seed"] == alone["seed"] == 22
    np.testing.assert_array_equal(several[2]["actions"], alone["actions"])
    assert several[2]["return"] == alone["return"]
    assert not np.array_equal(several[0]["actions"], several[1]["actions"])


def test_on_step_disturbs_the_episode_before_each_decision():
    env = tasks.load("cartpole", "balance", task_kwargs={"random": 0, "time_limit": 0.2})
    seen = []

    def push(env, step):
        seen.append(step)
        if step == 3:
            env.physics.data.qvel[1] += 2.0  # a kick to the pole

    plain = diva.evaluate(env, lambda ts: 1, episodes=1, seed=0, record=True)[0]
    pushed = diva.evaluate(env, lambda ts: 1, episodes=1, seed=0, record=True,
                           on_step=push)[0]
    assert seen == list(range(plain["steps"]))
    np.testing.assert_array_equal(pushed["states"][:4], plain["states"][:4])
    assert not np.allclose(pushed["states"][4], plain["states"][4])


BATCH_TASKS = [("pendulum", "swingup"), ("cartpole", "balance"), ("cartpole", "balance_sparse"),
               ("cartpole", "swingup"), ("cartpole", "two_poles"), ("acrobot", "swingup"),
               ("acrobot", "swingup_sparse"), ("point_mass", "easy"), ("reacher", "easy"),
               ("walker", "stand"), ("hopper", "stand")]


@pytest.mark.parametrize(("domain", "task"), BATCH_TASKS)
def test_the_reward_planners_batch_equals_the_tasks_reward_row_by_row(domain, task):
    # The batch computes the suite's formula over arrays (its own `rewards.tolerance`),
    # from the kinematics alone, or from the state rows alone (the pendulum's and the
    # cartpoles' cosines of hinge angles in place of their poles' zz): the same value as
    # get_reward after a full mj_forward, to rounding (another arithmetic and shape).
    from diva.hooks import hook

    env = tasks.load(domain, task, task_kwargs={"random": 5})
    env.reset()
    assert env.task.batch_reward is not None
    planner = SamplingPlanner(env, objective="reward", horizon=8, knots=4, samples=6,
                              noise=1.0, seed=1, nthread=0)
    rng = np.random.default_rng(2)
    values = []
    # Planned from the goal and from a random state: the rewards vary between them.
    for start in (hook(env.task, "target_state"), hook(env.task, "random_state")(rng)):
        with env.physics.reset_context():
            hook(env.task, "set_state")(env.physics, start)
        plans = np.clip(rng.normal(0, 1, (6, 4, len(planner.low))), planner.low,
                        planner.high)
        rows = planner.rollout(plans).reshape(48, -1)
        controls = planner.controls(plans).reshape(48, -1)
        batch = env.task.batch_reward(planner._model, planner._scratch[0], rows, controls,
                                      planner_state_spec())
        each = planner._each(rows, lambda physics: float(env.task.get_reward(physics)),
                             controls)
        np.testing.assert_allclose(batch, each, rtol=1e-12, atol=1e-12)
        values += list(each)
    assert len(set(np.round(values, 6))) > 1
    planner.close()


def planner_state_spec():
    from diva.simulator import _ROLLOUT_STATE

    return _ROLLOUT_STATE
