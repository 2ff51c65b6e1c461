"""The generic adapter: diva's hooks for any dm_control environment, read from its model."""

import json

import numpy as np
import pytest
from dm_control import suite

from diva import tasks
from diva.actions import action_table
from diva.baselines.yardsticks import RewardPlanner
from diva.errors import InvalidInputError
from diva.hooks import hook
from diva.mss import murphy_sequences
from diva.tasks.generic import ModelAdapter, adapt

# Every domain the any-task table names (balance_sparse: the cartpole's sparse reward).
DOMAINS = [("pendulum", "swingup"), ("cartpole", "balance_sparse"), ("acrobot", "swingup"),
           ("point_mass", "easy"), ("reacher", "easy")]


def _advance(env, actions):
    _, controls = action_table(env)
    for a in actions:
        env.step(controls[a])


@pytest.mark.parametrize(("domain", "task"), DOMAINS)
def test_state_round_trip_and_replay_through_the_model_adapter(domain, task):
    env = suite.load(domain, task, task_kwargs={"random": 3})
    adapter = adapt(env)  # the model's adapter, even where the suite has its own
    assert hook(env.task, "state_vector") == adapter.state_vector
    env.reset()
    rng = np.random.default_rng(0)
    n_actions = len(action_table(env)[0])
    _advance(env, rng.integers(n_actions, size=15))
    state = adapter.state_vector(env.physics)
    assert state.shape == (len(adapter.state_names),)
    later_actions = rng.integers(n_actions, size=5)
    _advance(env, later_actions)
    reference = adapter.state_vector(env.physics)
    with env.physics.reset_context():
        adapter.set_state(env.physics, state)
    np.testing.assert_array_equal(adapter.state_vector(env.physics), state)
    _advance(env, later_actions)  # the same actions from the restored state: the same run
    np.testing.assert_allclose(adapter.state_vector(env.physics), reference, atol=1e-9)
    low, high = adapter.state_bounds()
    assert np.all(low < high) and np.all(np.isfinite(low)) and np.all(np.isfinite(high))
    assert adapter.success(env.physics) in (True, False)
    with env.physics.reset_context():
        adapter.set_state(env.physics, adapter.target_state)
    assert adapter.success(env.physics)  # the target lies in the goal region


def test_names_and_episode_parameters_come_from_the_model():
    env = suite.load("reacher", "easy", task_kwargs={"random": 0})
    adapter = adapt(env)
    assert adapter.state_names == ("shoulder", "wrist", "shoulder_velocity", "wrist_velocity",
                                   "geom_pos[target].x", "geom_pos[target].y")
    # The target drawn by each episode is part of the state, and set_state moves it.
    env.reset()
    target = env.physics.named.model.geom_pos["target", :2].copy()
    np.testing.assert_array_equal(adapter.state_vector(env.physics)[4:], target)
    state = adapter.state_vector(env.physics)
    state[4:] = (0.1, -0.1)
    with env.physics.reset_context():
        adapter.set_state(env.physics, state)
    np.testing.assert_array_equal(env.physics.named.model.geom_pos["target", :2], (0.1, -0.1))
    # Unlimited hinges are wrapped angles with bounds +-pi; the wrist keeps its range.
    low, high = adapter.state_bounds()
    assert (low[0], high[0]) == (-np.pi, np.pi)
    np.testing.assert_allclose((low[1], high[1]), env.physics.named.model.jnt_range["wrist"])


def test_adapting_changes_neither_the_model_nor_the_physics():
    env = suite.load("reacher", "easy", task_kwargs={"random": 1})
    env.reset()
    target = env.physics.named.model.geom_pos["target"].copy()
    state = env.physics.get_state().copy()
    adapt(env)
    np.testing.assert_array_equal(env.physics.named.model.geom_pos["target"], target)
    np.testing.assert_array_equal(env.physics.get_state(), state)


def test_adapting_changes_no_episode():
    def first_state(adapted):
        env = suite.load("point_mass", "easy", task_kwargs={"random": 5})
        if adapted:
            adapt(env)
        env.reset()
        return env.physics.get_state().copy()

    np.testing.assert_array_equal(first_state(True), first_state(False))


def test_a_task_without_a_known_goal_is_refused_in_one_line_unless_declared():
    # cartpole/balance's reward is smooth: 1 only exactly upright and centred.
    env = suite.load("cartpole", "balance", task_kwargs={"random": 0})
    with pytest.raises(InvalidInputError, match="declare the goal") as refused:
        ModelAdapter(env)
    assert "\n" not in str(refused.value)

    def centred(physics):
        return bool(abs(physics.cart_position()) < 0.25
                    and physics.pole_angle_cosine()[0] > 0.995)

    adapter = adapt(env, success=centred)
    assert hook(env.task, "success") == adapter.success
    with env.physics.reset_context():
        adapter.set_state(env.physics, adapter.target_state)
    assert centred(env.physics)


