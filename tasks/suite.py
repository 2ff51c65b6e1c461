"""Adapters that give `dm_control.suite` tasks the hooks diva reads, the suite left untouched.

The environments are the suite's own (`dm_control.suite.load`: its reward, time limit,
control step and `initialize_episode`); each adapter only reads and writes the suite's
physics by joint name. For every adapted task:

- ``state_vector``: the joints' angles (wrapped to ``[-pi, pi)``, 0 = upright) or
  positions, then their velocities — read from qpos/qvel only, so valid after a raw
  `mj_step` and scaled alike by the rankers (the suite's observation would give cos/sin);
- ``set_state``: the inverse, by joint name;
- ``target_state``: upright at rest (and the cart centred);
- ``success``: the region where the suite's *sparse* reward of the task is 1 (pendulum:
  pole within 8 degrees of vertical; cartpole: cart within 0.25 m of centre and pole
  cosine >= 0.995; acrobot: tip inside the 0.2 m target sphere);
- ``random_state``: uniform over ``state_bounds``;
- ``symmetry``: every component changes sign under the left-right mirror (the motor's
  sign too), so ``V(-s) = V(s)``;
- ``actions``: not set — the method's default table ``{-1, 0, +1}`` per actuator
  (`diva.action_table`), whose all-zero control is the neutral action.

A task built by `dm_control.suite.load` directly gets the same hooks once this module is
imported (`import diva.tasks` does it).
"""

import dataclasses
import functools

import numpy as np
from dm_control import suite
from dm_control.suite import acrobot, cartpole, hopper, pendulum, walker

from diva.errors import InvalidInputError
from diva.hooks import register_adapter
from diva.tasks import suite_rewards
from diva.tasks.generic import adapt, has_hooks, wrap_angle


@dataclasses.dataclass(frozen=True)
class JointSpec:
    """One joint of an adapted task: its name, whether it is an angle (wrapped), and the
    bounds of its position and velocity in the state space (random starts, diameters)."""

    name: str
    angle: bool
    position_bound: float
    velocity_bound: float


class SuiteAdapter:
    """The `diva.hooks.TaskHooks` of one suite task instance, from named joints.

    Args:
      joints: the state's joints, in order; the state vector is their positions, then
        their velocities.
      success: ``physics -> bool``, the task's goal region.

    It keeps no reference to its task (the registry holds adapters weakly by task), and
    the physics is passed to every hook, as to a task's own.
    """

    def __init__(self, joints: tuple[JointSpec, ...], success):
        self.joints = joints
        self._names = [joint.name for joint in joints]
        self._angles = np.array([joint.angle for joint in joints])
        self.state_names = (tuple(f"{joint.name}_{'angle' if joint.angle else 'position'}"
                                  for joint in joints)
                            + tuple(f"{joint.name}_velocity" for joint in joints))
        self.target_state = np.zeros(2 * len(joints))
        self.symmetry = (-1.0,) * (2 * len(joints))
        # A recording's slice of U: the first angle and its rate (the pole, not the cart).
        first = next((i for i, joint in enumerate(joints) if joint.angle), 0)
        self.slice_components = (first, len(joints) + first)
        self.success = success
        self._bounds = np.array([joint.position_bound for joint in joints]
                                + [joint.velocity_bound for joint in joints])
        self._qpos = self._qvel = None  # joint addresses, found on the first physics seen

    def _addresses(self, physics):
        if self._qpos is None:
            model = physics.model
            ids = [model.name2id(name, "joint") for name in self._names]
            self._qpos = np.array([model.jnt_qposadr[i] for i in ids])
            self._qvel = np.array([model.jnt_dofadr[i] for i in ids])
        return self._qpos, self._qvel

    def state_vector(self, physics) -> np.ndarray:
        """Joint angles (wrapped) or positions, then velocities, from qpos/qvel only."""
        qpos, qvel = self._addresses(physics)
        data = physics.data
        positions = data.qpos[qpos]
        positions = np.where(self._angles, wrap_angle(positions), positions)
        return np.concatenate([positions, data.qvel[qvel]])

    def set_state(self, physics, state) -> None:
        """Writes a state vector into the joints' qpos/qvel (call inside `reset_context`)."""
        state = np.asarray(state, dtype=float)
        if state.shape != self.target_state.shape or not np.all(np.isfinite(state)):
            raise InvalidInputError(f"a state of this task is {len(self.target_state)} "
                                    f"finite numbers {self.state_names}, got {state!r}")
        qpos, qvel = self._addresses(physics)
        n = len(self.joints)
        physics.data.qpos[qpos] = state[:n]
        physics.data.qvel[qvel] = state[n:]

    def state_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """The box random states are drawn from: ±π for angles, the documented position and
        velocity bounds."""
        return -self._bounds, self._bounds.copy()

    def random_state(self, rng: np.random.Generator) -> np.ndarray:
        """A uniform random state within `state_bounds`."""
        low, high = self.state_bounds()
        return rng.uniform(low, high)


