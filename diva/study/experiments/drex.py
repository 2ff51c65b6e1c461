"""DIVA beside D-REX (`diva.baselines.drex`): the same physics, actions, starts and
planners, D-REX learning its reward from a demonstrator's noisy clone where DIVA learns
U from bad behaviour alone; the demonstrator, the reward planner and random actions
beside them. One stored row per hill-car friction and method, per bicycle run, per suite
task and method; D-REX's settings chosen on the hill car's selection seeds."""

from __future__ import annotations

import dataclasses
import statistics

from diva.baselines.drex import NOISE_SCHEDULE
from diva.study.experiments.base import Context, Experiment, Protocol, stored_parts
from diva.study.experiments.rows import bicycle_job, row_job, suite_job
from diva.study.runs.jobs import StoredJob

SWEEP = "drex"
PAGE = "drex.md"
# D-REX as the paper runs it (the noise in the demonstrator's clone) and its named variant
# (the noise in the demonstrator itself: no cloning error).
METHODS = ("diva", "drex", "drex-demonstrator", "hand", "reward", "random")
NAMES = {"diva": "DIVA", "drex": "D-REX", "drex-demonstrator": "D-REX, demonstrator's noise",
         "hand": "demonstrator", "reward": "reward planner", "random": "random"}
FRICTIONS = (0.005, 0.01, 0.015, 0.02)
SUITE_TASKS = (("pendulum", "swingup"), ("cartpole", "balance"),
               ("cartpole", "balance_sparse"), ("cartpole", "swingup"),
               ("cartpole", "swingup_sparse"), ("acrobot", "swingup"),
               ("point_mass", "easy"), ("reacher", "easy"), ("walker", "stand"),
               ("hopper", "stand"))
HILL_CAR_SEED, BICYCLE_SEED, SUITE_SEED = 0, 1000, 100  # the tables' seed blocks
# The D-REX settings screened on selection seeds, apart from every table's: the policy
# the noise goes into and the snippet length on the hill car (episodes 500-519; at depth
# 1, hold 1 the reward at the plan's end is its sum), the plan score on two suite
# swing-ups (episodes 200-202).
SELECTION_SEED, SUITE_SELECTION_SEED = 500, 200
SELECTION = tuple((policy, snippet) for policy in ("cloned", "demonstrator")
                  for snippet in (50, 20))
SUITE_SELECTION = (("pendulum", "swingup"), ("cartpole", "swingup"))
SCORES = {"end": "at the plan's end", "sum": "summed along the plan"}


@dataclasses.dataclass(frozen=True)
class Sizes:
    """How much of the comparison a protocol runs."""

    frictions: tuple[float, ...]
    hill_car_episodes: int
    bicycle_runs: int
    bicycle_steps: int
    suite_tasks: tuple[tuple[str, str], ...]
    suite_episodes: int
    drex: tuple[tuple[str, object], ...] = ()  # D-REX's data sizes, where not the default
    selection: bool = True


FULL = Sizes(FRICTIONS, 20, 20, 30000, SUITE_TASKS, 10)
QUICK = Sizes((0.01,), 2, 1, 200, SUITE_TASKS[:1], 1,
              (("drex_demos", 1), ("drex_rollouts", 1)), selection=False)


def sizes(protocol: Protocol) -> Sizes:
    """The comparison's sizes under `protocol`."""
    return FULL if protocol.name == "full" else QUICK


# -- the runs (each a stored row, keyed by its whole configuration: `row_job`) ----------

def suite_methods(domain: str) -> tuple[str, ...]:
    """The methods of a suite task's row: without a hand controller the demonstrator is
    the reward planner, its own column, and D-REX runs on its clone only (noise in the
    planner itself would make each of its 25 rollouts a planned episode)."""
    from diva.study.suite import HAND_DOMAINS

    return METHODS if domain in HAND_DOMAINS else tuple(
        m for m in METHODS if m not in ("hand", "drex-demonstrator"))


def _method(size: Sizes, method: str) -> dict:
    """The config fields of a table's method (D-REX's variant is method 'drex')."""
    if not method.startswith("drex"):
        return {"method": method}
    variant = {"drex_policy": "demonstrator"} if method == "drex-demonstrator" else {}
    return {"method": "drex", **dict(size.drex), **variant}


def hill_car_config(size: Sizes, friction: float, method: str, **changes):
    """The hill-car config of a table's cell (`changes`: the screen's settings)."""
    from diva.study.hill_car import HillCarConfig

    return HillCarConfig(**{"friction": friction, **_method(size, method),
                            "episodes": size.hill_car_episodes, "seed": HILL_CAR_SEED,
                            **changes})


