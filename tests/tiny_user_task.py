"""A user's own MuJoCo task, written here and nowhere in diva: a motor-driven pole to hold
upright. It declares only its goal region (`success`); everything else diva reads from its
model through the generic adapter (`diva.tasks.generic`)."""

import numpy as np
from dm_control import mujoco
from dm_control.rl import control
from dm_control.suite import base

XML = """
<mujoco model="tiny pole">
  <option timestep="0.01"/>
  <worldbody>
    <body name="pole">
      <joint name="swing" type="hinge" axis="0 1 0" damping="0.2"/>
      <geom name="rod" type="capsule" fromto="0 0 0 0 0 0.5" size="0.03" mass="0.5"/>
    </body>
  </worldbody>
  <actuator>
    <!-- 1.5 N m at full control: more than the 1.2 N m gravity torque when horizontal -->
    <motor name="torque" joint="swing" gear="1.5" ctrlrange="-1 1" ctrllimited="true"/>
  </actuator>
</mujoco>
"""


class Physics(mujoco.Physics):
    def angle(self) -> float:
        """The pole's angle from upright (rad)."""
        return float(self.named.data.qpos["swing"][0])


class HoldUp(base.Task):
    def initialize_episode(self, physics):
        physics.named.data.qpos["swing"] = self.random.uniform(-np.pi, np.pi)
        super().initialize_episode(physics)

    def get_observation(self, physics):
        return {"angle": np.array([physics.angle()]), "rate": physics.velocity().copy()}

    def get_reward(self, physics):
        return float(self.success(physics))

    def success(self, physics) -> bool:
        """The goal region: within 0.2 rad of upright."""
        return bool(np.cos(physics.angle()) >= np.cos(0.2))


def make_env(random=None):
    """The environment, built as a dm_control suite factory builds one."""
    physics = Physics.from_xml_string(XML)
    return control.Environment(physics, HoldUp(random=random), time_limit=4.0)


class NoGoal(HoldUp):
    """The same pole with a reward that is never 1 and no declared goal region."""

    success = None

    def get_reward(self, physics):
        return 0.5 * (1.0 + np.cos(physics.angle())) * 0.9


def make_goalless_env(random=None):
    """An environment diva must refuse: no goal region can be found or is declared."""
    return control.Environment(Physics.from_xml_string(XML), NoGoal(random=random),
                               time_limit=4.0)
