"""The paper's study and what goes beyond it, built on the method in `diva`.

- `hill_car`: the mountain-car experiment (one MSS from the goal, model-based or
  model-free DIVA, seeded valley starts);
- `bicycle`: rider-and-bicycle balancing on the MuJoCo model or Randløv's equations;
- `sweep` and `report`: the resumable friction sweep (Fig. 2) and its tables;
- `fig1`: the hill-car fields and policies (Fig. 1);
- `oracle`: the hill car's optimum by value iteration.

The method never imports this package; the CLI (`diva.cli`) is built on it.
"""

METHODS = ("diva", "diva-mf")  # model-based look-ahead, model-free Qutility
