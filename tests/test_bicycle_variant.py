"""The MuJoCo default variant, feature selection, recovery starts, the mirrored Qutility."""

import dataclasses
import json
import math

import numpy as np
import pytest

import diva
from diva import tasks
from diva.actions import reflected_actions
from diva.features import FeatureUtility, feature_indices, select_symmetry
from diva.qutility import Qutility, Transitions
from diva.study.bicycle import default_variant, learn, randlov_episode, run_once
from diva.tasks.bicycle import CONTROL_SYMMETRY, STATE_NAMES, SYMMETRY, control_table


def test_features_select_named_columns_and_their_symmetry():
    indices = feature_indices(STATE_NAMES, ("tilt", "tilt_rate"))
    np.testing.assert_array_equal(indices, [1, 3])
    np.testing.assert_array_equal(feature_indices(STATE_NAMES, None), [0, 1, 2, 3])
    assert select_symmetry((1.0, -1.0, 1.0, -1.0), indices) == (-1.0, -1.0)
    assert select_symmetry(None, indices) is None
    with pytest.raises(ValueError, match=r"unknown feature.*handlebar"):
        feature_indices(STATE_NAMES, ("lean",))
    with pytest.raises(ValueError, match="repeat"):
        feature_indices(STATE_NAMES, ("tilt", "tilt"))


def test_feature_utility_scores_full_states_by_the_selected_columns():
    rng = np.random.default_rng(0)
    sequences = [np.cumsum(rng.normal(size=(8, 4)), axis=0) for _ in range(3)]
    ranker = diva.RankSVM(gamma=2.0, C=1.0, constraints="all",
                          symmetry=(-1.0, -1.0)).fit([s[:, [1, 3]] for s in sequences])
    utility = FeatureUtility(ranker, [1, 3])
    states = rng.normal(size=(10, 4))
    np.testing.assert_array_equal(utility.decision_function(states),
                                  ranker.decision_function(states[:, [1, 3]]))
    # Changing the unseen components does not change U; the mirror holds on the rest.
    moved = states.copy()
    moved[:, [0, 2]] += 5.0
    np.testing.assert_array_equal(utility.decision_function(moved),
                                  utility.decision_function(states))
    np.testing.assert_allclose(utility.decision_function(-states),
                               utility.decision_function(states), atol=1e-9)


def test_mujoco_default_sees_tilt_only_and_mirrors_it():
    config = default_variant("mujoco", mss=3, length=11, n_pairs=50, steps=10)
    learned = learn(config, seed=0)
    assert learned.ranker.n_features_in_ == 2 and learned.ranker.symmetry == (-1.0, -1.0)
    assert all(s.shape[1] == 4 for s in learned.sequences)  # the MSS keep the full state


def test_learned_default_keeps_the_mujoco_bicycle_up_for_2000_steps():
    result = run_once(default_variant("mujoco", steps=2000), seed=7)
    assert result["success"] and result["steps"] == 2000


def test_start_from_a_given_tilt_is_honoured():
    state = [0.01, math.radians(6), -0.05, 0.1]
    env = tasks.load("bicycle", "balance", {"initial_state": state})
    env.reset()
    np.testing.assert_allclose(diva.state_vector(env), state, atol=1e-9)
    with pytest.raises(ValueError, match="initial tilt"):
        tasks.load("bicycle", "balance", {"initial_state": [0, 0.3, 0, 0]})
    config = default_variant("randlov", initial_tilt=math.radians(4.0), steps=3)
    states, _ = randlov_episode(config, lambda s: -np.abs(s[:, 1]), seed=0)
    assert states[0, 1] == pytest.approx(math.radians(4.0))


@pytest.mark.parametrize("ranker", ["exact", "quadratic"])
def test_mirrored_qutility_is_exactly_symmetric_under_the_action_map(ranker):
    table = control_table("5", drive=0.0)
    mapping = reflected_actions(np.array(list(table.values())), CONTROL_SYMMETRY)
    np.testing.assert_array_equal(mapping, [0, 2, 1, 4, 3])  # steer and lean swap sides
    rng = np.random.default_rng(1)
    states = rng.normal(size=(400, 4)) * 0.05
    actions = rng.integers(5, size=400)
    outcomes = states + 0.01 * rng.normal(size=(400, 4))
    transitions = Transitions(states, actions, outcomes)
    q = Qutility(n_actions=5, n_pairs=300, kappa=0.3, gamma=2.0, C=1.0, ranker=ranker,
                 symmetry=SYMMETRY, action_map=mapping.tolist())
    q.fit(transitions, lambda s: -np.abs(s[:, 1]))
    probe = rng.normal(size=(50, 4)) * 0.05
    values, mirrored = q.q_values(probe), q.q_values(-probe)
    np.testing.assert_array_equal(mirrored[:, mapping], values)
    assert not np.allclose(values[:, 1], values[:, 2])  # not trivially symmetric
    with pytest.raises(ValueError, match="together"):
        Qutility(n_actions=5, symmetry=SYMMETRY).fit(transitions, lambda s: s[:, 0])


