"""Rank policy iteration: against the oracle on the hill car, recovering from a lean on the
bicycle, and on two suite tasks. Each hill-car and bicycle run is one stored row that
iterates without the early stop, so that every iterate is measured; the selected iterate is
the one the stopping rule keeps (`diva.iteration.best_iterate`), with the transitions the
stopping rule would have run. The decision maps are computed afresh."""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np

from diva.study.experiments.base import Context, Experiment, Protocol, stored_parts
from diva.study.experiments.rows import row_job, suite_job

SWEEP = "rank-iteration"
PAGES = ("rank_iteration_hill_car.md", "rank_iteration_bicycle.md",
         "rank_iteration_suite.md", "figures/rank_iteration_maps.png")
TILTS = (2.0, 4.0, 6.0)  # degrees (the tables); the configs take radians
BICYCLE_SEED = 3000  # as the recovery page's runs


@dataclasses.dataclass(frozen=True)
class HillCarIteration:
    """Hill-car runs at `friction`, each iterated `iterations` times, measured against the
    oracle on a `grid` (positions, speeds) from its `runs` optimal episodes."""

    friction: float
    iterations: int
    runs: int
    grid: tuple[int, int]


@dataclasses.dataclass(frozen=True)
class BicycleIteration:
    """Bicycle runs of `model`'s default variant, `iterations` iterates, each balancing
    `steps` from every tilt of `TILTS`."""

    model: str
    steps: int
    iterations: int


@dataclasses.dataclass(frozen=True)
class Sizes:
    """How much of the pages a protocol runs."""

    frictions: tuple[float, ...]
    hill_car: tuple[int, int, tuple[int, int]]  # runs, iterations, oracle grid
    bicycle: tuple[tuple[str, int, int, int], ...]  # (model, runs, steps, iterations)
    suite: tuple[tuple[str, str, int], ...]  # (domain, task, iterations)
    suite_episodes: int
    maps_shape: tuple[int, int]


# Randløv's equations at the full 30,000 steps; the MuJoCo bicycle at 3,000 (to fit).
FULL = Sizes((0.0, 0.005, 0.01, 0.015, 0.02), (20, 3, (341, 281)),
             (("randlov", 20, 30_000, 2), ("mujoco", 20, 3_000, 1)),
             tuple((d, t, k) for d, t in (("cartpole", "balance"), ("pendulum", "swingup"))
                   for k in (0, 3)), 10, (60, 90))
QUICK = Sizes((0.02,), (1, 1, (61, 51)), (("randlov", 1, 200, 1),),
              (("cartpole", "balance", 0),), 1, (12, 18))


def sizes(protocol: Protocol) -> Sizes:
    """The pages' sizes under `protocol`."""
    return FULL if protocol.name == "full" else QUICK


def hill_car_jobs(size: Sizes) -> list:
    """One stored row per (friction, run)."""
    runs, iterations, grid = size.hill_car
    return [row_job("hill_car/reach_top", f"{__name__}:hill_car_run",
                    HillCarIteration(f, iterations, runs, grid), seed)
            for f in size.frictions for seed in range(runs)]


def bicycle_jobs(size: Sizes) -> list:
    """One stored row per (model, run), seeds from `BICYCLE_SEED`."""
    return [row_job("bicycle/balance", f"{__name__}:bicycle_run",
                    BicycleIteration(model, steps, iterations), BICYCLE_SEED + r)
            for model, runs, steps, iterations in size.bicycle for r in range(runs)]


def suite_configs(size: Sizes) -> list:
    """The suite rows' configs: the falls recipe, seed 100."""
    from diva.study.suite import paper_config

    return [paper_config(domain=d, task=t, seed=100, iterations=k,
                         episodes=size.suite_episodes) for d, t, k in size.suite]


def suite_jobs(size: Sizes) -> list:
    """One stored row per suite config (`rows.suite_row`)."""
    return [suite_job(c) for c in suite_configs(size)]


def jobs(protocol: Protocol) -> list:
    """Every stored row of the pages."""
    size = sizes(protocol)
    return hill_car_jobs(size) + bicycle_jobs(size) + suite_jobs(size)


