import mujoco
import numpy as np
import pytest

import diva
from diva import tasks
from diva.qutility import (
    QPolicy,
    Qutility,
    Transitions,
    branch_transitions,
    close_pairs,
    model_based_agreement,
    order_by_gain,
    same_state_pairs,
    sample_transitions,
    trajectory_transitions,
)


def shift_transitions(rng, n=300):
    """1-D states; action 1 moves the state +0.1, action 0 moves it -0.1."""
    states = rng.uniform(0, 1, size=(n, 1))
    actions = rng.integers(2, size=n)
    return Transitions(states, actions, states + np.where(actions == 1, 0.1, -0.1)[:, None])


def test_close_pairs_honour_kappa_and_are_distinct():
    rng = np.random.default_rng(0)
    states = rng.uniform(size=(400, 2))
    i, j, stats = close_pairs(states, 300, 0.1, rng=rng)
    distances = np.linalg.norm(states[i] - states[j], axis=1)
    assert len(i) == 300 and np.all(distances < 0.1 * stats["diameter"])
    assert len(set(zip(i.tolist(), j.tolist(), strict=True))) == 300 and np.all(i < j)
    assert stats["close_pairs"] + stats["rejected_pairs"] == 400 * 399 // 2
    assert 0.0 < stats["acceptance_rate"] < 0.1


def test_close_pairs_are_uniform_over_the_close_set():
    # Evenly spaced points on a line: every close pair is equally likely, so the midpoints
    # of the drawn pairs are spread evenly (mean at the centre, a quarter in each quarter).
    states = np.linspace(0, 1, 400)[:, None]
    i, j, _ = close_pairs(states, 3000, 0.05, rng=np.random.default_rng(1))
    middle = (states[i, 0] + states[j, 0]) / 2
    assert abs(middle.mean() - 0.5) < 0.02
    assert abs(np.mean(middle < 0.25) - 0.25) < 0.03


def test_close_pairs_bad_input():
    states = np.zeros((10, 2))
    with pytest.raises(ValueError, match="kappa"):
        close_pairs(states, 5, 0.0)
    with pytest.raises(ValueError, match="kappa"):
        close_pairs(states, 5, 1.5)
    with pytest.raises(ValueError, match="n_pairs"):
        close_pairs(states, 0, 0.1)
    with pytest.raises(ValueError, match="only"):
        close_pairs(np.random.default_rng(0).uniform(size=(10, 2)), 40, 0.01)


def test_the_action_with_the_larger_gain_ranks_higher():
    rng = np.random.default_rng(2)
    transitions = shift_transitions(rng)
    utility = lambda s: s[:, 0]  # noqa: E731  (higher is better)
    i, j, _ = close_pairs(transitions.states, 200, 0.2, rng=rng)
    better, worse = order_by_gain(transitions, utility, i, j)
    mixed = transitions.actions[better] != transitions.actions[worse]
    assert mixed.any() and np.all(transitions.actions[better][mixed] == 1)
    q = Qutility(n_actions=2, n_pairs=200, kappa=0.2, gamma=1.0, C=10.0).fit(transitions,
                                                                             utility)
    assert np.all(q.best_actions(np.linspace(0, 1, 11)[:, None]) == 1)


def test_qutility_is_deterministic_and_checks_input():
    transitions = shift_transitions(np.random.default_rng(3))
    utility = lambda s: s[:, 0]  # noqa: E731
    a = Qutility(2, 100, 0.2, random_state=5).fit(transitions, utility)
    b = Qutility(2, 100, 0.2, random_state=5).fit(transitions, utility)
    probe = np.linspace(0, 1, 7)[:, None]
    np.testing.assert_array_equal(a.q_values(probe), b.q_values(probe))
    with pytest.raises(ValueError, match="actions"):
        Qutility(n_actions=1, n_pairs=10, kappa=0.5).fit(transitions, utility)


@pytest.fixture(scope="module")
def hill_car_qutility(utility_01):
    env = tasks.load("hill_car", "reach_top", {"friction": 0.01})
    transitions = sample_transitions(env, 1000, seed=0)
    q = Qutility(n_actions=3, n_pairs=500, kappa=0.1, gamma=5.0).fit(transitions, utility_01)
    return env, q


