import numpy as np
import pytest

import diva
from diva import tasks


def test_neutral_mss_shape_and_start(neutral_mss_01):
    (sequence,) = neutral_mss_01
    assert sequence.shape == (1000, 2)
    np.testing.assert_array_equal(sequence[0], [0.5, 0.0])
    # With friction the car ends near the valley floor, nearly at rest.
    assert abs(sequence[-1, 0] + np.pi / 6) < 0.05 and abs(sequence[-1, 1]) < 0.05


def test_random_mss_are_seeded_and_restore_the_env():
    env = tasks.load("hill_car", "reach_top", {"friction": 0.01, "random": 0})
    env.reset()
    before = env.physics.data.qpos.copy()
    a = diva.murphy_sequences(env, n=3, length=20, behaviour="random", start="random", seed=4)
    b = diva.murphy_sequences(env, n=3, length=20, behaviour="random", start="random", seed=4)
    c = diva.murphy_sequences(env, n=3, length=20, behaviour="random", start="random", seed=5)
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x, y)
    assert not np.array_equal(a[0], c[0])
    np.testing.assert_array_equal(env.physics.data.qpos, before)


def test_stride_and_explicit_start():
    env = tasks.load("hill_car", "reach_top", {"friction": 0.01})
    full = diva.murphy_sequences(env, length=21, start=(0.0, 0.5))[0]
    strided = diva.murphy_sequences(env, length=3, start=(0.0, 0.5), stride=10)[0]
    np.testing.assert_array_equal(strided, full[::10])


def test_stop_on_termination_ends_at_the_goal():
    env = tasks.load("hill_car", "reach_top", {"friction": 0.0})
    (sequence,) = diva.murphy_sequences(env, length=100, behaviour="forward",
                                        start=(0.3, 1.5), stop_on_termination=True)
    assert len(sequence) < 100 and sequence[-1, 0] >= 0.5


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [({"length": 1}, "length"), ({"length": 0}, "length"), ({"n": 0}, "n must"),
     ({"behaviour": "jump"}, "behaviour"), ({"behaviour": 7}, "index"),
     ({"start": "top"}, "start"), ({"stride": 0}, "stride")],
)
def test_bad_arguments(kwargs, message):
    env = tasks.load("hill_car", "reach_top")
    with pytest.raises(ValueError, match=message):
        diva.murphy_sequences(env, **kwargs)