def test_load_serves_every_suite_task_with_hooks():
    env = tasks.load("point_mass", "easy", task_kwargs={"random": 0})
    assert hook(env.task, "state_names") == ("root_x", "root_y", "root_x_velocity",
                                             "root_y_velocity")
    with pytest.raises(InvalidInputError, match="the tasks of point_mass are"):
        tasks.load("point_mass", "easyy")
    # The suite's own adapters stay where they exist.
    assert hook(tasks.load("cartpole", "balance").task, "state_names")[0] == "slider_position"


def test_goal_recipe_runs_until_the_success_region_is_left():
    env = tasks.load("point_mass", "easy", task_kwargs={"random": 0})
    success = hook(env.task, "success")
    sequences = murphy_sequences(env, n=5, length=400, behaviour="random", start="goal",
                                 seed=1, stop_when=lambda physics: not success(physics))
    set_state = hook(env.task, "set_state")
    for sequence in sequences:
        inside = []
        for state in sequence:
            with env.physics.reset_context():
                set_state(env.physics, state)
            inside.append(success(env.physics))
        assert inside[0] and all(inside[:-1])
        assert len(sequence) == 400 or not inside[-1]  # left the region, or ran out
    assert any(len(s) < 400 for s in sequences)


def test_reward_planner_sums_the_reward_of_real_steps_and_leaves_the_physics_alone():
    env = tasks.load("point_mass", "easy", task_kwargs={"random": 0})
    env.reset()
    start = hook(env.task, "target_state") + np.array([0.0, 0.0, 0.02, -0.01])  # drifting off
    with env.physics.reset_context():
        hook(env.task, "set_state")(env.physics, start)
    _, controls = action_table(env)
    planner = RewardPlanner(env, hold=3)
    before = env.physics.get_state().copy()
    planned = planner.sequence_returns()
    np.testing.assert_array_equal(env.physics.get_state(), before)
    simulator = planner.simulator
    root = simulator.new_buffer()
    simulator.save(root)
    for action, value in enumerate(planned):
        simulator.restore(root)
        real = sum(env.step(controls[action]).reward for _ in range(3))
        assert value == pytest.approx(real, abs=1e-9)
    simulator.restore(root)
    assert planned.max() > 0 and len(set(np.round(planned, 9))) > 1  # the sums tell apart
    assert planner() == int(np.argmax(planned))


def test_a_users_own_task_runs_the_whole_pipeline_from_the_cli(capsys, monkeypatch):
    """tests/tiny_user_task.py: a new MJCF model and task; it declares only its goal."""
    from diva import cli

    monkeypatch.syspath_prepend(str(__import__("pathlib").Path(__file__).parent))
    common = ["suite", "--env", "tiny_user_task:make_env", "--episodes", "4", "--json"]
    returns = {}
    for method in ("diva", "random"):
        assert cli.main([*common, "--method", method]) == 0
        result = json.loads(capsys.readouterr().out)
        returns[method] = result["summary"]["mean_return"]
        if method == "diva":
            assert result["task"] == "tiny_user_task:make_env"
            assert result["summary"]["reached"] >= 3 and result["transitions"] > 0
    assert returns["diva"] > returns["random"] + 10


def test_a_task_without_a_goal_is_refused_before_the_start_line(cli_error, monkeypatch):
    monkeypatch.syspath_prepend(str(__import__("pathlib").Path(__file__).parent))
    code, err = cli_error(["suite", "--env", "tiny_user_task:make_goalless_env"])
    assert code == 2 and err.count("\n") == 1 and "no goal region found" in err, err


@pytest.mark.parametrize(("args", "message"), [
    (["--env", "no_such_module:make"], "cannot import 'no_such_module'"),
    (["--env", "json"], "is 'module:function'"),
    (["--env", "json:nothing"], "json has no function 'nothing'"),
    (["--env", "json:loads", "pendulum", "swingup"], "not both"),
    ([], "not neither"),
    (["pendulum"], "give the task"),
    (["walker", "stand", "--method", "hand"], "method 'hand' drives"),
])
def test_a_bad_task_or_factory_is_one_line_before_any_work(args, message, cli_error):
    code, err = cli_error(["suite", *args])
    assert code == 2 and err.count("\n") == 1 and message in err, err


def test_goal_starts_without_a_goal_state_hook_are_drawn_until_one_is_a_success():
    # The suite's own cartpole adapter has no goal_state: its random states are tried.
    env = tasks.load("cartpole", "balance", task_kwargs={"random": 0})
    assert hook(env.task, "goal_state") is None
    success, set_state = hook(env.task, "success"), hook(env.task, "set_state")
    sequences = murphy_sequences(env, n=3, length=50, behaviour="random", start="goal", seed=2)
    for sequence in sequences:
        with env.physics.reset_context():
            set_state(env.physics, sequence[0])
        assert success(env.physics)


