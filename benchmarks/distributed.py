"""How long the full protocol and the suite table would take on N machines, from the
measured cost of each run.

    python benchmarks/distributed.py > docs/distributed.md

It reads the wall time stored with each run of the full protocol and of the suite
table (docs/suite_tasks.md) in docs/results.sqlite (each measured with two workers on a
2-core machine, by the code of the commit that ran it, under that machine's load) and
schedules the runs, longest first, on N machines of two workers each (the local backend's
default on such a machine): the projected wall time of the runs, against the bound
max(total / workers, longest run).
The full protocol on Ray beside joblib, measured: docs/PERFORMANCE.md.
"""

import argparse
import heapq
import sys
from collections import defaultdict
from pathlib import Path

from page import header  # benchmarks/: the import path

from diva.study.experiments import FULL
from diva.study.experiments.bicycle import SWEEP as BICYCLE_SWEEP
from diva.study.experiments.bicycle import bicycle_jobs
from diva.study.runs.store import ResultStore

DOCS_STORE = Path(__file__).resolve().parent.parent / "docs" / "results.sqlite"
MACHINES = (1, 2, 4, 8, 16, 32, 64)
WORKERS_PER_MACHINE = 2


def run_costs(db: Path) -> dict[str, list[tuple[str, float]]]:
    """Per table, (sweep and method, wall s) of each of its runs, from the store: the full
    protocol's and the suite table's (`docs/suite_tasks.md`, with its horizon study)."""
    from diva.study.experiments import suite_tasks

    tables = {"the paper's protocol": (("friction", FULL.sweep_jobs()),
                                       (BICYCLE_SWEEP, bicycle_jobs(FULL))),
              "the suite table": ((suite_tasks.SWEEP, suite_tasks.jobs(FULL)),)}
    store = ResultStore(db, readonly=True)
    try:
        return {name: [(f"{sweep} | {job.config().get('method', job.method)}",
                        float(row["metrics"]["wall_s"]))
                       for sweep, jobs in parts
                       for job, row in zip(jobs, store.job_rows(jobs, sweep), strict=True)]
                for name, parts in tables.items()}
    finally:
        store.close()


def makespan(costs: list[float], workers: int) -> float:
    """Wall time of `costs` scheduled longest first, each on the worker free first."""
    free = [0.0] * workers
    for cost in sorted(costs, reverse=True):
        heapq.heappush(free, heapq.heappop(free) + cost)
    return max(free)


def projection(name: str, costs: list[tuple[str, float]]) -> str:
    """The section of one table: its runs' stored costs summed per method, and their
    schedule on N machines against the bound."""
    groups = defaultdict(list)
    for label, wall in costs:
        groups[label].append(wall)
    walls = [wall for _, wall in costs]
    total, (slowest, longest) = sum(walls), max(costs, key=lambda cost: cost[1])
    text = (f"## {name[0].upper() + name[1:]} on N machines\n\n"
            f"The wall time stored with each of {name}'s {len(costs):,} runs in "
            f"`docs/results.sqlite`, each measured with two workers on a 2-core machine by "
            f"the code of the commit that ran it (earlier runs by slower code, some on a "
            f"slower machine: `docs/physics_floor.md` scales the protocol's classes to this "
            f"code), summed per method:\n\n| sweep | method | runs | wall s summed | "
            f"longest run s |\n|---|---|---|---|---|\n"
            + "".join(f"| {label} | {len(w)} | {sum(w):.0f} | {max(w):.1f} |\n"
                      for label, w in sorted(groups.items()))
            + f"| all | | {len(walls)} | {total:.0f} | {longest:.1f} |\n\n"
            f"The runs scheduled longest first on N machines of {WORKERS_PER_MACHINE} "
            f"workers (each run on the worker free first), against the bound no schedule "
            f"beats, max(summed ÷ workers, longest run):\n\n| machines | workers | "
            f"projected wall s | bound s | projected min |\n|---|---|---|---|---|\n")
    for n in MACHINES:
        workers = n * WORKERS_PER_MACHINE
        span = makespan(walls, workers)
        text += (f"| {n} | {workers} | {span:.0f} | {max(total / workers, longest):.0f} | "
                 f"{span / 60:.1f} |\n")
    return text + (f"\nOn one 2-core machine {name}'s runs take "
                   f"{makespan(walls, 2) / 60:.0f} min by these costs; from "
                   f"{total / longest / WORKERS_PER_MACHINE:.0f} machines on, the longest "
                   f"run ({longest:.0f} s, {slowest.replace(' | ', ' ')}) bounds their "
                   "wall time.\n\n")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--db", type=Path, default=DOCS_STORE,
                        help="the store whose run times are read (default docs/results.sqlite)")
    args = parser.parse_args()
    out = sys.stdout.write
    out(header("Distributed runs", "docs/distributed.md"))
    for name, costs in run_costs(args.db).items():
        out(projection(name, costs))
    out("What no backend spreads is left beside the runs: Fig. 1 and the oracle's solves "
        "in the report run on the machine that drives the reproduction (the oracle one "
        "friction per process over its cores: `docs/physics_floor.md`); the pages take "
        "seconds on a filled store.\n")

if __name__ == "__main__":
    main()