def test_qpolicy_reaches_the_goal_without_the_simulator(hill_car_qutility, monkeypatch):
    env, q = hill_car_qutility
    policy = QPolicy(env, q)
    env.task.random.seed(0)
    time_step = env.reset()
    steps = 0
    real_step = mujoco.mj_step

    def forbidden(*args, **kwargs):
        raise AssertionError("the model-free policy called the simulator")

    _, controls = diva.action_table(env)
    while not time_step.last():
        monkeypatch.setattr(mujoco, "mj_step", forbidden)
        monkeypatch.setattr(diva.MuJoCoSimulator, "step", forbidden)
        action = policy(time_step)
        monkeypatch.setattr(mujoco, "mj_step", real_step)
        monkeypatch.undo()
        time_step = env.step(controls[action])
        steps += 1
    assert env.task.success(env.physics) and steps < 400


def test_proposition_2_agreement_on_the_hill_car(hill_car_qutility, utility_01):
    env, q = hill_car_qutility
    grid = np.stack(np.meshgrid(np.linspace(-1.2, 0.45, 8), np.linspace(-1.5, 1.5, 8)),
                    axis=-1).reshape(-1, 2)
    assert model_based_agreement(env, q, utility_01, grid) > 0.8


def test_transitions_are_seeded_and_late_variant_has_two_actions():
    env = tasks.load("hill_car", "reach_top", {"friction": 0.01})
    a = sample_transitions(env, 20, late=True, seed=1)
    b = sample_transitions(env, 20, late=True, seed=1)
    np.testing.assert_array_equal(a.final_states, b.final_states)
    assert a.second_actions.shape == (20,) and a.outcomes is a.final_states


@pytest.mark.parametrize(("args", "message"), [
    (["hill-car", "--method", "diva-mf", "--pairs", "0"], "--pairs"),
    (["hill-car", "--method", "diva-mf", "--kappa", "0"], "--kappa"),
    (["hill-car", "--method", "diva-mf", "--kappa", "2"], "--kappa"),
    (["bicycle", "--method", "diva-mf", "--kappa", "nan"], "--kappa"),
    (["bicycle", "--method", "diva-mf", "--q-pairs", "same-state", "--transitions", "4",
      "--pairs", "1"], "--q-pairs same-state"),
    (["bicycle", "--method", "diva-mf", "--q-pairs", "same-state", "--transitions", "50",
      "--pairs", "101"], "--q-pairs same-state"),
    (["bicycle", "--method", "diva-mf", "--q-pairs", "near"], "--q-pairs"),
    (["bicycle", "--model", "randlov", "--recipe", "model-free", "--q-rider"], "--q-rider"),
    (["bicycle", "--method", "diva-mf", "--q-box", "0"], "--q-box"),
    (["bicycle", "--method", "diva-mf", "--q-box", "5"], "--q-box 5"),
    (["bicycle", "--method", "diva-mf", "--q-ranker", "cubic"], "--q-ranker"),
    (["hill-car", "--method", "sarsa"], "--method"),
])
def test_bad_model_free_cli_values(args, message, cli_error):
    code, err = cli_error(args)
    assert code == 2 and message in err and "Traceback" not in err


@pytest.mark.parametrize("late, hold", [(False, 3), (True, 1)])
def test_exact_labels_are_the_noise_free_leaves_of_the_same_runs(late, hold):
    from diva.tasks.randlov import RandlovBicycle

    def transitions(exact: bool):
        bike = RandlovBicycle(seed=3)

        def reset(rng):
            bike.state[:] = rng.uniform(-0.03, 0.03, 4)

        return trajectory_transitions(bike, reset, 40, late=late, hold=hold, step=bike.act,
                                      terminated=bike.fallen, seed=5,
                                      exact=bike if exact else None)

    observed, exact = transitions(False), transitions(True)
    # The same runs: states and actions, every random draw, unchanged.
    np.testing.assert_array_equal(observed.states, exact.states)
    np.testing.assert_array_equal(observed.actions, exact.actions)
    nominal = RandlovBicycle(seed=0)
    for t in range(len(exact)):  # each outcome: the nominal model from the recorded state
        nominal.state[:] = exact.states[t]
        nominal.step(exact.actions[t], hold)
        if late:
            np.testing.assert_array_equal(exact.next_states[t], nominal.state)
            nominal.step(exact.second_actions[t], hold)
        np.testing.assert_array_equal(exact.outcomes[t], nominal.state)
    assert not np.allclose(observed.outcomes, exact.outcomes)  # the rider's noise is gone


