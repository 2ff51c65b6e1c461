"""The paper's recipes on the dm_control suite, before the goal recipe became the default:
their results, whether the neutral fall is a Murphy sequence, the bad behaviours compared,
the screen that chose the earlier (pendulum) default, and why cartpole balance and the
point mass missed. Every `diva suite` row is a stored row (`rows.suite_row`); the
reversibility page and the point mass's utility probe are computed afresh.

Seed blocks: the falls recipe was chosen on the pendulum with episode seeds 0-9 (the
selection page reruns that screen; the screens page uses them too); the results and
recipes pages use seeds 100-109, never used while choosing."""

from __future__ import annotations

import dataclasses

import numpy as np

from diva.study.experiments.base import Context, Experiment, Protocol, stored_parts
from diva.study.experiments.rows import row_job, suite_job

SWEEP = "suite-paper"
PAGES = ("suite_results.md", "suite_reversibility.md", "suite_recipes.md",
         "suite_selection.md", "suite_tasks_screens.md")
TASKS = (("pendulum", "swingup"), ("cartpole", "balance"), ("cartpole", "swingup"),
         ("acrobot", "swingup"))
HEADER = ("| command | return (mean ± sd) | reached | held at end | median first step at "
          "goal | run s |\n|---|---|---|---|---|---|\n")
RUN_S = ("*run s*: the row's wall clock (learning and episodes, one worker; the cores were "
         "shared with other rows: not a timing)")
PROBE_VELOCITIES = ((0.05, 0.0), (-0.05, 0.0), (0.0, 0.05), (0.0, -0.05), (0.0, 0.0))
PROBE_POSITIONS = ((0.1, 0.1), (-0.1, -0.1))


def results_configs() -> list:
    """The results page's rows: DIVA and the hand controller per task, and from hanging."""
    from diva.study.suite import paper_config

    configs = [paper_config(domain=d, task=t, method=m, seed=100) for d, t in TASKS
               for m in ("diva", "hand")]
    return configs + [paper_config(method=m, starts="hanging", seed=100)
                      for m in ("diva", "hand")]


def recipes_configs() -> list:
    """The recipes page's rows: random sequences, and the neutral fall alone, per task."""
    from diva.study.suite import paper_config

    return [c for d, t in TASKS for c in (
        paper_config(domain=d, task=t, recipe="random", seed=100),
        paper_config(domain=d, task=t, push_length=0, seed=100))]


def selection_configs() -> list:
    """The pendulum screen that chose the falls recipe's defaults."""
    from diva.study.suite import paper_config

    return ([paper_config(push_length=push, hold=hold, seed=0) for push in (0, 200, 300)
             for hold in (1, 5, 20, 40)]
            + [paper_config(gamma=3.0, seed=0), paper_config(C=100.0, seed=0),
               paper_config(depth=2, hold=10, seed=0)])


def screens_configs() -> list:
    """Cartpole balance's screens on the selection seeds."""
    from diva.study.suite import paper_config

    cart = {"domain": "cartpole", "task": "balance", "seed": 0}
    return ([paper_config(**cart, method="neutral"), paper_config(**cart)]
            + [paper_config(**cart, push_length=0, hold=h, gamma=g)
               for h in (5, 10, 20) for g in (2.0, 5.0, 20.0)]
            + [paper_config(**cart, hold=20, gamma=20.0)]
            + [paper_config(**cart, push_length=0, mss_length=n, hold=20)
               for n in (60, 100, 150, 250)]
            + [paper_config(**cart, recipe="goal", random_mss=n, gamma=g, hold=10)
               for n in (100, 400) for g in (2.0, 8.0)]
            + [paper_config(**cart, push_length=0, hold=20, iterations=2, iteration_runs=n)
               for n in (8, 20)])


def probe_config():
    """The point mass's utility (`diva suite point_mass easy --seed 0`, one episode)."""
    from diva.study.suite import paper_config

    return paper_config(domain="point_mass", task="easy", seed=0, episodes=1)


