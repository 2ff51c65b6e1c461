"""`diva report`: the friction sweep's figure (Fig. 2) and table from the results database."""

import os
from collections import defaultdict
from pathlib import Path

import numpy as np
from scipy.stats import mannwhitneyu

from diva.errors import InvalidInputError
from diva.study import MAX_RUNS
from diva.study.runs.store import DEFAULT_DB, ResultStore


def series_label(row: dict) -> str:
    """The method, plus SARSA's training budget where it is not the default 100."""
    episodes = row.get("config", {}).get("episodes")
    if row["method"] == "sarsa" and episodes not in (None, 100):
        return f"sarsa-{episodes}"
    return row["method"]


def sweep_statistics(rows: list[dict]) -> dict:
    """Per method and friction: runs, failures, mean/std/median of steps."""
    grouped: dict = defaultdict(lambda: defaultdict(list))
    for row in rows:
        grouped[series_label(row)][row["friction"]].append(row)
    stats = {}
    for method, by_friction in grouped.items():
        frictions = sorted(by_friction)
        series = {"friction": frictions, "runs": [], "failures": [], "mean": [], "std": [],
                  "median": [], "q25": [], "q75": [], "steps": []}
        for f in frictions:
            steps = np.array([r["steps"] for r in by_friction[f]], dtype=float)
            series["runs"].append(len(steps))
            series["failures"].append(sum(not r["success"] for r in by_friction[f]))
            series["mean"].append(float(steps.mean()))
            series["std"].append(float(steps.std(ddof=1)) if len(steps) > 1 else 0.0)
            series["median"].append(float(np.median(steps)))
            series["q25"].append(float(np.percentile(steps, 25)))
            series["q75"].append(float(np.percentile(steps, 75)))
            series["steps"].append(steps)
        stats[method] = series
    return stats


def p_value(a: np.ndarray, b: np.ndarray) -> float | None:
    """Two-sided Mann-Whitney U p-value of two samples of steps (None with fewer than two
    runs in one; 1 for identical constant samples)."""
    if len(a) < 2 or len(b) < 2:
        return None
    if np.all(a == a[0]) and np.all(b == b[0]) and a[0] == b[0]:
        return 1.0
    return float(mannwhitneyu(a, b, alternative="two-sided").pvalue)


def significant_frictions(stats: dict, method: str, against: str = "sarsa",
                          level: float = 0.05) -> list[float]:
    """The frictions where `method`'s steps differ from `against`'s at p < `level`."""
    if method not in stats or against not in stats:
        return []
    a, b = stats[method], stats[against]
    return [f for k, f in enumerate(a["friction"]) if f in b["friction"]
            and (p := p_value(a["steps"][k], b["steps"][b["friction"].index(f)])) is not None
            and p < level]


def _test(a: np.ndarray, b: np.ndarray) -> str:
    p = p_value(a, b)
    if p is None:
        return "-"
    if p == 1.0 and np.all(a == a[0]) and np.all(b == b[0]):
        return "p = 1 (identical)"
    better = "DIVA" if np.median(a) < np.median(b) else "SARSA"
    return f"p = {p:.2g}" + (f" ({better} faster)" if p < 0.05 else "")


def markdown_table(stats: dict) -> str:
    """The Fig. 2 table: per friction and method, successes / failures / steps (mean ± sd), and
    the test between DIVA and SARSA."""
    methods = [m for m in ("diva", "diva-mf", "diva-iter", "sarsa") if m in stats]
    methods += sorted(m for m in stats if m not in methods)
    frictions = sorted({f for m in methods for f in stats[m]["friction"]})
    head = "| friction | " + " | ".join(
        f"{m}: runs / failures / mean ± sd steps" for m in methods)
    tests = [m for m in ("diva", "diva-mf", "diva-iter") if m in stats and "sarsa" in stats]
    head += "".join(f" | {m} vs sarsa (Mann-Whitney U)" for m in tests) + " |\n"
    head += "|---" * (1 + len(methods) + len(tests)) + "|\n"
    lines = []
    for f in frictions:
        cells, steps = [], {}
        for m in methods:
            s = stats[m]
            if f in s["friction"]:
                k = s["friction"].index(f)
                cells.append(f"{s['runs'][k]} / {s['failures'][k]} / "
                             f"{s['mean'][k]:.0f} ± {s['std'][k]:.0f}")
                steps[m] = s["steps"][k]
            else:
                cells.append("-")
        for m in tests:
            cells.append(_test(steps[m], steps["sarsa"])
                         if m in steps and "sarsa" in steps else "-")
        lines.append(f"| {f:g} | " + " | ".join(cells) + " |\n")
    return head + "".join(lines)


