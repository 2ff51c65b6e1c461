"""The suite default on ten dm_control suite tasks beside its yardsticks (the reward
planner, random, neutral, the hand controller and the earlier falls recipe), and the reward
planner at horizons of 10 to 80 control steps beside DIVA: every `diva suite` row a stored
row (`rows.suite_row`; the D-REX page's rows where a config is one of its). The table
learns at seed 100 and runs episode seeds 100-109, never used while choosing."""

from __future__ import annotations

import dataclasses

from diva.study.experiments.base import Context, Experiment, Protocol, stored_parts
from diva.study.experiments.rows import suite_job

SWEEP = "suite-tasks"
PAGES = ("suite_tasks.md", "suite_horizons.md")
SEED = 100
TASKS = (("pendulum", "swingup"), ("cartpole", "balance"), ("cartpole", "balance_sparse"),
         ("cartpole", "swingup"), ("cartpole", "swingup_sparse"), ("acrobot", "swingup"),
         ("point_mass", "easy"), ("reacher", "easy"), ("walker", "stand"),
         ("hopper", "stand"))
EXPENSIVE = {("walker", "stand"), ("hopper", "stand")}  # 6 and 4 actuators
# The goals per task (return over the suite's 1,000 steps), set before the default was.
GOALS = {("pendulum", "swingup"): 850, ("cartpole", "balance"): 950,
         ("cartpole", "balance_sparse"): 950, ("cartpole", "swingup"): 750,
         ("cartpole", "swingup_sparse"): 600, ("acrobot", "swingup"): 100,
         ("point_mass", "easy"): 850, ("reacher", "easy"): 850, ("walker", "stand"): 850,
         ("hopper", "stand"): 400}
HORIZON_TASKS = (("cartpole", "balance"), ("cartpole", "swingup"), ("reacher", "easy"),
                 ("walker", "stand"))
REWARD_HORIZONS, DIVA_HORIZONS = (10, 20, 40, 80), (10, 20)


@dataclasses.dataclass(frozen=True)
class Sizes:
    """How much of the pages a protocol runs."""

    tasks: tuple[tuple[str, str], ...]
    horizon_tasks: tuple[tuple[str, str], ...]
    reward_horizons: tuple[int, ...]
    episodes: int | None  # None: each config's own (10; 3 in the horizons' walker rows)


FULL = Sizes(TASKS, HORIZON_TASKS, REWARD_HORIZONS, None)
QUICK = Sizes(TASKS[1:2], HORIZON_TASKS[:1], (10,), 1)


def sizes(protocol: Protocol) -> Sizes:
    """The pages' sizes under `protocol`."""
    return FULL if protocol.name == "full" else QUICK


def _sized(size: Sizes, config):
    return config if size.episodes is None else dataclasses.replace(config,
                                                                    episodes=size.episodes)


def table_configs(size: Sizes) -> dict[tuple, object]:
    """(domain, task, column) -> config of each table cell: DIVA, the reward planner,
    random, neutral, the hand controller (pendulum, cartpole, acrobot) and the falls recipe
    (not on walker and hopper: 3^6 and 3^4 held look-ahead leaves)."""
    from diva.study.suite import HAND_DOMAINS, paper_config, recipe_config

    found = {}
    for domain, task in size.tasks:
        common = {"domain": domain, "task": task, "seed": SEED}
        for method in ("diva", "reward", "random", "neutral") + (
                ("hand",) if domain in HAND_DOMAINS else ()):
            found[(domain, task, method)] = _sized(size, recipe_config(**common,
                                                                       method=method))
        if (domain, task) not in EXPENSIVE:
            found[(domain, task, "falls")] = _sized(size, paper_config(**common))
    return found


def default_horizon(task) -> int:
    """The horizon DIVA plans over on `task` by default (declared or `SuiteConfig`'s)."""
    from diva.study.suite import recipe_config

    return recipe_config(domain=task[0], task=task[1]).horizon


def horizon_rows(size: Sizes) -> list[tuple[tuple[str, str], str, int]]:
    """(task, method, horizon) of each horizon row: DIVA at 10, 20 and its default
    horizon, the reward planner at each of the reward horizons."""
    return [(task, method, h) for task in size.horizon_tasks
            for method, hs in (("diva", sorted({*DIVA_HORIZONS, default_horizon(task)})),
                               ("reward", size.reward_horizons))
            for h in hs]


def horizon_config(size: Sizes, task, method: str, horizon: int):
    """A horizon row's config: 4 knots at every horizon, whatever a task declares (the page
    compares horizons); the walker's episodes cost ten times the others', 3 of them."""
    from diva.study.suite import recipe_config

    domain, name = task
    return _sized(size, recipe_config(domain=domain, task=name, seed=SEED, method=method,
                                      horizon=horizon, knots=4,
                                      episodes=3 if task in EXPENSIVE else 10))