def tables(protocol: Protocol) -> dict[str, list]:
    """Each table page's configs (the quick protocol: its first row, one episode)."""
    found = {"suite_results.md": results_configs(), "suite_recipes.md": recipes_configs(),
             "suite_selection.md": selection_configs(),
             "suite_tasks_screens.md": screens_configs()}
    if protocol.name == "full":
        return found
    return {page: [dataclasses.replace(configs[0], episodes=1)]
            for page, configs in found.items()}


def probe_job():
    """The stored row of the point mass's utility probe."""
    config = probe_config()
    return row_job("suite", f"{__name__}:utility_probe", config, config.seed,
                   label=(("probe", "point mass velocities"),))


def utility_probe(seed: int, **fields) -> dict:
    """U of the point mass `fields` learned, at `PROBE_POSITIONS` (0.14 m from the target)
    for each of `PROBE_VELOCITIES`: ``{"probe": [[x, y, vx, vy, U], ...]}``."""
    from diva.study.experiments.rows import stored_config
    from diva.study.suite import SuiteConfig, suite_run

    _, artifacts = suite_run(stored_config(SuiteConfig, fields, seed=seed))
    states = np.array([[*p, *v] for v in PROBE_VELOCITIES for p in PROBE_POSITIONS])
    values = artifacts.ranker.decision_function(states)
    return {"steps": 0, "success": True,
            "probe": [[*map(float, s), float(u)] for s, u in zip(states, values, strict=True)]}


def jobs(protocol: Protocol) -> list:
    """Every stored row of the pages."""
    return ([suite_job(c) for configs in tables(protocol).values() for c in configs]
            + [probe_job()])


def table(context: Context, configs: list) -> str:
    """The `HEADER` table of `configs`' stored rows."""
    from diva.study.suite import command_line

    lines = []
    for config, row in zip(configs, context.rows([suite_job(c) for c in configs], SWEEP),
                           strict=True):
        m = row["metrics"]
        first = m["median_first_success"]
        lines.append(f"| `{command_line(config)}` | {m['mean_return']:.0f} ± "
                     f"{m['sd_return']:.0f} | {m['reached']}/{m['episodes']} | "
                     f"{m['held']}/{m['episodes']} | {'—' if first is None else f'{first:g}'} "
                     f"| {m['wall_s']:.0f} |\n")
    return HEADER + "".join(lines)


def _energy(model, data) -> float:
    import mujoco

    mujoco.mj_forward(model, data)
    mujoco.mj_energyPos(model, data)
    mujoco.mj_energyVel(model, data)
    return float(data.energy.sum())


def reversibility_lines() -> list[str]:
    """The reversibility table's rows (computed afresh: three neutral falls)."""
    from diva import tasks
    from diva.actions import action_table
    from diva.hooks import hook
    from diva.mss import murphy_sequences, neutral_action
    from diva.tasks.suite import hanging_state

    lines = []
    for domain, task in (("pendulum", "swingup"), ("cartpole", "balance"),
                         ("acrobot", "swingup")):
        env = tasks.load(domain, task, {"random": 0})
        names, controls = action_table(env)
        model, data = env.physics.model.ptr, env.physics.data.ptr
        (fall,) = murphy_sequences(env, length=1000, behaviour=neutral_action(names, controls),
                                   start="near_target", seed=0)
        set_state = hook(env.task, "set_state")
        energies = []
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
        lines.append(f"| {domain}/{task} | {damping} | {first - rest:.3f} | {last - rest:.3f} "
                     f"| {(first - last) / (first - rest):.1%} | {'yes' if back else 'no'} |\n")
    return lines


