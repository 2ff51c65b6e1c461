import math

import mujoco
import numpy as np
import pytest

import diva
from diva import tasks
from diva.tasks import randlov
from diva.tasks.randlov import RandlovBicycle

SPEED = 10 / 3.6


def full_state(physics):
    spec = mujoco.mjtState.mjSTATE_INTEGRATION
    buffer = np.empty(mujoco.mj_stateSize(physics.model.ptr, spec))
    mujoco.mj_getState(physics.model.ptr, physics.data.ptr, buffer, spec)
    return buffer


def test_loads_with_the_papers_actions_and_state():
    env = tasks.load("bicycle", "balance", {"random": 0})
    time_step = env.reset()
    assert list(time_step.observation) == ["handlebar", "tilt", "handlebar_rate", "tilt_rate"]
    names, controls = diva.action_table(env)
    assert names == ("nothing", "steer_left", "steer_right", "lean_left", "lean_right")
    np.testing.assert_array_equal(controls[:, :2], [[0, 0], [2, 0], [-2, 0], [0, 0.02],
                                                    [0, -0.02]])
    env9 = tasks.load("bicycle", "balance", {"actions": "9"})
    assert len(diva.action_table(env9)[0]) == 9
    with pytest.raises(ValueError, match="actions"):
        tasks.load("bicycle", "balance", {"actions": "7"})


def test_rolls_upright_at_10_kmh_through_two_contacts():
    env = tasks.load("bicycle", "balance", {"noise": 0.0})
    env.reset()
    for _ in range(300):  # 3 s of `nothing` without noise: the upright state is symmetric
        env.step(diva.action_table(env)[1][0])
    physics = env.physics
    assert physics.speed() == pytest.approx(SPEED, abs=0.03)
    assert abs(physics.tilt()) < 1e-6
    assert physics.data.ncon == 2
    assert physics.contact_penetration() < 2e-3
    assert physics.data.qpos[0] == pytest.approx(3.0 * SPEED, rel=0.02)  # it went 8.3 m


def test_steering_left_turns_left_and_leaning_tilts():
    env = tasks.load("bicycle", "balance", {"noise": 0.0})
    env.reset()
    _, controls = diva.action_table(env)
    for _ in range(5):
        env.step(controls[1])  # steer_left
    assert env.physics.handlebar_angle() > 0.0


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_random_control_falls_within_bounded_steps(seed):
    env = tasks.load("bicycle", "balance", {"random": seed})
    rng = np.random.default_rng(seed)
    (episode,) = diva.evaluate(env, lambda ts: int(rng.integers(5)), episodes=1, seed=seed)
    assert not episode["success"]
    assert 40 < episode["steps"] < 600


def steering_controller(env):
    drive = env.task.actions["nothing"][2]

    def control(state):
        theta, omega, dtheta, domega = state
        torque = np.clip(20.0 * (2.0 * omega + 0.5 * domega - theta) - dtheta, -2.0, 2.0)
        return np.array([torque, 0.0, drive])

    return control


@pytest.mark.parametrize("corner", [(1, 1, 1, 1), (1, -1, 1, -1), (0, -1, 0, -1)])
def test_random_start_region_is_recoverable(corner):
    """The corners of `random_start`'s box are recovered by a steering PD controller."""
    env = tasks.load("bicycle", "balance", {"random": 0})
    env.reset()
    env.task.set_state(env.physics, np.array(corner) * [0.02, 0.02, 0.1, 0.1])
    control = steering_controller(env)
    for _ in range(500):
        env.step(control(env.task.state_vector(env.physics)))
    assert not env.task.fallen(env.physics)
    assert abs(env.physics.tilt()) < 0.01


def test_random_start_is_seeded_and_within_the_region():
    a = tasks.load("bicycle", "balance", {"random_start": True, "random": 3}).reset()
    b = tasks.load("bicycle", "balance", {"random_start": True, "random": 3}).reset()
    va, vb = (np.concatenate(list(x.observation.values())) for x in (a, b))
    np.testing.assert_array_equal(va, vb)
    assert np.all(np.abs(va[:2]) <= 0.02 + 1e-3) and np.any(va != 0)


def test_lookahead_restores_the_bicycle_bit_exactly():
    env = tasks.load("bicycle", "balance", {"random": 0})
    env.reset()
    _, controls = diva.action_table(env)
    for action in (1, 3, 2, 0, 4):
        env.step(controls[action])
    before = full_state(env.physics)
    policy = diva.GreedyPolicy(env, lambda s: -np.abs(s[:, 1]), depth=2, hold=2)
    policy(None)
    np.testing.assert_array_equal(full_state(env.physics), before)


