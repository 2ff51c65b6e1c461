"""How long the full protocol would take on N machines, from the measured cost of each run,
and the quick protocol on Ray against joblib.

    python benchmarks/distributed.py > docs/distributed.md

Part 1 reads the wall time stored with each run of the full protocol in
docs/results.sqlite (each measured with two workers on a 2-core machine, by the code of
the commit that ran it, under that machine's load) and schedules the runs, longest first,
on N machines of two workers each (the local backend's default on such a machine): the
projected wall time of the runs, against the bound max(total / workers, longest run).
Part 2 runs `diva reproduce --quick` from an empty store in a temporary folder, once with
the local joblib backend and once on a local Ray instance, two workers each, and times
both (under a minute each on a 2-core machine).
"""

import argparse
import heapq
import json
import os
import subprocess
import sys
import tempfile
import time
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


def run_costs(db: Path) -> list[tuple[str, str, float]]:
    """(sweep, method, wall s) of every run of the full protocol, from the store."""
    store = ResultStore(db, readonly=True)
    try:
        parts = [(sweep, store.job_rows(jobs, sweep)) for sweep, jobs in (
            ("friction", FULL.sweep_jobs()), (BICYCLE_SWEEP, bicycle_jobs(FULL)))]
    finally:
        store.close()
    return [(sweep, row["method"], float(row["metrics"]["wall_s"]))
            for sweep, rows in parts for row in rows]


def makespan(costs: list[float], workers: int) -> float:
    """Wall time of `costs` scheduled longest first, each on the worker free first."""
    free = [0.0] * workers
    for cost in sorted(costs, reverse=True):
        heapq.heappush(free, heapq.heappop(free) + cost)
    return max(free)


def timed_quick(backend: str) -> float:
    with tempfile.TemporaryDirectory() as folder:
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "diva.cli", "reproduce", "--quick", "--out", folder,
                        "--backend", backend, "--jobs", str(WORKERS_PER_MACHINE), "--json"],
                       check=True, capture_output=True, text=True,
                       env={**os.environ, "PYTHONWARNINGS": "ignore"})
        return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--db", type=Path, default=DOCS_STORE,
                        help="the store whose run times are read (default docs/results.sqlite)")
    parser.add_argument("--no-ray", action="store_true", help="skip part 2")
    args = parser.parse_args()
    costs = run_costs(args.db)
    out = sys.stdout.write
    out(header("Distributed runs", "docs/distributed.md")
        + f"## The full protocol on N machines\n\n"
        f"The wall time stored with each of the full protocol's {len(costs):,} runs in "
        f"`docs/results.sqlite` (`diva reproduce`), each measured with two workers on a "
        f"2-core machine by the code of the commit that ran it (the earlier runs by slower "
        f"code, on a slower machine: `docs/physics_floor.md` scales each class to this "
        f"code), summed per part:\n\n"
        f"| sweep | method | runs | wall s summed | longest run s |\n|---|---|---|---|---|\n")
    groups = defaultdict(list)
    for sweep, method, wall in costs:
        groups[(sweep, method)].append(wall)
    for (sweep, method), walls in sorted(groups.items()):
        out(f"| {sweep} | {method} | {len(walls)} | {sum(walls):.0f} | {max(walls):.1f} |\n")
    walls = [wall for _, _, wall in costs]
    total = sum(walls)
    slowest = max(costs, key=lambda cost: cost[2])
    longest = slowest[2]
    out(f"| all | | {len(walls)} | {total:.0f} | {longest:.1f} |\n\n"
        f"The runs scheduled longest first on N machines of {WORKERS_PER_MACHINE} workers "
        f"(each run on the worker free first; a run's cost as stored), against the bound no "
        f"schedule beats, max(summed ÷ workers, longest run):\n\n"
        f"| machines | workers | projected wall s | bound s | projected min |\n"
        f"|---|---|---|---|---|\n")
    for n in MACHINES:
        workers = n * WORKERS_PER_MACHINE
        span = makespan(walls, workers)
        bound = max(total / workers, longest)
        out(f"| {n} | {workers} | {span:.0f} | {bound:.0f} | {span / 60:.1f} |\n")
    out(f"\nOn one 2-core machine the runs alone take {makespan(walls, 2) / 60:.0f} min by "
        f"these costs (this code on this machine, estimated class by class: "
        f"`docs/physics_floor.md`). From "
        f"{total / longest / WORKERS_PER_MACHINE:.0f} machines on, the longest run "
        f"({longest:.0f} s, {slowest[0]} {slowest[1]}) bounds the runs' wall time; what is "
        f"left is the part no backend spreads: Fig. 1 and the oracle's solves in the "
        f"report, which run on the machine that drives the reproduction (the oracle's: "
        f"`docs/physics_floor.md`; the pages take seconds on a filled store).\n")
    if args.no_ray:
        return
    local, ray = timed_quick("local"), timed_quick("ray")
    out(f"\n## The quick protocol on Ray against joblib\n\n"
        f"`diva reproduce --quick --out <empty folder> --jobs {WORKERS_PER_MACHINE}` "
        f"(every part on a few runs), wall time of the whole command including the "
        f"interpreter's start, the local joblib backend first, then `--backend ray` (a "
        f"local Ray instance with {WORKERS_PER_MACHINE} workers, started by the command):"
        f"\n\n| backend | wall s |\n|---|---|\n| local (joblib) | {local:.1f} |\n"
        f"| ray (local instance) | {ray:.1f} |\n\n"
        f"Ray takes {ray - local:.0f} s more on this protocol, whose runs last seconds. "
        "The full protocol on Ray was not timed here.\n")
    print(json.dumps({"local_s": local, "ray_s": ray}), file=sys.stderr)


if __name__ == "__main__":
    main()
