"""DIVA on dm_control.suite tasks: results, reversibility of the neutral fall, recipes,
and how the default was chosen.

    python benchmarks/suite_study.py results       > docs/suite_results.md
    python benchmarks/suite_study.py reversibility > docs/suite_reversibility.md
    python benchmarks/suite_study.py recipes       > docs/suite_recipes.md
    python benchmarks/suite_study.py selection     > docs/suite_selection.md
    python benchmarks/suite_study.py screens       > docs/suite_tasks_screens.md

Seed blocks: the falls recipe (the default before the goal recipe) was chosen on the
pendulum with episode seeds 0-9 (the `selection` part reruns that screen); `results` and
`recipes` use seeds 100-109, never used while choosing. Each row names the `diva suite`
command that reproduces it.
"""

import argparse
import platform
import sys
import time

import numpy as np
from joblib import Parallel, delayed

from diva import tasks
from diva.actions import action_table
from diva.hooks import hook
from diva.mss import murphy_sequences, neutral_action
from diva.study.suite import (
    SuiteConfig,
    command_line,
    paper_config,
    suite_run,
)
from diva.tasks.suite import hanging_state

SUITE_TASKS = (("pendulum", "swingup"), ("cartpole", "balance"), ("cartpole", "swingup"),
               ("acrobot", "swingup"))
HEADER = ("| command | return (mean ± sd) | reached | held at end | median first step at "
          "goal | wall s |\n|---|---|---|---|---|---|\n")


def _run(config: SuiteConfig) -> tuple[SuiteConfig, dict, float]:
    start = time.perf_counter()
    result, _ = suite_run(config)
    return config, result, time.perf_counter() - start


def _rows(configs: list[SuiteConfig]) -> str:
    done = Parallel(n_jobs=-1)(delayed(_run)(c) for c in configs)
    lines = []
    for config, result, wall in done:
        s = result["summary"]
        first = "—" if s["median_first_success"] is None else f"{s['median_first_success']:g}"
        lines.append(f"| `{command_line(config)}` | "
                     f"{s['mean_return']:.0f} ± {s['sd_return']:.0f} | "
                     f"{s['reached']}/{s['episodes']} | {s['held']}/{s['episodes']} | "
                     f"{first} | {wall:.0f} |")
    return HEADER + "\n".join(lines) + "\n"


def results() -> str:
    configs = []
    for domain, task in SUITE_TASKS:
        for method in ("diva", "hand"):
            configs.append(paper_config(domain=domain, task=task, method=method, seed=100))
    for method in ("diva", "hand"):
        configs.append(paper_config(method=method, starts="hanging", seed=100))
    return ("# DIVA on the dm_control suite: results\n\n"
            "Made by `python benchmarks/suite_study.py results`. Ten episodes per row (seeds "
            "100-109), from the suite's own starts (`initialize_episode`) unless the command "
            "says `--starts hanging` (straight down at rest). Return: the suite's own episode "
            "return (sum of its rewards over its 1,000 control steps). Reached / held: the "
            "goal region (where the task's sparse reward is 1) entered at some step / occupied "
            "at the last step. `--method hand`: energy pumping, then a discrete LQR near the "
            "target, on the same three actions.\n\n" + _rows(configs) + _machine())


def _energy(model, data) -> float:
    import mujoco

    mujoco.mj_forward(model, data)
    mujoco.mj_energyPos(model, data)
    mujoco.mj_energyVel(model, data)
    return float(data.energy.sum())


def reversibility() -> str:
    lines = ["| task | damping in the model | energy above hanging at rest, at start (J) | "
             "after 1,000 steps (J) | lost | back within 8° of upright after falling |",
             "|---|---|---|---|---|---|"]
    for domain, task in (("pendulum", "swingup"), ("cartpole", "balance"),
                         ("acrobot", "swingup")):
        env = tasks.load(domain, task, {"random": 0})
        names, controls = action_table(env)
        model, data = env.physics.model.ptr, env.physics.data.ptr
        energies = []

        (fall,) = murphy_sequences(env, length=1000, behaviour=neutral_action(names, controls),
                                   start="near_target", seed=0)
        set_state = hook(env.task, "set_state")
        for state in (hanging_state(domain), fall[0], fall[-1]):
            with env.physics.reset_context():
                set_state(env.physics, state)
            energies.append(_energy(model, data))
        n = len(fall[0]) // 2
        angles = np.abs(fall[:, 1:n] if domain == "cartpole" else fall[:, :n]).max(axis=1)
        fell = np.flatnonzero(angles > np.pi / 2)
        back = bool(len(fell) and np.any(angles[fell[0]:] < np.deg2rad(8)))
        damping = ", ".join(f"{v:g}" for v in env.physics.model.dof_damping)
        rest, first, last = energies
        lines.append(f"| {domain}/{task} | {damping} | {first - rest:.3f} | {last - rest:.3f} | "
                     f"{(first - last) / (first - rest):.1%} | {'yes' if back else 'no'} |")
    return ("# Is the neutral fall a Murphy sequence?\n\n"
            "Made by `python benchmarks/suite_study.py reversibility`. The neutral fall from "
            "near the target (seed 0, noise 0.01): the total mechanical energy (MuJoCo's "
            "`mj_energyPos + mj_energyVel`) above that of hanging straight down at rest, "
            "at its first and last state, and whether the pole comes back within 8° of "
            "upright after first passing horizontal. Where the energy is kept, the fall is "
            "time-reversible: its late states are as good as its early ones, and ranking "
            "them earlier > later teaches the wrong order (as the paper says of the "
            "frictionless car).\n\n"
            + "\n".join(lines) + "\n")