def bicycle_config(size: Sizes, method: str):
    """The MuJoCo bicycle config of a table's row: the MuJoCo default with `method`."""
    from diva.study.bicycle import default_variant

    return default_variant("mujoco", steps=size.bicycle_steps, **_method(size, method))


def suite_config(size: Sizes, domain: str, task: str, method: str):
    """The suite config of a table's cell: `diva suite DOMAIN TASK` with `method`."""
    from diva.study.suite import recipe_config

    return recipe_config("goal", domain=domain, task=task, episodes=size.suite_episodes,
                         seed=SUITE_SEED, **_method(size, method))


def hill_car_jobs(size: Sizes) -> list[StoredJob]:
    """One stored row per friction and method."""
    return [row_job("hill_car/reach_top", "hill_car_row", hill_car_config(size, f, m),
                    HILL_CAR_SEED) for f in size.frictions for m in METHODS]


def bicycle_jobs(size: Sizes) -> list[StoredJob]:
    """One stored row per method and run (seed)."""
    return [bicycle_job(bicycle_config(size, m), BICYCLE_SEED + k)
            for m in METHODS for k in range(size.bicycle_runs)]


def suite_jobs(size: Sizes) -> list[StoredJob]:
    """One stored row per suite task and method."""
    return [suite_job(suite_config(size, d, t, m))  # seed SUITE_SEED, the config's own
            for d, t in size.suite_tasks for m in suite_methods(d)]


def selection_configs(size: Sizes) -> tuple[list, list]:
    """The screen's configs on selection seeds: each policy and snippet length at
    frictions 0.01 and 0.02; each plan score on the suite's swing-ups."""
    from diva.study.suite import recipe_config

    if not size.selection:
        return [], []
    hill_car = [hill_car_config(size, f, "drex", seed=SELECTION_SEED, drex_policy=policy,
                                drex_snippet=snippet)
                for f in (0.01, 0.02) for policy, snippet in SELECTION]
    suite = [recipe_config("goal", domain=d, task=t, method="drex", episodes=3,
                           seed=SUITE_SELECTION_SEED, drex_score=score)
             for d, t in SUITE_SELECTION for score in ("end", "sum")]
    return hill_car, suite


def selection_jobs(size: Sizes) -> list[StoredJob]:
    """The screen's stored rows (none under the quick protocol)."""
    hill_car, suite = selection_configs(size)
    return ([row_job("hill_car/reach_top", "hill_car_row", c, SELECTION_SEED)
             for c in hill_car]
            + [suite_job(c) for c in suite])  # seed SUITE_SELECTION_SEED, the config's own


def jobs(protocol: Protocol) -> list[StoredJob]:
    """Every stored row of the comparison under `protocol`."""
    size = sizes(protocol)
    return selection_jobs(size) + hill_car_jobs(size) + bicycle_jobs(size) + suite_jobs(size)


# -- the page ------------------------------------------------------------------------------

def _rows(context: Context, jobs_: list) -> list[dict]:
    return [row["metrics"] for row in context.rows(jobs_, SWEEP)]


def _hill_car_cell(m: dict) -> str:
    median = "—" if m["median_steps"] is None else f"{m['median_steps']:g}"
    return f"{m['reached']}/{m['episodes']}, {median}"


def _hill_car_merit(m: dict) -> tuple:
    return (m["reached"], -(m["median_steps"] or 0))  # more goals, then fewer steps


def _commands(configs_and_commands) -> str:
    return "".join(f"- `{text}`\n" for text in configs_and_commands)


def _table_head(first: str) -> str:
    """The head of a table with one column per method and the two transition counts."""
    return (f"| {first} | " + " | ".join(NAMES[m] for m in METHODS)
            + " | transitions DIVA | transitions D-REX |\n|---|"
            + "---|" * (len(METHODS) + 2) + "\n")


def _hill_car_command(config) -> str:
    from diva.study import command_line
    from diva.study.hill_car import HillCarConfig

    return command_line("hill-car", config, HillCarConfig())