@pytest.mark.parametrize("tilt", [2.0, 6.0])
def test_discrete_steering_controller_recovers_from_a_lean_on_both_models(tilt):
    from diva.baselines import discrete_steering
    from diva.tasks.randlov import RandlovBicycle

    state = [0.0, math.radians(tilt), 0.0, 0.0]
    env = tasks.load("bicycle", "balance", {"random": 0, "initial_state": state,
                                            "time_limit": 5.005})
    (episode,) = diva.evaluate(env, lambda _: discrete_steering(diva.state_vector(env)),
                               episodes=1, seed=0)
    assert episode["success"] and episode["steps"] >= 500
    assert abs(env.physics.tilt()) < math.radians(1.0)
    bike = RandlovBicycle(seed=0)
    bike.state[:] = state
    for _ in range(3000):  # on Randløv's equations it settles into a steady leaning turn
        bike.act(discrete_steering(bike.state))
        assert not bike.fallen()


def test_keyframes_are_the_tasks_start_states():
    starts = (("bicycle", "balance", "upright"), ("hill_car", "reach_top", "goal"))
    for domain, task, key in starts:
        env = tasks.load(domain, task)
        env.reset()
        if domain == "hill_car":
            env.task.set_state(env.physics, env.task.target_state)
        model, data = env.physics.model.ptr, env.physics.data.ptr
        keyframe = model.key(key)
        np.testing.assert_allclose(keyframe.qpos, data.qpos, atol=1e-6)
        np.testing.assert_allclose(keyframe.qvel, data.qvel, atol=1e-6)


def test_cli_bicycle_flags_follow_the_config():
    from diva import cli
    from diva.study import bicycle

    parser = cli.build_parser()
    for model in bicycle.MODELS:  # every model of the study is a --model choice
        assert parser.parse_args(["bicycle", "--model", model]).model == model
    text = parser.parse_args(["bicycle", "--features", "tilt,tilt_rate",
                                          "--q-mirror", "--initial-tilt", "0.07"])
    assert text.features == ("tilt", "tilt_rate") and text.q_mirror and text.initial_tilt == 0.07


def test_too_many_exact_constraints_are_refused_before_any_work(cli_error):
    code, err = cli_error(["bicycle", "--method", "diva-mf", "--q-mirror"])
    assert code == 2 and "exact RankSVM" in err and "Traceback" not in err
    code, err = cli_error(["bicycle", "--rank-pairs", "3500"])  # mirrored: 7,000
    assert code == 2 and "--rank-pairs: 7,000 ranking constraints" in err


def test_the_action_weight_reaches_the_qutility():
    from diva.study.bicycle import fit_qutility

    config = default_variant("randlov", method="diva-mf", transitions=400, pairs=300,
                             steps=3)
    learned = learn(config, 0)
    shared = dataclasses.replace(config, q_action_scale=0.1)
    fitted = [fit_qutility(c, learned.utility, np.random.default_rng(1))
              for c in (config, shared)]
    assert [q.action_scale for q in fitted] == [1.0, 0.1]
    states = np.random.default_rng(2).uniform(-0.02, 0.02, (5, 4))
    assert not np.allclose(fitted[0].q_values(states), fitted[1].q_values(states))


def test_the_model_free_recipe_is_the_model_free_variant_with_flags_on_top(capsys):
    from diva import cli
    from diva.study.bicycle import model_free_variant

    code = cli.main(["bicycle", "--model", "randlov", "--recipe", "model-free", "--steps",
                     "40", "--transitions", "1000", "--pairs", "800", "--runs", "1",
                     "--jobs", "1", "--json"])
    result = json.loads(capsys.readouterr().out)
    assert code == 0
    wanted = dataclasses.asdict(model_free_variant("randlov", steps=40, transitions=1000,
                                                   pairs=800))
    got = {k: tuple(v) if isinstance(v, list) else v for k, v in result["config"].items()}
    assert all(got[k] == v for k, v in wanted.items())
    assert got["method"] == "diva-mf" and got["q_ranker"] == "quadratic"
    (episode,) = result["episodes"]
    assert episode["pair_sampling"]["given_pairs"] == 800  # same-state pairs, as given


def test_the_timestep_reaches_the_whole_mujoco_run_and_is_checked(cli_error):
    from diva.study.bicycle import make_env
    from diva.tasks.bicycle import MODEL_TIMESTEP

    coarse = default_variant("mujoco", timestep=0.005)
    env = make_env(coarse, 0)
    assert env.physics.model.opt.timestep == 0.005 and env._n_sub_steps == 2
    assert make_env(default_variant("mujoco"), 0).physics.model.opt.timestep == MODEL_TIMESTEP
    learned = learn(dataclasses.replace(coarse, mss=2, length=5, until="length"), 0)
    assert learned.task.env.physics.model.opt.timestep == 0.005  # the MSS run at 5 ms
    for args, message in ((["--timestep", "0.003"], "must divide"),
                          (["--timestep", "0"], "timestep"),
                          (["--model", "randlov", "--timestep", "0.005"], "MuJoCo")):
        code, err = cli_error(["bicycle", *args])
        assert code == 2 and message in err and "Traceback" not in err
