"""DIVA on dm_control.suite tasks through the adapters (short rollouts, fixed seeds)."""

import json

import numpy as np
import pytest
from dm_control import suite

import diva
from diva import tasks
from diva.baselines.energy_lqr import EnergyPumpLQR
from diva.hooks import hook
from diva.lookahead import LookAhead
from diva.mss import neutral_action
from diva.simulator import MuJoCoSimulator
from diva.study.suite import paper_config, suite_run
from diva.tasks.suite import TASKS, hanging_state


@pytest.mark.parametrize(("domain", "task"), TASKS)
def test_set_state_and_state_vector_round_trip(domain, task):
    env = tasks.load(domain, task, {"random": 0})
    env.reset()
    set_state = hook(env.task, "set_state")
    rng = np.random.default_rng(1)
    for _ in range(3):
        state = hook(env.task, "random_state")(rng)
        with env.physics.reset_context():
            set_state(env.physics, state)
        assert np.allclose(diva.state_vector(env), state)
    names = hook(env.task, "state_names")
    assert len(names) == len(state) == len(hook(env.task, "target_state"))


def test_angles_are_wrapped_and_zero_is_upright():
    env = tasks.load("pendulum", "swingup")
    env.reset()
    with env.physics.reset_context():
        env.physics.named.data.qpos["hinge"] = 2 * np.pi + 0.1
    assert diva.state_vector(env)[0] == pytest.approx(0.1)
    assert hook(env.task, "success")(env.physics)  # 0.1 rad from upright: the goal


def test_success_is_the_sparse_reward_region():
    env = tasks.load("pendulum", "swingup")
    env.reset()
    success = hook(env.task, "success")
    for angle, inside in ((0.1, True), (0.2, False), (np.pi, False)):
        with env.physics.reset_context():
            env.physics.named.data.qpos["hinge"] = angle
        assert success(env.physics) is inside
        assert (env.task.get_reward(env.physics) == 1.0) is inside


@pytest.mark.parametrize(("domain", "task"), [("pendulum", "swingup"), ("cartpole", "swingup"),
                                              ("acrobot", "swingup")])
def test_lookahead_leaves_equal_real_steps(domain, task):
    env = tasks.load(domain, task, {"random": 3})
    env.reset()
    for _ in range(5):
        env.step(np.ones(env.action_spec().shape))
    lookahead = LookAhead(MuJoCoSimulator.from_env(env), lambda s: np.zeros(len(s)))
    leaves = lookahead.leaf_states().copy()
    _, controls = diva.action_table(env)
    saved = env.physics.get_state().copy()
    for action, leaf in enumerate(leaves):
        with env.physics.reset_context():
            env.physics.set_state(saved)
        env.step(controls[action])
        np.testing.assert_allclose(diva.state_vector(env), leaf, rtol=0, atol=1e-12)


def test_murphy_sequences_defaults_work_on_a_raw_suite_task():
    env = suite.load("pendulum", "swingup", task_kwargs={"random": 0})
    names, controls = diva.action_table(env)
    assert names[neutral_action(names, controls)] == "+0"
    (mss,) = diva.murphy_sequences(env, length=50)  # neutral action, from the target
    assert mss.shape == (50, 2)
    assert np.allclose(mss[0], 0.0)  # upright at rest, and it stays (no push)
    (falling,) = diva.murphy_sequences(env, length=200, start="near_target", seed=2)
    assert abs(falling[-1, 0]) > 1.0  # the perturbed pole falls


def test_callable_start_without_a_set_state_hook_takes_the_physics_state():
    env = suite.load("point_mass", "easy", task_kwargs={"random": 0})
    assert hook(env.task, "set_state") is None
    start = np.array([0.1, -0.1, 0.0, 0.0])  # qpos, qvel
    (mss,) = diva.murphy_sequences(env, length=3, start=lambda rng: start)
    assert mss.shape[0] == 3
    with pytest.raises(diva.InvalidInputError, match="physics state"):
        diva.murphy_sequences(env, length=3, start=lambda rng: start[:2])
    with pytest.raises(diva.InvalidInputError, match="target_state"):
        diva.murphy_sequences(env, length=3, start="target")


def test_evaluate_from_chosen_starts_records_reached_and_held():
    env = tasks.load("pendulum", "swingup", {"random": 0, "time_limit": 8.0})
    policy = EnergyPumpLQR(env)
    down = hanging_state("pendulum")
    (episode,) = diva.evaluate(env, policy, episodes=1, starts=[down], record=True)
    np.testing.assert_allclose(episode["states"][0], down)
    assert episode["steps"] == 400
    assert episode["reached"] and episode["success"]
    assert 0 < episode["first_success"] < 400
    assert episode["return"] >= 400 - episode["first_success"] - 5  # held once up


def test_bad_domain_and_task_names_list_the_valid_ones():
    with pytest.raises(ValueError, match="pendulum"):
        tasks.load("pendulumm", "swingup")
    with pytest.raises(ValueError, match=r"\['swingup'\]"):
        tasks.load("pendulum", "balance")


def test_suite_run_swings_the_pendulum_up_from_hanging():
    config = paper_config(episodes=1, starts="hanging", seed=0)  # the paper's falls
    result, artifacts = suite_run(config)
    (episode,) = result["episodes"]
    assert episode["reached"] and episode["success"]
    assert result["summary"]["mean_return"] == pytest.approx(episode["return"])
    assert len(artifacts.sequences) == 3  # the neutral fall and the two pushes
    json.dumps(result)


def test_cli_suite_json_and_bad_names(cli_error, capsys):
    from diva import cli

    assert cli.main(["suite", "pendulum", "swingup", "--method", "hand", "--episodes", "1",
                     "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["task"] == "pendulum/swingup"
    code, err = cli_error(["suite", "cartpole", "swingupp"])
    assert code == 2 and "unknown suite task cartpole/swingupp" in err and err.count("\n") == 1


def test_an_adapted_task_is_not_kept_alive_by_the_registry():
    import gc
    import weakref

    env = tasks.load("pendulum", "swingup")
    hook(env.task, "state_vector")  # builds and caches its adapter
    task = weakref.ref(env.task)
    del env
    gc.collect()
    assert task() is None
