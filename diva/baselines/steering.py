"""A hand-made discrete steering controller for the bicycle: the reference DIVA is measured
against (it uses the paper's 5 actions and knows nothing but the balance state).

Steering into the lean brings the wheels back under the centre of mass. The command
``u = k (2 ω + 0.5 ω̇ - θ) - θ̇`` (tilt ω, handlebar θ, their rates) steers left above
`band`, right below ``-band``, and does nothing in between.
"""

import numpy as np

# Indices in the paper's action table (nothing, steer_left, steer_right, lean_left, ...).
_NOTHING, _STEER_LEFT, _STEER_RIGHT = 0, 1, 2


def discrete_steering(state, gain: float = 20.0, band: float = 1.0) -> int:
    """The action index for balance state ``(θ, ω, dθ/dt, dω/dt)``."""
    theta, omega, dtheta, domega = np.asarray(state, dtype=float)
    u = gain * (2.0 * omega + 0.5 * domega - theta) - dtheta
    if u > band:
        return _STEER_LEFT
    if u < -band:
        return _STEER_RIGHT
    return _NOTHING


class SteeringController:
    """``policy(time_step) -> action index``: `discrete_steering` of the MuJoCo bicycle's
    balance state, read from `env`'s physics (D-REX's demonstrator on the bicycle)."""

    def __init__(self, env, gain: float = 20.0, band: float = 1.0):
        self.env, self.gain, self.band = env, gain, band

    def __call__(self, time_step=None) -> int:
        del time_step
        return discrete_steering(self.env.task.state_vector(self.env.physics), self.gain,
                                 self.band)