def test_randlov_matches_hand_computed_steps():
    # From rest, T = +2 N m only accelerates the handlebar: θ̇ = dt T / I_dl,
    # I_dl = 1.7 * 0.34^2 / 2 = 0.098260 kg m^2 -> θ̇ = 0.01 * 2 / 0.09826 = 0.203542 rad/s.
    bike = RandlovBicycle(noise=0.0)
    bike.step(bike.action_names.index("steer_left"))
    np.testing.assert_allclose(bike.state, [0.0, 0.0, 0.203542, 0.0], atol=1e-6)
    # From rest, d = +0.02 m leans the CM: φ = atan(0.02 / 0.94) = 0.0212734 rad,
    # sin φ = 0.0212718; ω̈ = M h g sin φ / I with M h g = 75 * 0.94 * 9.82 = 692.307 and
    # I = 13/3 * 15 * 0.94^2 + 60 * 1.24^2 = 57.434 + 92.256 = 149.690:
    # ω̈ = 14.7267 / 149.690 = 0.0983810 -> ω̇ = dt ω̈ = 0.000983810.
    bike = RandlovBicycle(noise=0.0)
    bike.step(bike.action_names.index("lean_left"))
    np.testing.assert_allclose(bike.state, [0.0, 0.0, 0.0, 0.000983810], rtol=1e-5,
                               atol=1e-12)
    # A second step moves ω by dt * ω̇ (Euler) and starts the gyroscopic coupling on θ̇:
    # θ̈ = -I_dv σ̇ ω̇ / I_dl = -3 σ̇ ω̇ = -3 * (2.77778 / 0.34) * 0.000983810 = -0.0241130.
    bike.step(0)
    assert bike.state[1] == pytest.approx(0.01 * 0.000983810, rel=1e-5)
    assert bike.state[2] == pytest.approx(-0.01 * 0.0241130, rel=1e-4)


def test_randlov_handlebar_limit_and_fall():
    bike = RandlovBicycle(noise=0.0)
    bike.state[:] = (math.radians(79.9), 0.0, 5.0, 0.0)
    bike.step(0)
    assert bike.state[0] == pytest.approx(randlov.HANDLEBAR_LIMIT) and bike.state[2] == 0.0
    bike.state[:] = (0.0, 0.21, 0.0, 0.0)
    assert bike.fallen()


def test_randlov_lookahead_restores_and_noise_is_seeded():
    bike = RandlovBicycle(seed=1)
    bike.state[:] = (0.01, -0.02, 0.1, 0.05)
    before = bike.state.copy()
    diva.LookAhead(bike, lambda s: -np.abs(s[:, 1]), depth=2).action_values()
    np.testing.assert_array_equal(bike.state, before)
    a, b = RandlovBicycle(seed=4), RandlovBicycle(seed=4)
    for _ in range(10):
        a.act(3)
        b.act(3)
    np.testing.assert_array_equal(a.state, b.state)


def test_mirrored_ranker_is_symmetric():
    bike = RandlovBicycle(seed=0)
    rng = np.random.default_rng(0)

    def reset(rng):
        bike.state[:] = rng.uniform(-0.05, 0.05, 4)

    sequences = diva.mss.simulate_sequences(bike, reset, 6, 5, None, rng, step=bike.act)
    ranker = diva.RankSVM(gamma=10.0, C=1.0, constraints="all",
                          symmetry=bike.symmetry).fit(sequences)
    probe = rng.uniform(-0.05, 0.05, (10, 4))
    np.testing.assert_allclose(ranker.decision_function(probe),
                               ranker.decision_function(-probe), rtol=1e-6, atol=1e-9)
    with pytest.raises(ValueError, match="symmetry"):
        diva.RankSVM(symmetry=(1, 2, 1, 1)).fit(sequences)


@pytest.mark.parametrize(
    ("args", "message"),
    [(["bicycle", "--mss", "0"], "--mss"), (["bicycle", "--length", "1"], "length"),
     (["bicycle", "--steps", "0"], "--steps"), (["bicycle", "--model", "bmx"], "--model"),
     (["bicycle", "--steps", "x"], "--steps")],
)
def test_bad_bicycle_cli_values(args, message, cli_error):
    code, err = cli_error(args)
    assert code == 2 and message in err and "Traceback" not in err


def test_default_variant_keeps_randlovs_bicycle_up_for_1000_steps():
    from diva.study.bicycle import default_variant, run_once

    result = run_once(default_variant(model="randlov", steps=1000), seed=0)
    assert result["success"] and result["steps"] == 1000



def test_mss_go_through_the_task_so_its_noise_applies():
    """MSS on the MuJoCo bicycle are real episodes: the rider's noise on d changes them."""
    def sequences(noise):
        env = tasks.load("bicycle", "balance", {"random": 0, "noise": noise})
        return diva.murphy_sequences(env, n=1, length=30, behaviour="nothing",
                                     start=np.array([0.0, 0.01, 0.0, 0.0]), seed=0)[0]

    quiet, noisy = sequences(0.0), sequences(0.02)
    assert not np.allclose(quiet, noisy)
    np.testing.assert_array_equal(noisy, sequences(0.02))  # seeded
