"""Bicycle domain: Randløv & Alstrøm's (1998) balancing task on a MuJoCo rider and bicycle.

## Description
A rider on a bicycle rolls on a plane at 10 km/h and must not fall. The bicycle is real
MuJoCo physics (`models/bicycle.xml`): a frame on a free joint, two wheels on hinges
touching the ground through contact, a fork on a steering hinge tilted 18° with 0.08 m
of trail, and a 60 kg rider on a lateral slide. Nothing here scripts the dynamics; the
analytic reference model of Randløv's equations is `diva.tasks.randlov`.

## State vector (`state_vector`, also the flattened observation)
| index | name             | meaning                                    | unit  |
|-------|------------------|--------------------------------------------|-------|
| 0     | `handlebar`      | steering angle θ, + = steer left           | rad   |
| 1     | `tilt`           | lean ω of the frame from vertical, + = left | rad   |
| 2     | `handlebar_rate` | dθ/dt                                      | rad/s |
| 3     | `tilt_rate`      | dω/dt                                      | rad/s |
The full MuJoCo state (position, heading, wheel spins, rider) stays in the physics, which
is what the look-ahead clones.

## Actions (`actions`, control vectors for the actuators steer, lean, drive)
The paper's 5: `nothing`, `steer_left` (T = +2 N m), `steer_right` (T = -2 N m),
`lean_left` (d = +0.02 m), `lean_right` (d = -0.02 m); with ``actions="9"``, Randløv's 9
combinations of T ∈ {-2, 0, 2} and d ∈ {-0.02, 0, 0.02}. Every step adds uniform noise in
[-0.02, 0.02] m to d (the task's seeded RNG). The drive servo holds 10 km/h throughout.

## Transition dynamics
MuJoCo, dt 2 ms, `implicitfast`, 5 physics steps per 0.01 s control step.

## Reward, start, episode end
Reward 0 per step, -1 on the fall. Episodes start upright at 10 km/h (``speed`` sets
another forward speed, up to 13 m/s); ``initial_state`` starts every episode from a given
balance state (θ, ω, dθ/dt, dω/dt) instead, e.g. a 6° lean for recovery tests; with
``random_start`` the handlebar angle and tilt are drawn from U[-0.02, 0.02] rad and their
rates from U[-0.1, 0.1] rad/s (a region from which a steering controller recovers:
`tests/test_bicycle.py`). An episode ends with a fall, |tilt| > π/15 (12°), or at the
time limit of 300 s = 30,000 control steps.

## Symmetry
The model is mirror-symmetric (left/right), so the value of a state is invariant under
``s -> -s``: `symmetry` declares it for rankers that use it.
"""

import collections
import itertools
import math

import numpy as np
from dm_control import mujoco
from dm_control.rl import control
from dm_control.suite import base
from dm_control.utils import containers
from dm_env import specs

from diva import models
from diva.checks import check_real, check_time_limit
from diva.errors import InvalidInputError

_CONTROL_TIMESTEP = 0.01  # s, Randløv's dt
_DEFAULT_TIME_LIMIT = 300.0  # s = 30,000 control steps
SPEED = 10 / 3.6  # m/s, Randløv's v
MAX_SPEED = 13.0  # m/s, within the drive servo's range (40 rad/s x 0.34 m)
FALL_TILT = math.pi / 15  # rad (12°)
STATE_NAMES = ("handlebar", "tilt", "handlebar_rate", "tilt_rate")
SYMMETRY = (-1.0, -1.0, -1.0, -1.0)  # V(s) = V(-s): the bicycle is left-right symmetric
CONTROL_SYMMETRY = (-1.0, -1.0, 1.0)  # the mirror image of (T, d, drive)
_TORQUE = 2.0  # N m, Randløv's T
_DISPLACEMENT = 0.02  # m, Randløv's d
RIDER_NOISE = 0.02  # m, Randløv's noise on d
_RANDOM_START = (0.02, 0.1)  # rad, rad/s: bounds of random_start angles and rates
MSS_START = (0.05, 0.2)  # rad, rad/s: bounds of `random_state` (MSS starts)
# The rider's own state (d, dd/dt), which the balance state leaves out: the lean actuator
# is a position servo, so the rider moves with a velocity of its own. Bounds of the
# rider's start where a learner draws it: d within the lean actions' +-0.02 m, its rate
# within about the largest that random control reaches from the MSS box.
RIDER_NAMES = ("rider", "rider_rate")
RIDER_SYMMETRY = (-1.0, -1.0)  # the mirror image moves the rider to the other side
RIDER_START = (_DISPLACEMENT, 0.15)  # m, m/s
# The widest start rates a study may ask for: from a 5 rad/s lean rate the bicycle passes
# the 12° fall tilt within a few control steps, and far beyond it the physics diverges.
MAX_START_RATE = 5.0  # rad/s
_HANDLEBAR_RANGE = math.radians(80)  # the steer joint's range in bicycle.xml

