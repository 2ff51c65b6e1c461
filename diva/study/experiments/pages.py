"""Every page of ``docs/`` that no experiment of the registry writes yet: its question in
one line and what makes it (a benchmark script, a test script, or a person).

`diva reproduce --experiment index` renders these beside the registry's own pages into
``docs/index.md``; a test holds the catalogue to the folder (every page listed, every
listed page there, every generated page naming its command). A page that moves into an
experiment (`diva.study.experiments`) leaves this list.
"""

from __future__ import annotations

import dataclasses


@dataclasses.dataclass(frozen=True)
class Page:
    """A page of ``docs/``: its file name, its question, and the command that writes it
    (``""``: written by hand, from the pages and commands it names)."""

    name: str
    question: str
    command: str = ""
    chapter: str = "other"


_B = "python benchmarks/"
PAGES = (
    Page("results.md", "What did every experiment measure, in brief, and what did not "
         "reproduce?", chapter="overview"),
    Page("usage.md", "How do I use the library, the command line, recordings and "
         "gymnasium?", chapter="overview"),
    # The hill car.
    Page("hill_car.md", "What does model-based DIVA do on the hill car, and with which "
         "ranker?", chapter="hill car"),
    Page("hill_car_calibration.md", "Does the MuJoCo hill car match the mountain car's "
         "equations?", _B + "hill_car_calibration.py", "hill car"),
    Page("friction_sweep.md", "Does the paper's Fig. 2 reproduce: DIVA against SARSA(λ) "
         "over friction?", chapter="hill car"),
    Page("rank_iteration.md", "Does improving U from the greedy policy's own runs help?",
         chapter="rank iteration"),
    # The bicycle.
    Page("bicycle.md", "Does the paper's bicycle recipe balance, and which variants do on "
         "each model?", chapter="bicycle"),
    Page("bicycle_timestep.md", "How far does a larger physics timestep move the MuJoCo "
         "bicycle?", _B + "bicycle_timestep.py", "bicycle"),
    Page("bicycle_model.md", "How does the MuJoCo bicycle differ from Randløv's "
         "equations?", _B + "bicycle_model.py", "bicycle"),
    # The suite.
    Page("suite.md", "What does DIVA do on dm_control suite tasks?", chapter="suite"),
    Page("reward_cost.md", "What does a decision of the reward planner cost beside "
         "DIVA's?", _B + "reward_cost.py", "suite"),
    Page("planner_cost.md", "What does a planning step cost beside its own rollout?",
         _B + "planner_cost.py", "suite"),
    Page("your_task.md", "How do I run DIVA on a task of my own?", chapter="suite"),
    # Engineering.
    Page("reproduce.md", "How long did the last `diva reproduce` take, per part?",
         "diva reproduce", "engineering"),
    Page("PERFORMANCE.md", "How long does the paper's protocol take on joblib and on Ray, "
         "and where does the time go?", _B + "performance.py", "engineering"),
    Page("physics_floor.md", "How much of the protocol's time is raw physics?",
         _B + "physics_floor.py", "engineering"),
    Page("distributed.md", "How long would the protocol and the suite table take on N "
         "machines?",
         _B + "distributed.py", "engineering"),
    Page("ranker_scaling.md", "How do the exact and fast rankers scale with "
         "constraints?", _B + "ranker_scaling.py", "engineering"),
    Page("recording_cost.md", "What does a rerun recording cost?",
         _B + "recording_cost.py", "engineering"),
    Page("recording.md", "What does each recording show in rerun's viewer?",
         chapter="engineering"),
    Page("kernel_agreement.md", "Do stored runs rerun the same under every BLAS and "
         "numpy kernel?", _B + "kernel_agreement.py", "engineering"),
    Page("bit_identity.md", "Which results are promised bit for bit, and which only to "
         "rounding?", chapter="engineering"),
    Page("reliability.md", "Does every bad input get one line and exit 2 before any "
         "work?", "python tests/bad_inputs.py", "engineering"),
    Page("facts.md", "Which API facts and physics numbers does the code rely on?",
         chapter="engineering"),
)