_COS_8_DEGREES = float(np.cos(np.deg2rad(8)))  # pendulum.py's _COSINE_BOUND


def _pendulum(task) -> SuiteAdapter:
    # Velocity bound: random actions from random states stayed below 7 rad/s in 3,000 steps.
    del task  # one adapter shape for every pendulum task
    return SuiteAdapter((JointSpec("hinge", True, np.pi, 8.0),),
                        lambda physics: bool(physics.pole_vertical() >= _COS_8_DEGREES))


def _cartpole_success(physics) -> bool:
    # The sparse reward's region (cartpole.Balance._CART_RANGE, _ANGLE_COSINE_RANGE).
    return bool(abs(physics.cart_position()) <= 0.25
                and np.all(physics.pole_angle_cosine() >= 0.995))


def _cartpole(task) -> SuiteAdapter:
    # The slider's range is +-1.8 m (cartpole.xml); random actions stayed below 3 m/s and
    # 5 rad/s.
    del task
    return SuiteAdapter((JointSpec("slider", False, 1.8, 4.0),
                               JointSpec("hinge_1", True, np.pi, 8.0)), _cartpole_success)


def _acrobot_success(physics) -> bool:
    return bool(physics.to_target() <= physics.named.model.site_size["target", 0])


def _acrobot(task) -> SuiteAdapter:
    # The zero-torque fall from upright reached 9 and 21 rad/s.
    del task
    return SuiteAdapter((JointSpec("shoulder", True, np.pi, 10.0),
                               JointSpec("elbow", True, np.pi, 25.0)), _acrobot_success)


register_adapter(pendulum.SwingUp, _pendulum)
register_adapter(cartpole.Balance, _cartpole)
register_adapter(acrobot.Balance, _acrobot)

# The (domain, task) pairs with an adapter of their own (tuned state bounds, symmetry, the
# sparse variant's region for the smooth-reward tasks); `load` adapts every other suite
# task from its model (`diva.tasks.generic`).
TASKS = (("pendulum", "swingup"), ("cartpole", "balance"), ("cartpole", "swingup"),
         ("cartpole", "balance_sparse"), ("cartpole", "swingup_sparse"),
         ("acrobot", "swingup"), ("acrobot", "swingup_sparse"))


# Standing tasks (and the many-pole cartpoles), adapted from their model with three
# declarations the generic adapter cannot find by itself (their reward is 1 only exactly
# upright): the goal region is the task's own standing terms, the target the model's
# standing pose (qpos0) at rest, and goal states that pose perturbed (joint angles ~ N(0,
# 0.05 rad), velocities ~ N(0, 0.1)).
_POSE_NOISE, _SPEED_NOISE = 0.05, 0.1
_COS_25_DEGREES = float(np.cos(np.deg2rad(25)))


def _walker_standing(physics) -> bool:
    # walker.py's standing term is 1 from _STAND_HEIGHT up; its upright term is graded.
    return bool(physics.torso_height() >= walker._STAND_HEIGHT
                and physics.torso_upright() >= _COS_25_DEGREES)


def _hopper_standing(physics) -> bool:
    # hopper.py's standing term: 1 while the torso is 0.6 to 2 m above the foot.
    return bool(hopper._STAND_HEIGHT <= physics.height() <= 2.0)