MAX_ORACLE_SEED = MAX_RUNS  # the oracle solves one optimal episode per seed up to the largest


def check_report_rows(rows: list[dict], path, oracle: bool) -> None:
    """Raises `InvalidInputError` naming the first run row that cannot be true of a
    hill-car run (a friction outside [0, 0.05], more steps than an episode's 1,000) or,
    with `oracle`, that the oracle cannot answer for (a seed at or above
    `MAX_ORACLE_SEED`: it solves an optimal episode for every seed below the largest);
    before any work, so that no such number reaches a page."""
    from diva.tasks.hill_car import _MAX_FRICTION
    from diva.tasks.hill_car import EPISODE_STEPS as limit

    for row in rows:
        if not 0.0 <= row["friction"] <= _MAX_FRICTION:
            raise InvalidInputError(f"--db {str(path)!r}: a run row has friction "
                                    f"{row['friction']!r}, outside the hill car's [0, "
                                    f"{_MAX_FRICTION}]")
        if row["steps"] > limit:
            raise InvalidInputError(f"--db {str(path)!r}: a run row has {row['steps']:,} "
                                    f"steps, more than an episode's {limit:,}")
        if oracle and row["seed"] >= MAX_ORACLE_SEED:
            raise InvalidInputError(f"--db {str(path)!r}: a run row has seed {row['seed']:,}; "
                                    f"the oracle answers seeds below {MAX_ORACLE_SEED:,}")


def _optimal_episodes(friction: float, grid: tuple[int, int], seeds: int,
                      threads: int | None) -> list[dict]:
    from diva.study.oracle import optimal_episodes, solve

    return [{k: e[k] for k in ("seed", "steps", "success")}
            for e in optimal_episodes(solve(friction, *grid, threads=threads), friction,
                                      episodes=seeds)]


def solve_optimal(wanted: list[tuple[float, int]], grid: tuple[int, int],
                  store: ResultStore | None = None, solved: list | None = None,
                  n_jobs: int = -1, progress: bool = False) -> dict[float, dict[int, dict]]:
    """The oracle's optimal episodes from the valley starts of seeds ``0 .. seeds - 1``
    (``{friction: {seed: {"seed", "steps", "success"}}}``) for each (friction, seeds) of
    `wanted`: read from `store` where it holds them for this model, friction and grid,
    else solved (value iteration) over `n_jobs` processes, one friction each (its rollout
    on one thread: the same bits as on every core, each state's step its own), and
    appended to `solved` as ``(model_hash, friction, grid, episodes)`` for the caller to
    store."""
    from joblib import delayed
    from tqdm.auto import tqdm

    from diva.study import parallel
    from diva.study.oracle import model_hash

    key = model_hash()
    found, missing = {}, []
    for friction, seeds in wanted:
        stored = store.oracle_episodes(key, friction, grid) if store is not None else {}
        if all(seed in stored for seed in range(seeds)):
            found[friction] = stored
        else:
            missing.append((friction, seeds))
    # One friction alone (or one process) keeps every core for its rollout; several go
    # one per process, each rolling out on one thread.
    if len(missing) < 2 or n_jobs == 1:
        results = (_optimal_episodes(f, grid, seeds, None) for f, seeds in missing)
    else:
        results = parallel((delayed(_optimal_episodes)(f, grid, seeds, 1)
                            for f, seeds in missing), n_jobs)
    for (friction, _), episodes in zip(missing, tqdm(
            results, total=len(missing), desc="oracle per friction",
            disable=not progress), strict=True):
        found[friction] = {e["seed"]: e for e in episodes}
        if solved is not None:
            solved.append((key, friction, grid, episodes))
    return found