def recipes() -> str:
    configs = []
    for domain, task in SUITE_TASKS:
        configs.append(paper_config(domain=domain, task=task, recipe="random", seed=100))
        configs.append(paper_config(domain=domain, task=task, push_length=0, seed=100))
    return ("# DIVA on the dm_control suite: the bad behaviours compared\n\n"
            "Made by `python benchmarks/suite_study.py recipes`. Seeds 100-109, as in "
            "`docs/suite_results.md` (which has the default, `--recipe falls` with pushes). "
            "`--recipe random`: 20 sequences of random actions from uniform random states "
            "(the paper's bicycle behaviour); `--push-length 0`: the neutral fall alone (the "
            "paper's hill-car behaviour).\n\n" + _rows(configs) + _machine())


def selection() -> str:
    configs = []
    for push in (0, 200, 300):
        for hold in (1, 5, 20, 40):
            configs.append(paper_config(push_length=push, hold=hold, seed=0))
    configs += [paper_config(gamma=3.0, seed=0), paper_config(C=100.0, seed=0),
                paper_config(depth=2, hold=10, seed=0)]
    return ("# How the suite default was chosen (pendulum, selection seeds 0-9)\n\n"
            "Made by `python benchmarks/suite_study.py selection`. The screen that chose "
            "`SuiteConfig`'s defaults (push 300, hold 20, γ 2, C 10, depth 1) on the "
            "pendulum swing-up, episode seeds 0-9 — not used for any reported result.\n\n"
            + _rows(configs) + _machine())


def screens() -> str:
    """Why cartpole balance and point_mass miss: screens on selection seeds 0-9 and the
    learned point-mass utility's velocity preference."""
    cart = {"domain": "cartpole", "task": "balance", "seed": 0}
    configs = [paper_config(**cart, method="neutral"), paper_config(**cart)]
    configs += [paper_config(**cart, push_length=0, hold=h, gamma=g)
                for h in (5, 10, 20) for g in (2.0, 5.0, 20.0)]
    configs += [paper_config(**cart, hold=20, gamma=20.0)]
    configs += [paper_config(**cart, push_length=0, mss_length=n, hold=20)
                for n in (60, 100, 150, 250)]
    configs += [paper_config(**cart, recipe="goal", random_mss=n, gamma=g, hold=10)
                for n in (100, 400) for g in (2.0, 8.0)]
    configs += [paper_config(**cart, push_length=0, hold=20, iterations=2, iteration_runs=n)
                for n in (8, 20)]
    _, artifacts = suite_run(paper_config(domain="point_mass", task="easy", seed=0,
                                         episodes=1))
    utility = artifacts.ranker.decision_function
    probe = ["| state (x, y, vx, vy) | U |", "|---|---|"]
    for v in ((0.05, 0.0), (-0.05, 0.0), (0.0, 0.05), (0.0, -0.05), (0.0, 0.0)):
        for position in ((0.1, 0.1), (-0.1, -0.1)):
            state = np.array([[*position, *v]])
            probe.append(f"| {tuple(float(c) for c in state[0])} | {utility(state)[0]:.2f} |")
    return ("# Why the suite's cartpole balance and point mass miss: screens\n\n"
            "Made by `python benchmarks/suite_study.py screens`. Selection seeds 0-9 only "
            "(episodes 0-9 of each command; the reported table, `docs/suite_tasks.md`, "
            "uses 100-109).\n\n## Cartpole balance\n\n" + _rows(configs)
            + "\n## The point mass's learned utility (`diva suite point_mass easy --seed 0`)"
            "\n\nU at two positions 0.14 m from the target, for velocities toward and away "
            "from it (the target is at the origin):\n\n" + "\n".join(probe) + "\n"
            + _machine())


def _machine() -> str:
    return f"\nMachine: {platform.machine()}, Python {platform.python_version()}.\n"


# The any-task table of the falls recipe became the "before" column of
# docs/suite_tasks.md, made by benchmarks/suite_default.py (its `table` is no part here).
PARTS = {"results": results, "reversibility": reversibility, "recipes": recipes,
         "selection": selection, "screens": screens}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("part", choices=sorted(PARTS))
    args = parser.parse_args()
    sys.stdout.write(PARTS[args.part]())


if __name__ == "__main__":
    main()