def _standing_declaration(success):
    def declare(env) -> dict:
        model = env.physics.model
        target = np.concatenate([model.qpos0, np.zeros(model.nv + model.na)])

        def goal_state(physics, rng):
            saved = physics.get_state().copy()
            try:
                for _ in range(1000):
                    state = target.copy()
                    state[:model.nq] += rng.normal(0.0, _POSE_NOISE, model.nq)
                    state[model.nq:model.nq + model.nv] = rng.normal(0.0, _SPEED_NOISE,
                                                                     model.nv)
                    with physics.reset_context():
                        physics.set_state(state[:model.nq + model.nv + model.na])
                    if success(physics):
                        return state
            finally:
                with physics.reset_context():
                    physics.set_state(saved)
            raise InvalidInputError("no perturbed standing pose is in the standing region")

        return {"success": success, "target_state": target, "goal_state": goal_state}
    return declare


@dataclasses.dataclass(frozen=True)
class Declared:
    """What is declared for one suite task, the one place for it: the generic adapter's
    help (``adapter(env) -> adapt keywords``), and `SuiteConfig` fields whose default
    differs on this task (``settings``), each for the measured reason in ``reason``."""

    adapter: object = None
    settings: dict = dataclasses.field(default_factory=dict)
    reason: str = ""


# Declarations for suite tasks. The cartpole with two or three poles: its smooth reward is
# never 1 on sampled states, so the goal region is the sparse one over every pole
# (`_cartpole_success` reads them all), around the model's upright pose.
# The settings: where the suite default (`diva.study.suite.SuiteConfig`) missed a task's
# goal on the selection seeds, the change that was measured to fix it
# (docs/suite_default.md, `diva reproduce --experiment suite-default`).
_FAST_CONTROL = ("the control step is 0.01 s, half the others': the default 20 steps plan "
                 "0.2 s ahead, too short to see the pole's fall; 40 steps (0.4 s, as the "
                 "other tasks' 20) measured better on every cartpole task and the acrobot")
_HORIZON_40 = Declared(settings={"horizon": 40}, reason=_FAST_CONTROL)
_SWINGUP_40 = Declared(
    settings={"horizon": 40, "knots": 8},
    reason=_FAST_CONTROL + "; and a swing-up's plan changes its push more often: 8 knots "
                           "over those 40 steps (5 control steps each, as the default's 20 "
                           "steps in 4) measured better on both cartpole swing-ups (the "
                           "balances and the acrobot measured better with 4)")
DECLARED = {("walker", "stand"): Declared(_standing_declaration(_walker_standing)),
            ("hopper", "stand"): Declared(_standing_declaration(_hopper_standing)),
            **{("cartpole", task): dataclasses.replace(
                _HORIZON_40, adapter=_standing_declaration(_cartpole_success))
               for task in ("two_poles", "three_poles")},
            **{("cartpole", task): _HORIZON_40 for task in ("balance", "balance_sparse")},
            **{("cartpole", task): _SWINGUP_40 for task in ("swingup", "swingup_sparse")},
            **{("acrobot", task): _HORIZON_40 for task in ("swingup", "swingup_sparse")},
            ("pendulum", "swingup"): Declared(
                settings={"push_length": 300, "horizon": 40},
                reason="the motor cannot hold the pole a few degrees from upright, so "
                       "random actions from the top never reach the fast swings a swing-up "
                       "passes through; each motor direction held 300 steps from the top "
                       "spins it up through them (the falls recipe's pushes); and the "
                       "result moved with the utility's seed at 20 steps (one seed's "
                       "utility scored 0 in all 10 episodes): over three selection seeds "
                       "40 steps (0.8 s) measured better on each"),
            ("reacher", "easy"): Declared(
                settings={"features": ("shoulder", "wrist", "geom_pos[target].x",
                                       "geom_pos[target].y"), "gamma": 10.0},
                reason="goal states are drawn with random joint velocities, so a "
                       "sequence's early states differ from its late ones in speed as much "
                       "as in the finger's distance to the target; the utility seeing the "
                       "arm's angles and the target only, with a narrower kernel (gamma "
                       "10), measured better on two of three selection seeds and equal on "
                       "the third"),
            ("point_mass", "easy"): Declared(
                settings={"mss_length": 300, "gamma": 10.0},
                reason="the target is 3 cm across in a 58 cm arena where the mass starts "
                       "anywhere: 40 random steps from the target do not reach back to "
                       "the starts, 300 do; and the utility must tell apart states a few "
                       "hundredths of the arena apart, which the default kernel width "
                       "(gamma 2 on [0, 1]-scaled states) smooths over: gamma 10 measured "
                       "better (gamma 30 less so)")}