def optimality_table(rows: list[dict], grid=(341, 281), progress: bool = False,
                     store: ResultStore | None = None, solved: list | None = None,
                     n_jobs: int = -1) -> str:
    """Mean optimality ratio (steps / the oracle's optimal steps from the run's start) per
    method and friction, over the runs that reached the goal (the oracle's episodes
    through `solve_optimal` over `n_jobs` processes, kept in `store`; with `progress`, the
    frictions done so far on stderr)."""
    labels = sorted({series_label(r) for r in rows})
    frictions = sorted({r["friction"] for r in rows})
    lines = ["| friction | optimal steps (mean) | " + " | ".join(labels) + " |\n",
             "|---" * (2 + len(labels)) + "|\n"]
    seeds_of = {f: sorted({r["seed"] for r in rows if r["friction"] == f}) for f in frictions}
    optima = solve_optimal([(f, max(seeds_of[f]) + 1) for f in frictions], grid, store, solved,
                           n_jobs, progress)
    for f in frictions:
        seeds, optimum = seeds_of[f], optima[f]
        reached = [optimum[s]["steps"] for s in seeds if optimum[s]["success"]]
        if not reached:
            lines.append(f"| {f:g} | unreachable | " + " | ".join("-" for _ in labels) + " |\n")
            continue
        cells = []
        for label in labels:
            ratios = [r["steps"] / optimum[r["seed"]]["steps"] for r in rows
                      if r["friction"] == f and series_label(r) == label and r["success"]
                      and optimum[r["seed"]]["success"]]
            cells.append(f"{np.mean(ratios):.2f} ({len(ratios)})" if ratios else "-")
        lines.append(f"| {f:g} | {np.mean(reached):.1f} | " + " | ".join(cells) + " |\n")
    return "".join(lines)


def write_report(db=DEFAULT_DB, out="report", sweep: str = "friction",
                 oracle: bool = False, grid: tuple[int, int] = (341, 281), jobs=None,
                 command: str | None = None, echo=None, progress: bool = False,
                 n_jobs: int = -1) -> dict:
    """Writes ``fig2_friction.png`` and ``fig2_friction.md`` under `out` (with `oracle`,
    also the optimality ratios against the value-iteration oracle on `grid`). With
    `jobs`, only their runs are reported, and every one must be stored; `command` names
    the command in the page (default: the `diva report` one); `echo(line)` hears a
    start line once the rows are read; `progress` shows the oracle's frictions, solved
    over `n_jobs` processes."""
    from diva.viz import figures

    path = Path(db)
    store = ResultStore(path, readonly=True)
    try:
        rows = store.rows(sweep) if jobs is None else store.job_rows(jobs, sweep)
        if oracle:
            store.check_oracle()  # every stored oracle row, before any work
        if sweep == "friction":
            check_report_rows(rows, path, oracle)
    finally:
        store.close()
    if not rows:
        raise InvalidInputError(f"the database {str(path)!r} holds no runs of sweep {sweep!r}")
    # The oracle's episodes are kept in the database: written only where one may write
    # (SQLite's WAL needs the folder too; a file without write bits is read-only, root
    # or not), and only when new ones were solved, else nothing is written.
    keep = (oracle and os.access(path, os.W_OK) and os.access(path.parent, os.W_OK)
            and bool(path.stat().st_mode & 0o222))
    if echo is not None:
        echo(f"report: {len(rows)} runs of sweep {sweep!r} read from {path}"
             + ("" if not oracle else " (the oracle: stored solutions, else solved per "
                "friction and stored, about 30 s each)" if keep else
                " (the oracle solved per friction, about 30 s each; the database is not "
                "writable, so they are not stored)"))
    optimality = ""
    if oracle:
        solved: list = []
        store = ResultStore(path, readonly=True)
        try:
            optimality = (
                "\n## Optimality ratio\n\nSteps divided by the oracle's optimal steps from "
                f"the same start (`diva.study.oracle`, grid {grid[0]} x {grid[1]}), mean over "
                "the runs that reached the goal (their count in brackets).\n\n"
                + optimality_table(rows, grid, progress, store, solved, n_jobs))
        finally:
            store.close()
        if keep and solved:
            store = ResultStore(path)
            try:
                for key, friction, oracle_grid, episodes in solved:
                    store.add_oracle(key, friction, oracle_grid, episodes)
            finally:
                store.close()
    stats = sweep_statistics(rows)
    out = Path(out)
    marks = {m: significant_frictions(stats, m) for m in ("diva", "diva-mf", "diva-iter")}
    figure = figures.friction_sweep(stats, out / "fig2_friction.png", significant=marks)
    table = out / "fig2_friction.md"
    if command is None:
        command = f"diva report --db {db} --out {out}" + (" --oracle" if oracle else "")
    table.parent.mkdir(parents=True, exist_ok=True)
    table.write_text(
        "# Friction sweep (Fig. 2)\n\n"
        f"Made by `{command}` from {len(rows)} runs. Steps to the "
        "goal per run; a failed run counts as the time limit (1,000 steps). Two-sided "
        "Mann-Whitney U test on the runs' steps.\n\n" + markdown_table(stats) + optimality)
    return {"figure": str(figure), "table": str(table), "runs": len(rows)}