@functools.lru_cache(maxsize=2)
def _oracle(friction: float, grid: tuple[int, int], runs: int):
    """The oracle of `friction`, its optimal episodes from valley starts 0 .. runs - 1, and
    τ's two state sets: their states, and 3,000 random reachable grid states (kept per
    worker: every run of a friction needs them)."""
    from diva.study import oracle

    solved = oracle.solve(friction, *grid)
    optimum = oracle.optimal_episodes(solved, friction, episodes=runs, seed=0)
    visited = np.concatenate([e["states"] for e in optimum])
    grid_x, grid_v = np.meshgrid(solved.positions, solved.speeds)
    states = np.stack([grid_x.ravel(), grid_v.ravel()], axis=1)
    reachable = np.flatnonzero(solved.values.ravel() < oracle.TIME_LIMIT)
    pick = np.random.default_rng(0).choice(reachable, min(3000, len(reachable)),
                                           replace=False)
    return solved, optimum, (visited, states[pick])


def hill_car_history(friction: float, seed: int, iterations: int):
    """Run `seed` at `friction`: its environment and every iterate (no early stop)."""
    from diva.simulator import MuJoCoSimulator
    from diva.study.hill_car import (
        HillCarConfig,
        iterate_hill_car_utility,
        learn_hill_car_utility,
        make_hill_car,
    )

    config = HillCarConfig(friction=friction, seed=seed, iterations=iterations, episodes=1)
    env = make_hill_car(config)
    world = MuJoCoSimulator.from_env(env, through_task=True)
    ranker, sequences = learn_hill_car_utility(env, config, world)
    return env, iterate_hill_car_utility(env, config, ranker, sequences, stop=False)


def hill_car_run(seed: int, friction: float, iterations: int, runs: int, grid) -> dict:
    """Run `seed`'s iterates: each one's steps from valley start `seed`, transitions,
    held-out score and τ against −V*; the selected iterate, and the oracle's steps from
    the same start."""
    from diva.evaluation import evaluate
    from diva.iteration import best_iterate, stopped
    from diva.lookahead import GreedyPolicy
    from diva.metrics import kendall_tau

    solved, optimum, tau_sets = _oracle(friction, tuple(grid), runs)
    env, history = hill_car_history(friction, seed, iterations)
    iterates = []
    for it in history:
        (episode,) = evaluate(env, GreedyPolicy(env, it.utility), episodes=1, seed=seed)
        iterates.append({"iteration": it.iteration, "steps": episode["steps"],
                         "success": episode["success"], "transitions": it.transitions,
                         "holdout_score": it.holdout_score,
                         **{f"tau_{name}": kendall_tau(it.utility.decision_function(states),
                                                       -solved.value(states))
                            for name, states in zip(("path", "grid"), tau_sets, strict=True)}})
    selected = best_iterate(history).iteration
    best = optimum[seed]
    return {"steps": iterates[selected]["steps"], "success": iterates[selected]["success"],
            "iterates": iterates, "selected": selected,
            "transitions": stopped(history)[-1].transitions,
            "optimal_steps": best["steps"], "optimal_success": best["success"]}


def bicycle_run(seed: int, model: str, steps: int, iterations: int) -> dict:
    """Run `seed`: its plain utility and iterates (learned once, upright), each balancing
    from every tilt of `TILTS`."""
    from diva.evaluation import evaluate
    from diva.iteration import best_iterate, stopped
    from diva.lookahead import GreedyPolicy
    from diva.study import bicycle as study

    config = study.default_variant(model, steps=steps, iterations=iterations)
    learned = study.learn(config, seed)
    history = study.iterate_bicycle_utility(config, learned, seed, stop=False)
    iterates = []
    for tilt in TILTS:
        plain = dataclasses.replace(config, iterations=0, initial_tilt=math.radians(tilt))
        for it in history:
            if model == "randlov":
                survived = len(study.randlov_episode(plain, it.utility, seed)[1])
            else:
                env = study.make_env(plain, seed)
                policy = GreedyPolicy(env, it.utility, depth=config.depth, hold=config.hold)
                (episode,) = evaluate(env, policy, episodes=1, seed=seed)
                survived = min(episode["steps"], steps)
            iterates.append({"tilt": tilt, "iteration": it.iteration, "steps": survived,
                             "balanced": survived >= steps, "transitions": it.transitions,
                             "holdout_score": it.holdout_score})
    selected = best_iterate(history).iteration
    return {"steps": min(r["steps"] for r in iterates if r["iteration"] == selected),
            "success": all(r["balanced"] for r in iterates if r["iteration"] == selected),
            "iterates": iterates, "selected": selected,
            "transitions": stopped(history)[-1].transitions}


def sarsa_transitions(context: Context, friction: float) -> float | None:
    """Mean transitions of the friction sweep's SARSA(λ) runs at `friction` (None where the
    protocol's sweep has none)."""
    from diva.study.runs.jobs import friction_jobs

    protocol = context.protocol
    if friction not in protocol.frictions:
        return None
    found = context.rows(friction_jobs([friction], ["sarsa"], protocol.runs,
                                       protocol.sarsa_episodes), "friction")
    return float(np.mean([r["metrics"]["transitions"] for r in found]))


