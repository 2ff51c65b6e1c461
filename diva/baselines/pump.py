"""A hand-made controller for the hill car: push the way the car moves (the energy pump).

Each push along the motion adds the engine's work to the car's energy, so the swings grow
until the car crests the hill: the textbook demonstrator of the mountain car, knowing the
speed's sign and nothing else. D-REX's demonstrator on the hill car
(`diva.baselines.drex`).
"""

from diva.actions import action_table, as_environment


class EnergyPump:
    """``policy(time_step) -> action index``: ``forward`` while the car moves forward or
    rests, ``backward`` while it moves back."""

    def __init__(self, env):
        self.env = as_environment(env)
        names = list(action_table(self.env)[0])
        self.forward, self.backward = names.index("forward"), names.index("backward")

    def __call__(self, time_step=None) -> int:
        del time_step  # the speed is read from the physics
        speed = self.env.task.state_vector(self.env.physics)[1]
        return self.forward if speed >= 0.0 else self.backward