SUITE = containers.TaggedTasks()


def get_model_and_assets():
    """Returns the model XML string and a dict of assets (none)."""
    return models.read("bicycle.xml"), {}


def control_table(actions: str, drive: float) -> collections.OrderedDict:
    """The control vectors (T, d, drive) of the 5 paper actions or Randløv's 9."""
    if actions == "5":
        pairs = {"nothing": (0.0, 0.0), "steer_left": (_TORQUE, 0.0),
                 "steer_right": (-_TORQUE, 0.0), "lean_left": (0.0, _DISPLACEMENT),
                 "lean_right": (0.0, -_DISPLACEMENT)}
    elif actions == "9":
        pairs = {f"T{t:+g},d{d:+g}": (t, d) for t, d in itertools.product(
            (-_TORQUE, 0.0, _TORQUE), (-_DISPLACEMENT, 0.0, _DISPLACEMENT))}
    else:
        raise InvalidInputError(
            f"actions must be '5' (the paper's) or '9' (Randløv's), got {actions!r}")
    return collections.OrderedDict(
        (name, np.array([t, d, drive])) for name, (t, d) in pairs.items())


MODEL_TIMESTEP = 0.002  # s: bicycle.xml sets none, so MuJoCo's default


def check_timestep(timestep: float) -> float:
    """`timestep` (s), if it is in (0, 0.01] and a whole fraction of the 0.01 s control
    step; raises `InvalidInputError` otherwise."""
    timestep = check_real("timestep (s)", timestep, 0.0, _CONTROL_TIMESTEP, low_open=True)
    sub_steps = _CONTROL_TIMESTEP / timestep
    if abs(sub_steps - round(sub_steps)) > 1e-9:
        raise InvalidInputError(f"timestep must divide the {_CONTROL_TIMESTEP} s control "
                                f"step, got {timestep}")
    return timestep


@SUITE.add("benchmarking")
def balance(time_limit=_DEFAULT_TIME_LIMIT, actions="5", noise=RIDER_NOISE, random_start=False,
            initial_state=None, speed=SPEED, timestep=None, random=None,
            environment_kwargs=None):
    """Returns the bicycle balance task (arguments: see `Balance`; `speed` in m/s;
    `timestep`: the physics timestep in s instead of the model's 2 ms, a whole fraction
    of the 0.01 s control step — for fidelity studies, `benchmarks/bicycle_timestep.py`)."""
    environment_kwargs = dict(environment_kwargs or {})
    time_limit = check_time_limit(time_limit)
    speed = check_real("speed (m/s)", speed, 0.0, MAX_SPEED, low_open=True)
    physics = Physics.from_xml_string(*get_model_and_assets())
    if timestep is not None:
        physics.model.opt.timestep = check_timestep(timestep)
    task = Balance(actions=actions, noise=noise, random_start=random_start,
                   initial_state=initial_state, speed=float(speed),
                   drive=speed / physics.tyre_radius(), random=random)
    # legacy_step=False: physics.step is a plain mj_step of the mjSTATE_INTEGRATION state,
    # which the look-ahead saves and restores.
    return control.Environment(physics, task, time_limit=time_limit,
                               control_timestep=_CONTROL_TIMESTEP, legacy_step=False,
                               **environment_kwargs)