def hill_car_page(context: Context) -> str:
    """The hill car's page from the stored rows."""
    size = sizes(context.protocol)
    runs, k, grid = size.hill_car
    found = [row["metrics"] for row in context.rows(hill_car_jobs(size), SWEEP)]
    text = [f"# Rank policy iteration on the hill car, against the oracle\n\n"
            f"{context.made_by(EXPERIMENT.name)} from its stored rows. {runs} runs per "
            "friction (run r learns from its own MSS and pairs, seeded by r, and is "
            f"evaluated from valley start r, as in the sweep); each run iterates {k} times "
            "without stopping, so that every iteration is measured. Ratio = steps / the "
            f"oracle's optimal steps from the same start (grid {grid[0]} x {grid[1]}), mean "
            "over the runs that reached the goal (their count in brackets); τ = Kendall τ "
            "between U_k and -V* on the states of the oracle's optimal trajectories and on "
            "3,000 random reachable grid states (mean over runs); transitions = control "
            "steps run to learn up to and including iteration k (the MSS, the greedy runs "
            "and the held-out runs), mean over runs; SARSA(λ)'s: its training episodes in "
            "the friction sweep's stored runs.\n\n"]
    for n, friction in enumerate(size.frictions):
        mine = found[n * runs:(n + 1) * runs]

        def ratio(picks):
            values = [p["steps"] / r["optimal_steps"] for r, p in picks
                      if p["success"] and r["optimal_success"]]
            return f"{np.mean(values):.3f} ({len(values)})" if values else "- (0)"

        def line(name, picks, used):
            return (f"| {name} | {ratio(picks)} | "
                    f"{np.mean([p['tau_path'] for _, p in picks]):.3f} | "
                    f"{np.mean([p['tau_grid'] for _, p in picks]):.3f} | {used:,.0f} |\n")

        text.append(f"## Friction {friction:g} (optimal steps, mean: "
                    f"{np.mean([r['optimal_steps'] for r in mine]):.1f})\n\n"
                    "| iteration | ratio | τ optimal paths | τ reachable grid | transitions |\n"
                    "|---|---|---|---|---|\n")
        for i in range(k + 1):
            picks = [(r, r["iterates"][i]) for r in mine]
            text.append(line(f"{i}{' (plain DIVA)' if i == 0 else ''}", picks,
                             np.mean([p["transitions"] for _, p in picks])))
        used = np.mean([r["transitions"] for r in mine])
        text.append(line("selected (stopping rule)",
                         [(r, r["iterates"][r["selected"]]) for r in mine], used))
        chosen = np.bincount([r["selected"] for r in mine], minlength=k + 1)
        sarsa = sarsa_transitions(context, friction)
        text.append(f"\nIterations selected (0..{k}): {', '.join(str(c) for c in chosen)}. "
                    + (f"SARSA(λ)'s {context.protocol.sarsa_episodes} training episodes: "
                       f"{sarsa:,.0f} transitions, {sarsa / used:.1f}x the selected DIVA's."
                       if sarsa else "") + "\n\n")
    return "".join(text)


def bicycle_page(context: Context) -> str:
    """The bicycle's page from the stored rows."""
    size = sizes(context.protocol)
    found = [row["metrics"] for row in context.rows(bicycle_jobs(size), SWEEP)]
    text = ["# Rank policy iteration on the bicycle: recovery from a lean\n\n"
            f"{context.made_by(EXPERIMENT.name)} from its stored rows. Each model's default "
            f"variant (`diva.study.bicycle.default_variant`); run r (seeds from "
            f"{BICYCLE_SEED}, as `bicycle_recovery.md`) learns its plain utility from fresh "
            "MSS, then iterates without the early stop (the fall as the event: greedy runs "
            "of at most 1,000 steps from random leans up to 7°, 4 held-out leans), and "
            "every iterate balances from each initial tilt (handlebar and rates 0). "
            "Balanced = the whole episode without a fall; transitions = control steps run "
            "to learn up to the selected iterate, as the stopping rule runs the loop (MSS, "
            "greedy and held-out runs), mean over runs.\n\n"]
    start = 0
    for model, runs, steps, k in size.bicycle:
        mine, start = found[start:start + runs], start + runs
        chosen = np.bincount([r["selected"] for r in mine], minlength=k + 1)
        text.append(f"## {model}: {runs} runs, {steps:,} steps\n\n"
                    f"Iterations selected (0..{k}): {', '.join(str(c) for c in chosen)}; "
                    f"transitions (selected): {np.mean([r['transitions'] for r in mine]):,.0f}"
                    ".\n\n| initial tilt | " + " | ".join(
                        f"U_{i}{' (plain)' if i == 0 else ''} balanced / median steps"
                        for i in range(k + 1))
                    + " | selected (stopping rule) |\n" + "|---" * (k + 3) + "|\n")
        for tilt in TILTS:
            def cell(picks):
                return (f"{sum(p['balanced'] for p in picks)}/{len(picks)} / "
                        f"{np.median([p['steps'] for p in picks]):g}")

            def pick(run, iteration, tilt=tilt):
                return next(p for p in run["iterates"]
                            if p["tilt"] == tilt and p["iteration"] == iteration)

            cells = [cell([pick(r, i) for r in mine]) for i in range(k + 1)]
            text.append(f"| {tilt:g}° | " + " | ".join(cells) + " | "
                        + cell([pick(r, r["selected"]) for r in mine]) + " |\n")
        text.append("\n")
    return "".join(text)