def test_exact_labels_on_the_mujoco_bicycle_without_noise_are_the_observed_ones():
    from diva.mss import set_start
    from diva.simulator import MuJoCoSimulator

    env = tasks.load("bicycle", "balance", {"noise": 0.0, "random": 0})
    env.reset()
    world = MuJoCoSimulator.from_env(env, through_task=True)
    start = lambda rng: rng.uniform(-0.02, 0.02, 4)  # noqa: E731
    found = [trajectory_transitions(world, lambda rng: set_start(env, start, rng), 12,
                                    hold=2, terminated=lambda: env.task.fallen(env.physics),
                                    seed=1, exact=exact)
             for exact in (None, MuJoCoSimulator.from_env(env))]
    np.testing.assert_array_equal(found[0].states, found[1].states)
    np.testing.assert_allclose(found[1].next_states, found[0].next_states, atol=1e-9)


def test_qutility_ranks_given_pairs_as_it_ranks_its_own():
    env = tasks.load("hill_car", "reach_top", {"friction": 0.01})
    ranker = diva.RankSVM(gamma=1.0, C=10.0).fit(diva.murphy_sequences(env, n=1, length=300))
    transitions = sample_transitions(env, 300, seed=2)
    own = Qutility(n_actions=3, n_pairs=200, kappa=0.2, random_state=5).fit(transitions,
                                                                            ranker)
    i, j, _ = close_pairs(transitions.states, 200, 0.2, scale=ranker.scaled_states,
                          rng=np.random.default_rng(5))
    given = Qutility(n_actions=3, n_pairs=1, kappa=0.5, random_state=5).fit(
        transitions, ranker, pairs=(i, j))
    probe = transitions.states[:50]
    np.testing.assert_array_equal(given.q_values(probe), own.q_values(probe))
    assert given.pair_stats_["given_pairs"] == 200
    for bad in ((i, j[:-1]), (i, i), (i, j + 300), ([], []), (i + 0.5, j)):
        with pytest.raises(diva.InvalidInputError):
            Qutility(n_actions=3).fit(transitions, ranker, pairs=bad)


@pytest.mark.parametrize("along_falls", [False, True])
def test_branch_transitions_try_every_action_from_each_state(along_falls):
    from diva.tasks.randlov import RandlovBicycle

    def branches(exact: bool):
        bike = RandlovBicycle(seed=3)

        def reset(rng):
            bike.state[:] = rng.uniform(-0.03, 0.03, 4)

        return branch_transitions(bike, reset, 30, hold=3, step=bike.act,
                                  terminated=bike.fallen, seed=5, exact=bike if exact else None,
                                  along_falls=along_falls)

    observed, exact = branches(False), branches(True)
    n = RandlovBicycle().n_actions
    assert len(exact) == 30 * n
    np.testing.assert_array_equal(exact.actions, np.tile(np.arange(n), 30))
    for found in (observed, exact):  # one state per block of n rows
        np.testing.assert_array_equal(found.states, np.repeat(found.states[::n], n, axis=0))
    nominal = RandlovBicycle(seed=0)
    for t in range(len(exact)):  # exact outcomes: the nominal model, held 3 steps
        nominal.state[:] = exact.states[t]
        for _ in range(3):
            nominal.step(exact.actions[t])
            if nominal.fallen():
                break
        np.testing.assert_array_equal(exact.outcomes[t], nominal.state)
    assert not np.allclose(observed.outcomes, exact.outcomes)  # the rider's noise
    starts = observed.states[::n]
    if along_falls:  # each next state is one action's observed outcome from the last
        follows = [np.any(np.all(observed.outcomes[k * n:(k + 1) * n] == starts[k + 1],
                                 axis=1)) for k in range(len(starts) - 1)]
        assert np.mean(follows) > 0.8  # (a run that fell restarts from the box)
    else:
        assert np.all(np.abs(starts) <= 0.03)
    again = branches(True)
    np.testing.assert_array_equal(again.outcomes, exact.outcomes)  # seeded