def declared_settings(domain: str, task: str) -> dict:
    """The `SuiteConfig` defaults declared for `domain`/`task` (`DECLARED`), else none."""
    declared = DECLARED.get((domain, task))
    return {} if declared is None else dict(declared.settings)


# Straight down at rest, in each domain's state vector (the acrobot's elbow angle is
# relative to the upper arm, so its lower arm hangs straight at elbow 0).
_HANGING = {"pendulum": (-np.pi, 0.0), "cartpole": (0.0, -np.pi, 0.0, 0.0),
            "acrobot": (-np.pi, 0.0, 0.0, 0.0)}


def hanging_state(domain: str) -> np.ndarray:
    """The state hanging straight down at rest of an adapted `domain`."""
    if domain not in _HANGING:
        raise InvalidInputError(f"unknown suite domain {domain!r}; adapted: {sorted(_HANGING)}")
    return np.array(_HANGING[domain])


def check_suite_task(domain: str, task: str) -> None:
    """Raises `InvalidInputError` unless `domain`/`task` is in `dm_control.suite.ALL_TASKS`
    (naming the valid domains, or the domain's valid tasks)."""
    if (domain, task) in suite.ALL_TASKS:
        return
    domains = sorted({d for d, _ in suite.ALL_TASKS})
    if domain not in domains:
        raise InvalidInputError(f"unknown suite task {domain}/{task}: dm_control.suite has "
                                f"the domains {domains}")
    raise InvalidInputError(f"unknown suite task {domain}/{task}: the tasks of {domain} are "
                            f"{sorted(t for d, t in suite.ALL_TASKS if d == domain)}")


@functools.cache
def actuator_count(domain: str, task: str) -> int:
    """The number of actuators of a `dm_control.suite` task (its action spec's size)."""
    return int(suite.load(domain, task).action_spec().shape[0])


def load(domain: str, task: str, task_kwargs=None, environment_kwargs=None,
         visualize_reward: bool = False, *, require_goal: bool = True):
    """The suite's own environment of any `dm_control.suite` `domain`/`task`, with diva's
    hooks: the adapter above for the tasks in `TASKS`, else the generic model adapter
    (`diva.tasks.generic`), which refuses a task whose goal region it cannot find (unless
    `require_goal` is False: the yardsticks need none).

    Adapters go by model, not by task class: a task that shares its class with an adapted
    one but runs another model (cartpole's two_poles and three_poles share `Balance` with
    the one-pole tasks) gets the generic adapter, so its state holds every joint."""
    check_suite_task(domain, task)
    try:
        env = suite.load(domain, task, task_kwargs=task_kwargs,
                         environment_kwargs=environment_kwargs,
                         visualize_reward=visualize_reward)
    except TypeError as error:
        if "unexpected keyword argument" in str(error):
            raise InvalidInputError(f"{domain}/{task}: {error}") from None
        raise
    if (domain, task) not in TASKS or not has_hooks(env.task):
        declared = DECLARED.get((domain, task))
        helped = {} if declared is None or declared.adapter is None else declared.adapter(env)
        try:
            adapt(env, require_goal=require_goal, **helped)
        except InvalidInputError as error:
            raise InvalidInputError(f"{domain}/{task}: {error}") from None
    # The reward planner's batch of rewards (the suite's formula over arrays), where
    # written; a task attribute, read through `diva.hooks.hook` like the adapters' hooks.
    env.task.batch_reward = suite_rewards.for_task(env.task, env.physics.model.ptr)
    return env