def render(context: Context) -> str:
    """The page from the stored rows."""
    from diva.study import bicycle as bicycle_study
    from diva.study import suite as suite_study
    from diva.study.hill_car import HillCarConfig

    size = sizes(context.protocol)
    tasks, wins, transitions_ok = [], [], []  # per task: (name, DIVA >= D-REX, fewer data)
    wins_both = []  # DIVA at or above both D-REX variants
    above, above_variant = [], []  # where D-REX (its variant) beats the demonstrator
    ahead = {}  # where D-REX is ahead of DIVA: what its numbers were

    def compare(name, merit, rows, transitions):
        tasks.append(name)
        variant = rows.get("drex-demonstrator")
        wins.append(merit(rows["diva"]) >= merit(rows["drex"]))
        wins_both.append(wins[-1] and (variant is None or merit(rows["diva"]) >= merit(variant)))
        transitions_ok.append(transitions["diva"] <= transitions["drex"])
        if merit(rows["drex"]) > merit(rows["hand"]):
            above.append(name)
        if variant is not None and merit(variant) > merit(rows["hand"]):
            above_variant.append(name)

    # The screen.
    hill_sel, suite_sel = selection_configs(size)
    sel_rows = _rows(context, selection_jobs(size))
    selection = ""
    if hill_sel:
        hill_rows, suite_rows = sel_rows[:len(hill_sel)], sel_rows[len(hill_sel):]
        merit = {}
        for config, m in zip(hill_sel, hill_rows, strict=True):
            key = (config.drex_policy, config.drex_snippet)
            reached, median = merit.get(key, (0, 0.0))
            merit[key] = (reached + m["reached"], median + (m["median_steps"] or 1000.0))
        best = max(merit, key=lambda k: (merit[k][0], -merit[k][1]))
        defaults = HillCarConfig()
        chosen = best == (defaults.drex_policy, defaults.drex_snippet)
        score_sum = {}
        for config, m in zip(suite_sel, suite_rows, strict=True):
            score_sum[config.drex_score] = score_sum.get(config.drex_score, 0.0) + m[
                "mean_return"]
        best_score = max(score_sum, key=lambda k: (score_sum[k], k == "end"))
        score_chosen = best_score == defaults.drex_score
        selection = (
            "## Settings, chosen on selection seeds\n\n"
            "D-REX's own settings are the paper's noise schedule (ε 0.02, 0.25, 0.5, 0.75, "
            "1; 5 demonstrations, 5 rollouts per level) and the snippet pairs of its code "
            "(2,000 pairs here). Screened on seeds that no table uses — the hill car's "
            f"episodes {SELECTION_SEED}-{SELECTION_SEED + 19} (one friction per row), the "
            f"suite swing-ups' episodes {SUITE_SELECTION_SEED}-{SUITE_SELECTION_SEED + 2}"
            " — the noise's policy and the snippet length (the hill car's look-ahead "
            "holds each action one step, so there the reward at the plan's end is its "
            "sum), and on the suite the plan's score:\n\n"
            "| task | setting | goals / return | D-REX transitions |\n|---|---|---|---|\n"
            + "".join(f"| hill car, friction {c.friction} | {c.drex_policy}, snippet "
                      f"{c.drex_snippet} | {_hill_car_cell(m)} | {m['transitions']:,} |\n"
                      for c, m in zip(hill_sel, hill_rows, strict=True))
            + "".join(f"| {c.domain}/{c.task} | the reward {SCORES[c.drex_score]} | "
                      f"{m['mean_return']:.0f} | {m['transitions']:,} |\n"
                      for c, m in zip(suite_sel, suite_rows, strict=True))
            + f"\nChosen by the most goals over both frictions, then the fewest steps: "
            f"**{best[0]}, snippet {best[1]}** "
            + ("(the default of `--method drex`)" if chosen else
               "(**not** the default of `--method drex`: the default is "
               f"{defaults.drex_policy}, snippet {defaults.drex_snippet})")
            + f"; on the suite by the summed return: **the reward {SCORES[best_score]}** "
            + ("(the default)" if score_chosen else
               f"(**not** the default, {defaults.drex_score})") + ".\n\nCommands:\n\n"
            + _commands(_hill_car_command(c) for c in hill_sel)
            + _commands(suite_study.command_line(c) for c in suite_sel) + "\n")

    # The hill car.
    hill = _rows(context, hill_car_jobs(size))
    hill_configs = [hill_car_config(size, f, m) for f in size.frictions for m in METHODS]
    lines, clone_lines = [], []
    for k, friction in enumerate(size.frictions):
        rows = dict(zip(METHODS, hill[k * len(METHODS):(k + 1) * len(METHODS)],
                        strict=True))
        # The hill car's reward is -1 a step: a return is minus the steps run.
        clone_lines.append(f"| {friction} | {-rows['drex']['drex']['demonstrator_return']:.0f} | "
                           + " | ".join(f"{level['mean_steps']:.0f}"
                                        for level in rows["drex"]["drex"]["levels"]) + " |\n")
        compare(f"hill car {friction}", _hill_car_merit, rows,
                {m: rows[m]["transitions"] for m in rows})
        lines.append(f"| {friction} | " + " | ".join(_hill_car_cell(rows[m]) for m in METHODS)
                     + f" | {rows['diva']['transitions']:,} | {rows['drex']['transitions']:,} |\n")
    hill_text = (
        f"## The hill car\n\nGoals reached of {size.hill_car_episodes} episodes from the "
        f"valley (seeds {HILL_CAR_SEED}-{HILL_CAR_SEED + size.hill_car_episodes - 1}), "
        "median steps to the goal of those that reached it; the greedy depth-1 look-ahead "
        "for DIVA, D-REX and the reward planner (the task's reward is -1 every step). The "
        "demonstrator is the energy pump (`--method hand`: push the way the car moves).\n\n"
        + _table_head("friction") + "".join(lines)
        + "\nWhat D-REX learned from: the demonstrator's mean steps to the goal in its "
        "demonstrations, and the clone's mean steps (to the goal, or the 1,000-step limit) "
        "at each noise level:\n\n| friction | demonstrator | "
        + " | ".join(f"ε {e:g}" for e in NOISE_SCHEDULE) + " |\n|---|---|"
        + "---|" * len(NOISE_SCHEDULE) + "\n" + "".join(clone_lines) + "\nCommands:\n\n"
        + _commands(_hill_car_command(c) for c in hill_configs) + "\n")

    # The bicycle.
    bike = _rows(context, bicycle_jobs(size))
    runs = size.bicycle_runs
    per = {m: bike[i * runs:(i + 1) * runs] for i, m in enumerate(METHODS)}

    def balanced(rows):
        return sum(r["success"] for r in rows)

    summary = {m: {"balanced": balanced(per[m]),
                   "median": statistics.median([r["steps"] for r in per[m]]),
                   "transitions": statistics.median([r["transitions"] for r in per[m]])}
               for m in METHODS}
    compare("bicycle", lambda s: (s["balanced"], s["median"]), summary,
            {m: summary[m]["transitions"] for m in METHODS})
    levels = [statistics.median([r["drex"]["levels"][i]["mean_steps"] for r in per["drex"]])
              for i in range(len(NOISE_SCHEDULE))]
    bike_text = (
        f"## The MuJoCo bicycle\n\nRuns balanced for {size.bicycle_steps:,} control steps "
        f"of {runs} (seeds {BICYCLE_SEED}-{BICYCLE_SEED + runs - 1}, each learning "
        "afresh), upright start; DIVA is the MuJoCo default (`--model mujoco`), D-REX "
        "and the reward planner plan with its look-ahead (depth 1, each action held 5 "
        "control steps) on the same components (tilt and its rate, mirrored). The "
        "demonstrator is the discrete steering controller (`--method hand`); D-REX's "
        "demonstrations and rollouts start from random leans (tilt up to 7°) and last at "
        "most 1,000 steps.\n\n| method | balanced | median steps | transitions per run "
        "(median) |\n|---|---|---|---|\n"
        + "".join(f"| {NAMES[m]} | {summary[m]['balanced']}/{runs} | {summary[m]['median']:g} "
                  f"| {summary[m]['transitions']:,.0f} |\n" for m in METHODS)
        + "\nWhat D-REX learned from: the clone's mean steps before a fall (of at most "
        "1,000) at each noise level, the median over the runs: "
        + ", ".join(f"ε {e:g}: {v:.0f}" for e, v in zip(NOISE_SCHEDULE, levels, strict=True))
        + ".\n\nCommands:\n\n" + _commands(
            bicycle_study.command_line(bicycle_config(size, m), "diva", runs, BICYCLE_SEED)
            for m in METHODS) + "\n")

    # The suite.
    suite = iter(_rows(context, suite_jobs(size)))
    lines, commands, details = [], [], []
    for domain, task in size.suite_tasks:
        methods = suite_methods(domain)
        rows = {m: next(suite) for m in methods}
        commands += [suite_study.command_line(suite_config(size, domain, task, m))
                     for m in methods]
        if "hand" not in rows:
            rows["hand"] = rows["reward"]
            rows["drex-demonstrator"] = None
        name = f"{domain}/{task}"
        compare(name, lambda m: m["mean_return"], rows,
                {m: rows[m]["transitions"] for m in rows if rows[m] is not None})
        cells = ["—" if rows[m] is None else
                 f"{rows[m]['mean_return']:.0f} ± {rows[m]['sd_return']:.0f}" for m in METHODS]
        if "hand" not in methods:
            cells[METHODS.index("hand")] = "= reward planner"
        lines.append(f"| {name} | " + " | ".join(cells)
                     + f" | {rows['diva']['transitions']:,} | {rows['drex']['transitions']:,} |\n")
        drex = rows["drex"]["drex"]
        if not wins[-1]:
            d, v = rows["drex"], rows["diva"]
            ahead[name] = (f"{d['mean_return']:.0f} ± {d['sd_return']:.0f} against DIVA's "
                           f"{v['mean_return']:.0f} ± {v['sd_return']:.0f} over "
                           f"{d['episodes']} episodes; its demonstrator, the "
                           f"{drex['demonstrator']}, returned "
                           f"{drex['demonstrator_return']:.0f} in its demonstrations")
        levels = ", ".join(f"{level['mean_return']:.0f}" for level in drex["levels"])
        details.append(f"| {name} | {drex['demonstrator']} | {drex['demonstrator_return']:.0f} "
                       f"| {levels} | {drex['train_accuracy']:.2f} |\n")
    suite_text = (
        f"## The suite\n\nThe return (mean ± sd) of {size.suite_episodes} episodes from "
        f"the suite's own starts (seeds {SUITE_SEED}-{SUITE_SEED + size.suite_episodes - 1}), "
        "the tasks of the suite table; DIVA is `diva suite DOMAIN TASK` with no flags (the "
        "goal recipe and the sampling planner: 32 plans of 20 steps), D-REX plans with "
        "the same planner and sees the same components. The demonstrator is the energy "
        "pump + LQR (`--method hand`) where there is one; elsewhere the reward planner "
        "(the same planner on the task's reward) demonstrates.\n\n"
        + _table_head("task") + "".join(lines)
        + "\nWhat D-REX learned from: the demonstrator's own return in its demonstrations, "
        "the mean return of the cloned policy's rollouts at each noise level (ε 0.02, "
        "0.25, 0.5, 0.75, 1), and the fraction of its snippet pairs its reward orders "
        "right:\n\n| task | demonstrator | its return | rollouts' return by ε | pairs "
        "ordered |\n|---|---|---|---|---|\n" + "".join(details)
        + "\nCommands:\n\n" + _commands(commands) + "\n")

    won = [t for t, w in zip(tasks, wins, strict=True) if w]
    cheap = [t for t, w, c in zip(tasks, wins, transitions_ok, strict=True) if w and c]
    lost = [t for t, w in zip(tasks, wins, strict=True) if not w]
    verdict = (
        "## In short\n\n"
        f"- DIVA at or above D-REX (the paper's: noise in the clone): **{len(won)} of "
        f"{len(tasks)}** tasks ({len(cheap)} of them with no more transitions); D-REX "
        "ahead on " + (", ".join(f"{t} ({ahead[t]})" if t in ahead else t for t in lost)
                       if lost else "none") + ". DIVA at or above both "
        f"D-REX variants: {sum(wins_both)} of {len(tasks)}.\n"
        "- D-REX above its own demonstrator (the paper's claim): "
        + (", ".join(above) if above else "nowhere") + "; with the demonstrator's own "
        "noise: " + (", ".join(above_variant) if above_variant else "nowhere") + ".\n"
        "- What D-REX needs that DIVA does not: a demonstrator that already does the task "
        "(a hand controller, or the reward planner, which needs the task's reward), its "
        "episodes, and the clone's noisy rollouts — data drawn from the task's own starts "
        "by a policy that works. DIVA needs the target state, a way to run bad behaviour "
        "from it, and nothing that succeeds.\n\n")
    return (
        "# DIVA beside D-REX\n\n"
        + context.made_by("drex") + ", "
        "one stored row per hill-car friction and method, per bicycle run, per suite task "
        "and method.\n\n"
        "D-REX (Brown, Goo and Niekum, CoRL 2019; `diva.baselines.drex`, `--method drex`): "
        "clone the demonstrator (k nearest neighbours on its states), roll the clone out "
        "with a random action in place of its own at probability ε, rank the rollouts' "
        "snippets less noisy first (equal lengths, the less noisy one starting no "
        "earlier), learn a state reward by T-REX's loss (Bradley-Terry on the snippets' "
        "summed rewards; Nyström features of the project's fast ranker, the loss its "
        "own), and plan on it with the task's planner. Every column runs on the same "
        "physics, actions, starts and planner; *transitions* counts the control steps each "
        "learned from (D-REX: the demonstrations and the rollouts).\n\n"
        + verdict + selection + hill_text + bike_text + suite_text)


_parts = stored_parts("D-REX comparison", "D-REX page", SWEEP, jobs,
                      lambda context: {PAGE: render(context)})
EXPERIMENT = Experiment(
    "drex", "baselines", "How does DIVA compare with D-REX, which ranks a demonstrator's "
    "noisy clone?", (PAGE,), _parts, jobs)