class Physics(mujoco.Physics):
    """Physics of the rider and bicycle, with named views of its state."""

    def _index(self, joint: str, kind: str) -> int:
        # A cached address instead of dm_control's named indexing: reading
        # `self.named.data.qpos["steer"][0]` took 11.5 µs against 3.8 µs for
        # `handlebar_angle()` through this cache (timeit, 20,000 reads on a loaded 2-core
        # machine), and the state vector is read at every look-ahead leaf.
        cache = self.__dict__.setdefault("_diva_index", {})
        key = (joint, kind)
        if key not in cache:
            address = self.model.jnt_qposadr if kind == "qpos" else self.model.jnt_dofadr
            cache[key] = int(address[self.model.name2id(joint, "joint")])
        return cache[key]

    def tyre_radius(self) -> float:
        """Radius of the tyres (m)."""
        return float(self.named.model.geom_size["rear_tyre", 0])

    def handlebar_angle(self) -> float:
        """Steering angle θ (rad), positive to the left."""
        return float(self.data.qpos[self._index("steer", "qpos")])

    def handlebar_rate(self) -> float:
        """dθ/dt (rad/s)."""
        return float(self.data.qvel[self._index("steer", "dof")])

    def tilt(self) -> float:
        """Lean ω of the frame from the vertical (rad), positive to the left."""
        return _tilt(*self.data.qpos[3:7])

    def tilt_rate(self) -> float:
        """dω/dt (rad/s): minus the frame's angular velocity about its own x axis."""
        return -float(self.data.qvel[3])

    def speed(self) -> float:
        """Horizontal speed of the rear contact point (m/s)."""
        return float(np.hypot(self.data.qvel[0], self.data.qvel[1]))

    def rider_displacement(self) -> float:
        """Sideways position of the rider on the frame (m), positive to the left."""
        return float(self.data.qpos[self._index("lean", "qpos")])

    def rider_rate(self) -> float:
        """Sideways velocity of the rider on the frame (m/s), positive to the left."""
        return float(self.data.qvel[self._index("lean", "dof")])

    def rider_state(self) -> np.ndarray:
        """(d, dd/dt): the rider's displacement (m) and its rate (m/s)."""
        return np.array([self.rider_displacement(), self.rider_rate()])

    def set_rider(self, displacement: float, rate: float) -> None:
        """Puts the rider at `displacement` (m) on the frame, moving at `rate` (m/s)."""
        self.data.qpos[self._index("lean", "qpos")] = displacement
        self.data.qvel[self._index("lean", "dof")] = rate
        self.forward()

    def contact_penetration(self) -> float:
        """Deepest tyre-ground penetration now (m, >= 0)."""
        depths = [-self.data.contact[i].dist for i in range(self.data.ncon)]
        return max([0.0, *depths])

    def set_balance_state(self, handlebar, tilt, handlebar_rate, tilt_rate,
                          speed=SPEED) -> None:
        """Upright-at-origin bicycle, heading +x, in the given balance state, rolling."""
        self.data.qpos[:] = self.model.qpos0
        self.data.qvel[:] = 0.0
        self.data.act[:] = 0.0
        # Tilt to the left = rotation about +x by -tilt, about the contact line (the
        # frame's origin is the rear contact point).
        self.data.qpos[3:7] = (math.cos(-tilt / 2), math.sin(-tilt / 2), 0.0, 0.0)
        self.data.qpos[self._index("steer", "qpos")] = handlebar
        self.data.qvel[0] = speed
        self.data.qvel[3] = -tilt_rate
        self.data.qvel[self._index("steer", "dof")] = handlebar_rate
        spin = speed / self.tyre_radius()
        self.data.qvel[self._index("rear_axle", "dof")] = spin
        self.data.qvel[self._index("front_axle", "dof")] = spin