def test_same_state_pairs_pair_the_outcomes_of_one_state():
    rng = np.random.default_rng(0)
    i, j = same_state_pairs(40, 5, 300, rng)
    assert len(i) == 300 and np.all(i // 5 == j // 5) and np.all(i < j)
    assert len(set(zip(i.tolist(), j.tolist(), strict=True))) == 300  # no pair twice
    i, j = same_state_pairs(3, 5, 1000, rng)  # fewer exist: all of them
    assert len(i) == 30 and np.array_equal(np.bincount(i // 5), [10, 10, 10])


def test_same_state_qutility_on_randlov_ranks_the_given_pairs():
    from diva.study.bicycle import default_variant, fit_qutility, learn

    config = default_variant("randlov", method="diva-mf", q_pairs="same-state",
                             transitions=500, pairs=400, q_hold=3, q_mirror=True,
                             q_ranker="fast", steps=3)
    learned = learn(config, 0)
    fitted = [fit_qutility(config, learned.utility, np.random.default_rng(1))
              for _ in range(2)]
    assert fitted[0].pair_stats_["given_pairs"] == 400
    assert fitted[0].pair_stats_["transitions"] == 500
    states = np.random.default_rng(2).uniform(-0.02, 0.02, (5, 4))
    np.testing.assert_array_equal(fitted[0].q_values(states), fitted[1].q_values(states))


def test_the_randlov_recipe_draws_its_states_in_a_quarter_of_the_mss_box():
    from diva.study.bicycle import bicycle_task, model_free_variant

    config = model_free_variant("randlov", transitions=500, pairs=400, steps=3)
    assert config.q_box == 0.25
    transitions = bicycle_task(config, 0).transitions(config.model_free)
    states = transitions.states[::5]
    assert transitions.states.shape == (500, 4)
    assert np.all(states == transitions.states[4::5])  # 5 actions each
    quarter = 0.25 * np.array([config.start_angle] * 2 + [config.start_rate] * 2)
    assert np.all(np.abs(states) <= quarter)
    assert np.all(np.abs(states).max(axis=0) > 0.9 * quarter)  # the whole quarter box


def test_branch_transitions_on_the_mujoco_bicycle_restore_each_branch():
    from diva.mss import set_start
    from diva.simulator import MuJoCoSimulator, preserved

    env = tasks.load("bicycle", "balance", {"noise": 0.0, "random": 0})
    env.reset()
    world = MuJoCoSimulator.from_env(env, through_task=True)
    start = lambda rng: rng.uniform(-0.02, 0.02, 4)  # noqa: E731
    before = env.physics.get_state().copy()
    with preserved(world) as sim:
        found = [branch_transitions(sim, lambda rng: set_start(env, start, rng), 4, hold=2,
                                    terminated=lambda: env.task.fallen(env.physics), seed=1,
                                    exact=exact)
                 for exact in (None, MuJoCoSimulator.from_env(env))]
    np.testing.assert_array_equal(env.physics.get_state(), before)
    np.testing.assert_array_equal(found[0].states, found[1].states)
    # Without the rider's noise the task's step is the nominal one.
    np.testing.assert_allclose(found[1].next_states, found[0].next_states, atol=1e-9)
    outcomes = found[0].next_states.reshape(4, 5, 4)
    assert all(len(np.unique(o.round(12), axis=0)) == 5 for o in outcomes)  # 5 actions


def test_the_quadratic_qutility_reads_a_linear_choice_from_same_state_pairs():
    # Every action from each 2-D state, shifted by +-0.1 along the first axis; the
    # utility -(s - c)^2 makes the better action's choice linear in s: move toward c.
    rng = np.random.default_rng(6)
    starts = rng.uniform(-1, 1, (200, 2))
    shift = np.array([[-0.1, 0.0], [0.1, 0.0]])
    transitions = Transitions(np.repeat(starts, 2, axis=0), np.tile([0, 1], 200),
                              (starts[:, None, :] + shift).reshape(-1, 2))
    centre = np.array([0.3, 0.0])
    utility = lambda s: -np.sum((s - centre) ** 2, axis=1)  # noqa: E731
    q = Qutility(n_actions=2, ranker="quadratic", C=10.0).fit(
        transitions, utility, pairs=same_state_pairs(200, 2, 200, rng))
    probe = rng.uniform(-1, 1, (500, 2))
    clear = np.abs(probe[:, 0] - centre[0]) > 0.05
    wanted = (probe[:, 0] < centre[0]).astype(int)  # left of the centre: move right
    assert np.array_equal(q.best_actions(probe)[clear], wanted[clear])
    ranker = q.ranker_
    assert ranker.coef_.shape == (1 + 4 + 10,)  # 1, z (2 + 2 one-hot), the 10 products
    with pytest.raises(NotImplementedError):
        ranker.save("unused.npz")
    with pytest.raises(NotImplementedError):
        type(ranker).load("unused.npz")


def test_the_rider_state_is_the_balance_state_with_the_riders_displacement_and_rate():
    from diva.tasks.bicycle import rider_state_vector

    env = tasks.load("bicycle", "balance", {"random": 0})
    env.reset()
    env.task.set_state(env.physics, [0.01, -0.02, 0.1, 0.05])
    env.physics.set_rider(0.015, -0.1)
    got = rider_state_vector(env)
    np.testing.assert_allclose(got, [0.01, -0.02, 0.1, 0.05, 0.015, -0.1], atol=1e-12)
    np.testing.assert_array_equal(got[:4], env.task.state_vector(env.physics))


def test_the_mujoco_qutility_with_the_rider_sees_it_and_is_mirror_symmetric():
    from diva.study.bicycle import bicycle_task, fit_qutility, learn, model_free_variant
    from diva.tasks.bicycle import RIDER_START, rider_state_vector

    config = model_free_variant("mujoco", transitions=250, pairs=300, mss=3, steps=20)
    assert config.q_rider
    learned = learn(config, 0)
    task = bicycle_task(config, 0, np.random.default_rng(1), learned.task.env, learned.task.world)
    before = learned.task.env.physics.get_state().copy()
    transitions = task.transitions(config.model_free)
    np.testing.assert_array_equal(learned.task.env.physics.get_state(), before)
    assert transitions.states.shape == (250, 6) == transitions.next_states.shape
    starts = transitions.states[::5, 4:]  # the rider's start, drawn in its box
    assert np.all(np.abs(starts) <= RIDER_START) and len(np.unique(starts[:, 1])) == 50
    # ... and the balance state in half the MSS box (q_box 0.5).
    half = 0.5 * np.array([config.start_angle] * 2 + [config.start_rate] * 2)
    assert config.q_box == 0.5 and np.all(np.abs(transitions.states[::5, :4]) <= half)
    assert np.abs(transitions.states[::5, :4]).max(axis=0).min() > 0.8 * half.min()
    assert np.all(transitions.states[::5] == transitions.states[4::5])  # one state, 5 actions
    qutility = fit_qutility(config, learned.utility, np.random.default_rng(1), learned.task.env,
                            learned.task.world)
    states = np.random.default_rng(2).uniform(-0.02, 0.02, (7, 6))
    q = qutility.q_values(states)
    mirrored = qutility.q_values(states * -1.0)[:, qutility.mirror_actions_]
    np.testing.assert_array_equal(q, mirrored)
    policy = task.policy(learned.utility, qutility, config.planning)
    assert policy.observe is rider_state_vector
    # The rider's components weigh in the choice (a Qutility of the balance state alone
    # could not tell these states apart).
    moved = states.copy()
    moved[:, 4:] = -states[:, 4:]
    assert not np.array_equal(qutility.q_values(moved), q)


def test_agreement_on_a_simulator_of_its_own_sets_each_state_before_the_look_ahead():
    from diva.lookahead import LookAhead
    from diva.tasks.randlov import RandlovBicycle

    sim = RandlovBicycle("5", noise=0.0)
    states = np.random.default_rng(3).uniform(-0.05, 0.05, (12, 4))

    def utility(batch):  # upright and still is best
        return -np.abs(np.asarray(batch)).sum(axis=1)

    def set_state(state):
        sim.state[:] = state

    lookahead = LookAhead(sim, utility, depth=1, hold=3)
    expected = []
    for state in states:
        set_state(state)
        expected.append(lookahead.best_action())

    class Fixed:  # a Qutility whose choices are given
        def __init__(self, actions):
            self.actions = np.asarray(actions)

        def best_actions(self, batch):
            return self.actions[: len(batch)]

    assert len(set(expected)) > 1  # the states differ in their best action
    kwargs = dict(hold=3, simulator=sim, set_state=set_state)
    assert model_based_agreement(None, Fixed(expected), utility, states, **kwargs) == 1.0
    wrong = (np.asarray(expected) + 1) % 5
    assert model_based_agreement(None, Fixed(wrong), utility, states, **kwargs) == 0.0