def jobs(protocol: Protocol) -> list:
    """Every stored row of the pages."""
    size = sizes(protocol)
    return ([suite_job(c) for c in table_configs(size).values()]
            + [suite_job(horizon_config(size, *row)) for row in horizon_rows(size)])


def _metrics(context: Context, configs: list) -> list[dict]:
    return [row["metrics"] for row in context.rows([suite_job(c) for c in configs], SWEEP)]


def _return(m: dict | None) -> str:
    return "—" if m is None else f"{m['mean_return']:.0f}"


def table_page(context: Context) -> str:
    """The any-task table from the stored rows."""
    from diva.study.suite import command_line

    size = sizes(context.protocol)
    configs = table_configs(size)
    done = dict(zip(configs, _metrics(context, list(configs.values())), strict=True))
    rows = horizon_rows(size)
    best: dict = {}  # the horizon study's best reward planner per task
    for (task, method, h), m in zip(rows, _metrics(context, [horizon_config(size, *r)
                                                             for r in rows]), strict=True):
        if method == "reward" and m["mean_return"] > best.get(task, (-1.0, 0))[0]:
            best[task] = (m["mean_return"], h)
    lines, missed, half, near_best = [], [], [], []
    met = beat = 0
    for domain, task in size.tasks:
        diva, reward = done[(domain, task, "diva")], done[(domain, task, "reward")]
        mean, goal = diva["mean_return"], GOALS[(domain, task)]
        worst, ratio = min(diva["returns"]), reward["mean_return"]
        met += mean >= goal
        beat += mean >= ratio
        top = best.get((domain, task))
        if top is not None and top[0] >= 500:
            near_best.append(f"{domain}/{task} {mean / top[0]:.2f}")
        if worst < goal / 2:
            half.append(f"{domain}/{task} ({worst:.0f})")
        if mean < goal:
            missed.append(f"- {domain}/{task}: {mean:.0f} against {goal}; reached "
                          f"{diva['reached']}, held {diva['held']} of {diva['episodes']}.")
        per_episode = ", ".join(f"{m['evaluate_s'] / m['episodes']:.1f}" for m in (diva, reward))
        lines.append(
            f"| {domain}/{task} | {mean:.0f} ± {diva['sd_return']:.0f} | {worst:.0f} | "
            f"{diva['reached']}/{diva['held']} of {diva['episodes']} | {ratio:.0f} | "
            f"{f'{mean / ratio:.2f}' if ratio > 0 else '—'} | "
            + ("— | —" if top is None else f"{top[0]:.0f} ({top[1]}) | {mean / top[0]:.2f}")
            + f" | {_return(done.get((domain, task, 'random')))} | "
            f"{_return(done.get((domain, task, 'neutral')))} | "
            f"{_return(done.get((domain, task, 'hand')))} | "
            f"{_return(done.get((domain, task, 'falls')))} | {goal} | {per_episode} | "
            f"{diva['transitions']:,} |\n")
    n = len(size.tasks)
    return (
        "# DIVA on any dm_control suite task, beside its yardsticks\n\n"
        f"{context.made_by(EXPERIMENT.name)} from its stored rows. DIVA is `diva suite "
        f"DOMAIN TASK --seed {SEED}` with no recipe or planner flags: the default "
        "(`SuiteConfig`, chosen on selection seeds in `suite_default.md`) — 100 sequences "
        "of 40 random actions from goal states and 10 zero-control falls from goal states, "
        "each run to its length; RankSVM γ 2, C 10 on 3,000 pairs, mirrored where the task "
        "has a symmetry; predictive sampling of 32 plans of 20 control steps (4 knots), "
        "scored by U at the plan's end; on top of it the settings declared per task in "
        "`diva.tasks.suite.DECLARED` (listed in `suite_default.md`; the rows' commands "
        "below are all without flags). The yardsticks run on the same physics and starts: "
        "the *reward planner* is the same sampling planner scoring each plan by the task's "
        "reward summed over the same steps instead of by U; *random* draws from the "
        "3-per-actuator action table, *neutral* is the all-zero control, *hand* the energy "
        "pump + LQR (pendulum, cartpole, acrobot). *Before*: the previous default, "
        "`--recipe falls` (the neutral fall and every other action held, greedy look-ahead "
        "holding each action 20 steps); not run on walker and hopper, whose 3^6 and 3^4 "
        "action tables make that look-ahead 729 and 81 leaves of 20 steps a decision. "
        f"Episode seeds from {SEED}; return = the suite's own episode return. Reached / "
        "held: the goal region entered at some step / occupied at the last step. "
        "Transitions: the MSS's control steps. Seconds per episode: the episodes' wall "
        "time, two rows at a time on two cores (other jobs may share them): compare DIVA "
        "and the reward planner within a row, not across tasks. The reward planner's "
        "horizon is the one DIVA plans over; at other horizons: `suite_horizons.md`, whose "
        "best reward planner (4 knots; the walker over 3 episodes) is a column here for "
        "its tasks. Why the missed goals miss, as measured: `suite.md`.\n\n"
        "| task | DIVA return (mean ± sd) | worst episode | reached / held | reward planner, "
        "same horizon | DIVA ÷ reward planner | best reward planner of the horizon study "
        "(horizon) | DIVA ÷ best | random | neutral | hand | before: `--recipe falls` | "
        "goal | s per episode (DIVA, reward) | transitions DIVA used |\n"
        + "|---" * 15 + "|\n" + "".join(lines)
        + f"\nGoals met: {met} of {n}; DIVA at or above the same-horizon reward planner: "
        f"{beat} of {n}. DIVA ÷ the horizon study's best reward planner, where that one "
        f"reaches 500 (goal 0.9): {', '.join(near_best) or 'none'}. Worst episode below "
        f"half its goal: {', '.join(half) or 'none'}.\n\n"
        + ("## The missed goals\n\n" + "\n".join(missed) + "\n\n" if missed else "")
        + "The rows' commands:\n\n"
        + "".join(f"- `{command_line(c)}`\n" for c in configs.values()))


