"""Randløv & Alstrøm's (1998) analytic bicycle-balancing equations, as a `diva.Simulator`.

The reference model beside the MuJoCo bicycle: the same state vector (θ, ω, dθ/dt, dω/dt),
the same actions, Euler steps of 0.01 s. The equations follow the paper (and rlpy's port
term by term) with one correction: the lean of the centre of mass is
``φ = ω + arctan((d + w) / h)``; rlpy writes ``arctan(d + w) / h``.

    ω̈ = (M h g sin φ - cos φ (I_dc σ̇ θ̇ + sign(θ) v² (M_d r (1/r_f + 1/r_b) + M h / r_CM))) / I
    θ̈ = (T - I_dv σ̇ ω̇) / I_dl
    1/r_f = |sin θ| / l,   1/r_b = |tan θ| / l,   r_CM = sqrt((l - c)² + l² / tan² θ)

θ is clipped to ±80° (its rate set to 0 there); the bicycle falls when |ω| > 12°.
`step` is the nominal model (no noise: what a planner would use); `act` is one step of the
real system, with uniform noise in [-noise, noise] on d from its own seeded RNG.
"""

import math

import numpy as np

from diva.checks import check_real
from diva.simulator import PhysicsDivergenceError
from diva.tasks.bicycle import FALL_TILT, SPEED, STATE_NAMES, SYMMETRY, control_table

DT = 0.01  # s
V = SPEED  # m/s, 10 km/h
G = 9.82  # m/s^2
D_CM = 0.30  # m, cyclist CM above the bicycle's
C = 0.66  # m, horizontal distance from the front contact to the CM
H = 0.94  # m, height of the CM
M_C, M_D, M_P = 15.0, 1.7, 60.0  # kg: bicycle, tyre, cyclist
M = M_C + M_P
R = 0.34  # m, tyre radius
L = 1.11  # m, distance between the tyres' contacts
SIGMA_DOT = V / R  # rad/s, wheel spin
I_BC = 13.0 / 3.0 * M_C * H**2 + M_P * (H + D_CM) ** 2  # bicycle + cyclist about the contacts
I_DC = M_D * R**2  # tyre about its axle
I_DV = 1.5 * M_D * R**2
I_DL = 0.5 * M_D * R**2  # tyre about a diameter
HANDLEBAR_LIMIT = math.radians(80)
MAX_RATE = 1e3  # rad/s: far beyond any fall; a state past it has diverged


MAX_NOISE = 1.0  # m of the rider's displacement noise (the paper's 0.02): beyond, no rider

class RandlovBicycle:
    """Randløv's bicycle as a `diva.Simulator` with state (θ, ω, dθ/dt, dω/dt).

    Args:
      actions: ``"5"`` (the paper's) or ``"9"`` (Randløv's T x d combinations).
      noise: half-width (m) of the uniform noise on d in `act`.
      seed: seed of that noise.
    """

    symmetry = SYMMETRY
    state_names = STATE_NAMES

    def __init__(self, actions: str = "5", noise: float = 0.02, seed=None):
        table = control_table(actions, drive=0.0)
        self.action_names = tuple(table)
        self.controls = np.array([v[:2] for v in table.values()])  # (T, d)
        self.n_actions = len(self.controls)
        self.noise = check_real("noise (m)", noise, 0.0, MAX_NOISE)
        self.rng = np.random.default_rng(seed)
        self.state = np.zeros(4)

    # -- the Simulator interface -------------------------------------------------------
    def new_buffer(self) -> np.ndarray:
        """A buffer for the 4-D state."""
        return np.empty(4)

    def save(self, buffer: np.ndarray) -> None:
        """Copies the state into `buffer`."""
        buffer[:] = self.state

    def restore(self, buffer: np.ndarray) -> None:
        """Makes the state in `buffer` current."""
        self.state[:] = buffer

    def step(self, action: int, repeat: int = 1) -> None:
        """Applies `action` for `repeat` steps of 0.01 s, without noise (the nominal model)."""
        torque, displacement = self.controls[action]
        for _ in range(repeat):
            self._euler(torque, displacement)

    def state_vector(self) -> np.ndarray:
        """A copy of (θ, ω, dθ/dt, dω/dt)."""
        return self.state.copy()

    # -- the real system -----------------------------------------------------------------
    def set_state(self, state) -> None:
        """Puts the bicycle at balance state ``(θ, ω, dθ/dt, dω/dt)`` (copied in place)."""
        self.state[:] = state

    def act(self, action: int) -> None:
        """One control step with noise on the displacement."""
        torque, displacement = self.controls[action]
        self._euler(torque, displacement + self.rng.uniform(-self.noise, self.noise))

    def fallen(self) -> bool:
        """Whether |ω| > 12°."""
        return abs(self.state[1]) > FALL_TILT

    def _euler(self, torque: float, displacement: float) -> None:
        theta, omega, dtheta, domega = self.state
        phi = omega + math.atan(displacement / H)
        if theta == 0.0:
            inv_rf = inv_rb = inv_rcm = 0.0
        else:
            inv_rf = abs(math.sin(theta)) / L
            inv_rb = abs(math.tan(theta)) / L
            inv_rcm = 1.0 / math.sqrt((L - C) ** 2 + (L / math.tan(theta)) ** 2)
        sign = math.copysign(1.0, theta) if theta != 0.0 else 0.0
        ddomega = (M * H * G * math.sin(phi) - math.cos(phi) * (
            I_DC * SIGMA_DOT * dtheta
            + sign * V**2 * (M_D * R * (inv_rf + inv_rb) + M * H * inv_rcm))) / I_BC
        ddtheta = (torque - I_DV * SIGMA_DOT * domega) / I_DL
        new_theta = theta + DT * dtheta
        new_dtheta = dtheta + DT * ddtheta
        if abs(new_theta) > HANDLEBAR_LIMIT:
            new_theta, new_dtheta = math.copysign(HANDLEBAR_LIMIT, new_theta), 0.0
        self.state[:] = (new_theta, omega + DT * domega, new_dtheta, domega + DT * ddomega)
        # Non-finite or absurd states (rates beyond any fall) are never results.
        if not all(math.isfinite(x) and abs(x) < MAX_RATE for x in self.state):
            raise PhysicsDivergenceError(f"Randløv bicycle state became {self.state}")