def suite_page(context: Context) -> str:
    """The suite's page from the stored rows."""
    from diva.study.suite import command_line

    size = sizes(context.protocol)
    configs = suite_configs(size)
    lines = []
    for config, row in zip(configs, context.rows(suite_jobs(size), SWEEP), strict=True):
        m = row["metrics"]
        scores = ", ".join(f"{s:g}" for s in m["holdout_scores"]) or "-"
        selected = "-" if m["selected_iteration"] is None else m["selected_iteration"]
        lines.append(f"| {config.domain}/{config.task} | "
                     f"{'fall' if config.task == 'balance' else 'goal'} | {config.iterations} "
                     f"| `{command_line(config)}` | {scores} | {selected} | "
                     f"{m['mean_return']:.0f} ± {m['sd_return']:.0f} | "
                     f"{m['transitions']:,} |\n")
    return ("# Rank policy iteration on dm_control.suite tasks\n\n"
            f"{context.made_by(EXPERIMENT.name)} from its stored rows. Each row is one "
            "command (the falls recipe, the suite default before the goal recipe); the "
            f"episodes are the suite's own ({size.suite_episodes} from seed 100), scored by "
            "the suite's return. Cartpole balance's event is the fall (leaving the success "
            "region), the pendulum's the goal (entering it).\n\n"
            "| task | event | iterations | command | held-out score per iterate | selected | "
            "mean return ± sd | transitions |\n|---|---|---|---|---|---|---|---|\n"
            + "".join(lines))


def maps(context: Context, friction: float = 0.01, seed: int = 0) -> list[str]:
    """Decision maps of U_0 .. U_K (run `seed`) beside the oracle's (afresh)."""
    from diva.study import oracle
    from diva.viz import figures
    from diva.viz.recording import PhaseGrid, decision_map

    size = sizes(context.protocol)
    _, k, grid_shape = size.hill_car
    env, history = hill_car_history(friction, seed, k)
    solved = oracle.solve(friction, *grid_shape)
    goal = solved.goal
    low, high = env.task.state_bounds()
    grid = PhaseGrid(low, [goal, high[1]], size.maps_shape)
    panels = {f"U_{it.iteration}" + (" (plain DIVA)" if it.iteration == 0 else ""):
              decision_map(env, it.utility, grid) for it in history}
    panels["oracle: argmin_a V*(tr(s, a))"] = decision_map(
        env, lambda s: np.where(s[:, 0] >= goal, 1.0, solved.utility(s)), grid)
    extent = (grid.low[0], grid.high[0], grid.low[1], grid.high[1])
    return [str(figures.decision_maps(panels, extent, list(env.task.actions),
                                      context.out / PAGES[3],
                                      f"hill car, friction {friction:g}, run {seed}"))]


def render_pages(context: Context) -> dict[str, str]:
    """The three pages' text from the stored rows."""
    return {page: render(context) for page, render in zip(
        PAGES[:3], (hill_car_page, bicycle_page, suite_page), strict=True)}


_parts = stored_parts("rank iteration", "rank iteration pages", SWEEP, jobs, render_pages,
                      (("rank iteration maps", maps),))
EXPERIMENT = Experiment(
    "rank-iteration", "rank iteration", "Does improving U from the greedy policy's own runs "
    "help?", PAGES, _parts, jobs,
    ("How close does rank iteration bring the hill car to the oracle?",
     "Does rank iteration teach the bicycle to recover from a lean?",
     "Does rank iteration help on dm_control suite tasks?",
     "What do the iterates' decision maps look like beside the oracle's?"))