def render_pages(context: Context) -> dict[str, str]:
    """The table pages from the stored rows."""
    found = tables(context.protocol)
    made = context.made_by(EXPERIMENT.name) + " from its stored rows"
    episodes = found["suite_results.md"][0].episodes
    probe = context.rows([probe_job()], SWEEP)[0]["metrics"]["probe"]
    return {
        "suite_results.md": (
            "# DIVA on the dm_control suite: results\n\n" + made + f". {episodes} episodes "
            "per row (seeds from 100), from the suite's own starts (`initialize_episode`) "
            "unless the command says `--starts hanging` (straight down at rest). Return: the "
            "suite's own episode return (sum of its rewards over its 1,000 control steps). "
            "Reached / held: the goal region (where the task's sparse reward is 1) entered "
            "at some step / occupied at the last step. `--method hand`: energy pumping, "
            f"then a discrete LQR near the target, on the same three actions; {RUN_S}.\n\n"
            + table(context, found["suite_results.md"])),
        "suite_recipes.md": (
            "# DIVA on the dm_control suite: the bad behaviours compared\n\n" + made
            + ". Seeds from 100, as in `suite_results.md` (which has the falls recipe "
            "with pushes). `--recipe random`: 20 sequences of random actions from uniform "
            "random states (the paper's bicycle behaviour); `--push-length 0`: the neutral "
            f"fall alone (the paper's hill-car behaviour); {RUN_S}.\n\n"
            + table(context, found["suite_recipes.md"])),
        "suite_selection.md": (
            "# How the earlier suite default was chosen (pendulum, selection seeds 0-9)\n\n"
            + made + ". The screen that chose the falls recipe's defaults (push 300, hold "
            "20, γ 2, C 10, depth 1) on the pendulum swing-up, episode seeds 0-9, not used "
            f"for any reported result; {RUN_S}.\n\n"
            + table(context, found["suite_selection.md"])),
        "suite_tasks_screens.md": (
            "# Why the suite's cartpole balance and point mass missed: screens\n\n" + made
            + ". Selection seeds 0-9 only (episodes 0-9 of each command), with the falls "
            f"recipe of the time; {RUN_S}.\n\n## Cartpole balance\n\n"
            + table(context, found["suite_tasks_screens.md"])
            + "\n## The point mass's learned utility (`diva suite point_mass easy --recipe "
            "falls ... --seed 0`)\n\nU at two positions 0.14 m from the target, for "
            "velocities toward and away from it (the target is at the origin):\n\n"
            "| state (x, y, vx, vy) | U |\n|---|---|\n"
            + "".join(f"| {tuple(p[:4])} | {p[4]:.2f} |\n" for p in probe)),
    }


def reversibility_page(context: Context) -> list[str]:
    """Writes whether the neutral fall from near the target keeps its energy (afresh)."""
    return context.write("suite_reversibility.md", "# Is the neutral fall a Murphy sequence?\n\n"
            + context.made_by(EXPERIMENT.name) + ", computed afresh. The neutral fall from "
            "near the target (seed 0, noise 0.01): the total mechanical energy (MuJoCo's "
            "`mj_energyPos + mj_energyVel`) above that of hanging straight down at rest, at "
            "its first and last state, and whether the pole comes back within 8° of upright "
            "after first passing horizontal. Where the energy is kept, the fall is "
            "time-reversible: its late states are as good as its early ones, and ranking "
            "them earlier > later teaches the wrong order (as the paper says of the "
            "frictionless car).\n\n| task | damping in the model | energy above hanging at "
            "rest, at start (J) | after 1,000 steps (J) | lost | back within 8° of upright "
            "after falling |\n|---|---|---|---|---|---|\n" + "".join(reversibility_lines()))


_parts = stored_parts("suite paper recipes", "suite paper pages", SWEEP, jobs, render_pages,
                      (("suite reversibility", reversibility_page),))
EXPERIMENT = Experiment(
    "suite-paper", "suite", "What did the paper's recipes do on the suite, before the goal "
    "recipe?", PAGES, _parts, jobs,
    ("The earlier suite recipes' results on pendulum, cartpole and acrobot",
     "Is the neutral fall a Murphy sequence on the suite's tasks?",
     "Which bad behaviour makes the best MSS on the suite?",
     "How was the earlier (pendulum) suite default chosen?",
     "Why did cartpole balance and the point mass miss under the earlier default?"))
