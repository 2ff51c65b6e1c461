"""diva-rl: Direct Value Learning (DIVA) — value functions ranked from bad behaviour.

The data flow: `murphy_sequences` (bad behaviour on a dm_control task) -> `RankSVM` or
`FastRankSVM` (the utility U; `FeatureUtility` when it sees only some state components)
-> `GreedyPolicy` (look-ahead through the simulator) or, model-free, `Qutility` +
`QPolicy` -> `evaluate`. The task hooks the method reads are declared in `TaskHooks`; bad
input raises `InvalidInputError`. Beyond the paper, `diva.iteration` improves a utility
from its greedy policy's own runs (rank policy iteration). The paper's study is
`diva.study`, the CLI `diva.cli`.
"""

from diva import _gl  # noqa: F401  (sets MUJOCO_GL before dm_control is imported)
from diva.actions import action_table, state_vector
from diva.errors import InvalidInputError
from diva.evaluation import evaluate, summarize
from diva.fast_ranking import FastRankSVM
from diva.features import FeatureUtility
from diva.hooks import TaskHooks
from diva.lookahead import GreedyPolicy, LookAhead
from diva.mss import murphy_sequences
from diva.qutility import QPolicy, Qutility
from diva.ranking import RankSVM
from diva.simulator import MuJoCoSimulator, PhysicsDivergenceError, Simulator

__version__ = "0.1.0"

# Last, so that the domains can import the method: registers the dm_control.suite adapters.
from diva import tasks  # noqa: F401

__all__ = [
    "FastRankSVM",
    "FeatureUtility",
    "GreedyPolicy",
    "InvalidInputError",
    "LookAhead",
    "MuJoCoSimulator",
    "PhysicsDivergenceError",
    "QPolicy",
    "Qutility",
    "RankSVM",
    "Simulator",
    "TaskHooks",
    "action_table",
    "evaluate",
    "murphy_sequences",
    "state_vector",
    "summarize",
]