class Balance(base.Task):
    """Keep the bicycle up for the time limit."""

    symmetry = SYMMETRY
    control_symmetry = CONTROL_SYMMETRY
    state_names = STATE_NAMES
    fall_tilt = FALL_TILT

    def __init__(self, actions="5", noise=RIDER_NOISE, random_start=False, initial_state=None,
                 speed=SPEED, drive=SPEED / 0.34, random=None):
        """Initializes the task.

        Args:
          actions: ``"5"`` (the paper's actions) or ``"9"`` (Randløv's combinations).
          noise: half-width (m) of the uniform noise added to the displacement d.
          random_start: perturb the upright start (see the module docstring).
          initial_state: optional balance state (θ, ω, dθ/dt, dω/dt) every episode starts
            from (rad, rad/s); |ω| must be below the fall tilt.
          speed: forward speed (m/s) the episodes start with.
          drive: target rear-wheel speed (rad/s) of the drive servo.
          random: seed or `numpy.random.RandomState` (noise and random starts).
        """
        check_real("noise (m)", noise, 0.0, 0.04)
        if initial_state is not None:
            initial_state = _check_state(initial_state)
            if abs(initial_state[1]) >= FALL_TILT:
                raise InvalidInputError(
                    f"initial tilt must be within ±{FALL_TILT:.4g} rad "
                    f"({math.degrees(FALL_TILT):g}°), got {initial_state[1]:.4g} rad")
            if random_start:
                raise InvalidInputError("give initial_state or random_start, not both")
        self.actions = control_table(actions, drive)
        self.noise = float(noise)
        self.random_start = bool(random_start)
        self.initial_state = initial_state
        self.speed = float(speed)
        super().__init__(random=random)

    def random_state(self, rng: np.random.Generator) -> np.ndarray:
        """A start for an MSS: angles in ±0.05 rad, rates in ±0.2 rad/s, uniform."""
        angle, rate = MSS_START
        return rng.uniform([-angle, -angle, -rate, -rate], [angle, angle, rate, rate])

    def set_state(self, physics: Physics, state) -> None:
        """Puts the bicycle (upright at the origin, 10 km/h) in balance state `state`."""
        physics.set_balance_state(*_check_state(state), speed=self.speed)
        physics.data.ctrl[:] = self.actions[next(iter(self.actions))]
        physics.forward()

    def initialize_episode(self, physics):
        state = np.zeros(4) if self.initial_state is None else self.initial_state
        if self.random_start:
            angle, rate = _RANDOM_START
            state = self.random.uniform([-angle, -angle, -rate, -rate],
                                        [angle, angle, rate, rate])
        physics.set_balance_state(*state, speed=self.speed)
        super().initialize_episode(physics)

    def before_step(self, action, physics):
        control_vector = np.array(action, dtype=float)
        control_vector[1] += self.random.uniform(-self.noise, self.noise)
        physics.set_control(control_vector)

    def state_vector(self, physics: Physics) -> np.ndarray:
        """(θ, ω, dθ/dt, dω/dt), from qpos/qvel only (valid right after a raw mj_step)."""
        return np.array([physics.handlebar_angle(), physics.tilt(),
                         physics.handlebar_rate(), physics.tilt_rate()])

    def state_vectors(self, physics: Physics, qpos: np.ndarray,
                      qvel: np.ndarray) -> np.ndarray:
        """`state_vector` of each row of qpos/qvel (the tilt by `math.atan2` row by row,
        as `tilt`, so that the two agree bit for bit)."""
        steer_q, steer_v = physics._index("steer", "qpos"), physics._index("steer", "dof")
        out = np.empty((len(qpos), 4))
        out[:, 0] = qpos[:, steer_q]
        out[:, 1] = [_tilt(*row) for row in qpos[:, 3:7].tolist()]
        out[:, 2] = qvel[:, steer_v]
        out[:, 3] = -qvel[:, 3]
        return out

    def observation_spec(self, physics):
        """Bounded specs where the model bounds a component (the handlebar's ±80° joint
        range, a tilt of at most ±90°); the rates are unbounded."""
        bounded = {"handlebar": _HANDLEBAR_RANGE, "tilt": math.pi / 2}
        return collections.OrderedDict(
            (name, specs.BoundedArray((1,), np.float64, -bounded[name], bounded[name], name=name)
             if name in bounded else specs.Array((1,), np.float64, name=name))
            for name in ("handlebar", "tilt", "handlebar_rate", "tilt_rate"))

    def get_observation(self, physics):
        obs = collections.OrderedDict()
        obs["handlebar"] = np.array([physics.handlebar_angle()])
        obs["tilt"] = np.array([physics.tilt()])
        obs["handlebar_rate"] = np.array([physics.handlebar_rate()])
        obs["tilt_rate"] = np.array([physics.tilt_rate()])
        return obs

    def fallen(self, physics) -> bool:
        """Whether |tilt| exceeds 12°."""
        return abs(physics.tilt()) > FALL_TILT

    def get_reward(self, physics):
        return -1.0 if self.fallen(physics) else 0.0

    def get_termination(self, physics):
        return 0.0 if self.fallen(physics) else None

    def success(self, physics) -> bool:
        """Balanced: not fallen (at the end of an episode: held to the time limit)."""
        return not self.fallen(physics)


def rider_state_vector(env) -> np.ndarray:
    """The balance state (θ, ω, dθ/dt, dω/dt) of a bicycle environment with the rider's
    displacement and its rate after it (what a model-free Qutility with the rider sees)."""
    return np.concatenate([env.task.state_vector(env.physics), env.physics.rider_state()])


class WithRider:
    """`sim` (a simulator on the bicycle's `physics`, e.g. `diva.simulator.MuJoCoSimulator`)
    whose state vector also holds the rider's displacement and rate
    (`rider_state_vector`)."""

    def __init__(self, sim, physics: Physics):
        self.sim, self.physics = sim, physics

    def __getattr__(self, name):
        return getattr(self.sim, name)

    def state_vector(self) -> np.ndarray:
        """The simulator's state vector, then (d, dd/dt)."""
        return np.concatenate([self.sim.state_vector(), self.physics.rider_state()])


def rider_start(env, reset):
    """``rng -> None``: `reset(rng)`, then the rider put at ``d ~ U±RIDER_START[0]`` moving at
    ``U±RIDER_START[1]`` (drawn from the same generator)."""
    bound = np.array(RIDER_START)

    def start(rng):
        reset(rng)
        env.physics.set_rider(*rng.uniform(-bound, bound))

    return start


def _tilt(w: float, x: float, y: float, z: float) -> float:
    """The tilt of the frame quaternion (w, x, y, z): -(roll about the frame's x axis),
    from the third row of the rotation matrix."""
    return -math.atan2(2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y))


def _check_state(state) -> np.ndarray:
    state = np.array(state, dtype=float)
    if state.shape != (4,) or not np.all(np.isfinite(state)):
        raise InvalidInputError(f"bicycle state must be 4 finite numbers (θ, ω, dθ/dt, dω/dt), "
                                f"got {state!r}")
    return state