def horizons_page(context: Context) -> str:
    """The horizon study from the stored rows."""
    from diva import tasks
    from diva.study.suite import command_line

    size = sizes(context.protocol)
    rows = horizon_rows(size)
    configs = [horizon_config(size, *row) for row in rows]
    found = _metrics(context, configs)
    dts = {task: float(tasks.load(*task).control_timestep()) for task in size.horizon_tasks}
    lines = []
    for (task, method, h), config, m in zip(rows, configs, found, strict=True):
        planner = ("DIVA (U at the plan's end)" if method == "diva"
                   else "reward summed along the plan")
        lines.append(f"| {task[0]}/{task[1]} | {planner} | {h} | {h * dts[task]:.2f} | "
                     f"{m['mean_return']:.0f} ± {m['sd_return']:.0f} | "
                     f"{m['control_steps'] / m['evaluate_s']:.0f} | "
                     f"`{command_line(config)}` |\n")
    summary = []
    for task in size.horizon_tasks:
        mine = {(method, h): m["mean_return"]
                for (t, method, h), m in zip(rows, found, strict=True) if t == task}
        diva = max((v, h) for (method, h), v in mine.items() if method == "diva")
        reward = max((v, h) for (method, h), v in mine.items() if method == "reward")
        match = [h for (method, h), v in sorted(mine.items())
                 if method == "reward" and v >= diva[0]]
        summary.append(f"| {task[0]}/{task[1]} | {diva[0]:.0f} ({diva[1]}) | {reward[0]:.0f} "
                       f"({reward[1]}) | {diva[0] / reward[0]:.2f} | "
                       f"{match[0] if match else f'none up to {max(size.reward_horizons)}'} |\n")
    return ("# How far ahead must the task's own reward plan to match DIVA's utility?\n\n"
            f"{context.made_by(EXPERIMENT.name)} from its stored rows. The same sampling "
            "planner (32 plans, 4 knots) scored two ways: DIVA's utility at the plan's end "
            f"(learned once per task with the default recipe, seed {SEED}; at 10 and 20 "
            "steps and at the task's default horizon), or the task's reward summed over "
            "every step of the plan (the reward planner), at several horizons. Episode seeds "
            f"from {SEED} (walker: 3 episodes). Decisions per second: control steps run ÷ "
            "the episodes' wall time (two rows at a time on two cores).\n\n"
            "| task | DIVA's best (horizon) | reward planner's best (horizon) | DIVA ÷ best "
            "reward planner | shortest reward horizon at or above DIVA's best |\n"
            "|---|---|---|---|---|\n" + "".join(summary) + "\n"
            "| task | planner | horizon (control steps) | horizon (s) | return (mean ± sd) | "
            "decisions per second | command |\n|---|---|---|---|---|---|---|\n"
            + "".join(lines))


def render_pages(context: Context) -> dict[str, str]:
    """The two pages' text from the stored rows."""
    return {"suite_tasks.md": table_page(context), "suite_horizons.md": horizons_page(context)}


_parts = stored_parts("suite tasks", "suite tasks pages", SWEEP, jobs, render_pages)
EXPERIMENT = Experiment(
    "suite-tasks", "suite", "How does the suite default score on ten suite tasks, beside its "
    "yardsticks?", PAGES, _parts, jobs,
    ("How does the suite default score on ten suite tasks, beside its yardsticks?",
     "How far ahead must the task's own reward plan to match DIVA's utility?"))
