"""diva-rl: Direct Value Learning (DIVA) — value functions ranked from bad behaviour.

The data flow: `murphy_sequences` (bad behaviour on a dm_control task) -> `RankSVM` (the
utility U) -> `GreedyPolicy` (look-ahead through the simulator) -> `evaluate`.
"""

from diva import _gl  # noqa: F401  (sets MUJOCO_GL before dm_control is imported)
from diva.actions import action_table, state_vector
from diva.evaluation import evaluate, summarize
from diva.lookahead import GreedyPolicy, LookAhead
from diva.mss import murphy_sequences
from diva.ranking import RankSVM
from diva.simulator import MuJoCoSimulator, PhysicsDivergenceError, Simulator

__version__ = "0.1.0"

__all__ = [
    "GreedyPolicy",
    "LookAhead",
    "MuJoCoSimulator",
    "PhysicsDivergenceError",
    "RankSVM",
    "Simulator",
    "action_table",
    "evaluate",
    "murphy_sequences",
    "state_vector",
    "summarize",
]