@pytest.mark.parametrize("domain", ["walker", "hopper"])
def test_standing_tasks_are_adapted_with_their_declared_standing_region(domain):
    if domain == "walker":  # its reward is 1 only exactly upright: alone, refused
        with pytest.raises(InvalidInputError, match="declare the goal"):
            ModelAdapter(suite.load(domain, "stand", task_kwargs={"random": 0}))
    env = tasks.load(domain, "stand", task_kwargs={"random": 4})
    env.reset()
    state_vector, set_state = hook(env.task, "state_vector"), hook(env.task, "set_state")
    success, goal_state = hook(env.task, "success"), hook(env.task, "goal_state")
    before = env.physics.get_state().copy()
    goals = [goal_state(env.physics, np.random.default_rng(k)) for k in range(5)]
    np.testing.assert_array_equal(env.physics.get_state(), before)  # sampling left it
    for state in [hook(env.task, "target_state"), *goals]:
        with env.physics.reset_context():
            set_state(env.physics, state)
        np.testing.assert_allclose(state_vector(env.physics), state, atol=1e-12)  # wrapped
        assert success(env.physics)
    assert not np.array_equal(goals[0], goals[1])


@pytest.mark.parametrize(("domain", "task"), suite.ALL_TASKS)
def test_every_suite_task_state_holds_every_joint_and_round_trips(domain, task, monkeypatch):
    # Adapters go by model: two_poles and three_poles share the one-pole cartpole's task
    # class but not its model, so they take the generic adapter and see every hinge. The
    # bounds' measurement is cut to one short run: only the state's layout is tested.
    from diva.tasks import generic
    from diva.tasks import suite as adapted

    monkeypatch.setattr(generic, "_MEASURE_EPISODES", 1)
    monkeypatch.setattr(generic, "_MEASURE_STEPS", 2)
    env = suite.load(domain, task, task_kwargs={"random": 0})
    if (domain, task) not in adapted.TASKS:
        adapter = adapt(env, success=lambda physics: True)
        names = adapter.state_names
        params = len(adapter._parameters)
    else:
        names = hook(env.task, "state_names")
        params = 0
    model = env.physics.model
    state_vector, set_state = hook(env.task, "state_vector"), hook(env.task, "set_state")
    state = state_vector(env.physics)
    assert len(state) == len(names) == model.nq + model.nv + model.na + params
    # A state moved a little (quaternions stay unit) writes and reads back as it was.
    env.step(np.zeros(env.action_spec().shape))
    moved = state_vector(env.physics)
    with env.physics.reset_context():
        set_state(env.physics, state)
    np.testing.assert_allclose(state_vector(env.physics), state, atol=1e-12)
    with env.physics.reset_context():
        set_state(env.physics, moved)
    np.testing.assert_allclose(state_vector(env.physics), moved, atol=1e-12)


def test_two_poles_get_the_generic_adapter_through_load():
    for task, poles in (("two_poles", 2), ("three_poles", 3)):
        env = tasks.load("cartpole", task, task_kwargs={"random": 0})
        names = hook(env.task, "state_names")
        assert f"hinge_{poles}" in names and len(names) == 2 * (1 + poles)
        goal = hook(env.task, "goal_state")(env.physics, np.random.default_rng(0))
        with env.physics.reset_context():
            hook(env.task, "set_state")(env.physics, goal)
        assert hook(env.task, "success")(env.physics)
        hanging = goal.copy()
        hanging[names.index(f"hinge_{poles}")] = np.pi  # the last pole down
        with env.physics.reset_context():
            hook(env.task, "set_state")(env.physics, hanging)
        assert not hook(env.task, "success")(env.physics)


def test_yardsticks_run_where_no_goal_region_is_known(capsys, monkeypatch, cli_error):
    from diva import cli

    monkeypatch.syspath_prepend(str(__import__("pathlib").Path(__file__).parent))
    for method in ("random", "neutral", "reward"):
        small = ["--samples", "4", "--horizon", "5"] if method == "reward" else []
        assert cli.main(["suite", "--env", "tiny_user_task:make_goalless_env", "--method",
                         method, "--episodes", "1", *small, "--json"]) == 0
        result = json.loads(capsys.readouterr().out)
        assert result["summary"]["reached"] == 0 and result["episodes"][0]["steps"] == 400
    code, err = cli_error(["suite", "--env", "tiny_user_task:make_goalless_env"])
    assert code == 2 and "no goal region found" in err


@pytest.mark.parametrize("ctrl", ['ctrlrange="-1e10 1e10" ctrllimited="true"', ""])
def test_bounds_are_measured_under_the_methods_own_controls(ctrl):
    # A control range of +-1e10 (lqr's) or none at all: the measuring drew uniform controls
    # from it, and the physics diverged (mjWARN_BADQACC) before any bound was known.
    from dm_control.rl import control
    from tiny_user_task import XML, HoldUp, Physics

    xml = XML.replace('gear="1.5" ctrlrange="-1 1" ctrllimited="true"', f'gear="1.5" {ctrl}')
    env = control.Environment(Physics.from_xml_string(xml), HoldUp(random=0), time_limit=1.0)
    adapter = tasks.adapt(env)
    low, high = adapter.state_bounds()
    assert np.all(np.isfinite(low)) and np.all(np.isfinite(high)) and np.all(low < high)
