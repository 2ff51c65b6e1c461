"""How far `diva reproduce` is from the raw physics of its runs (its floor).

    python benchmarks/physics_floor.py > docs/physics_floor.md

Seed 0 of every class of run of the full protocol (each sweep method at each friction and
SARSA budget, each bicycle table row) and one oracle solve are run again in this process,
one at a time, with a clock around every physics call: `mujoco.mj_step`, `mj_forward`,
`mujoco.rollout` (its Python wrapper included) and the Randløv bicycle's Euler step; a
call inside another is not counted twice. Each sample gives, on one core, the run's wall
time and the share of it spent in physics; its results are checked against its stored row
(every metric but the timings). A class's cost in the full protocol is the stored wall time
of all its runs (`docs/results.sqlite`) scaled by its sample's fresh ÷ stored wall time;
its physics, that cost times the sample's physics share. Seed 0 stands for its class: a
class whose runs differ in what they do (not only in how long) is estimated less well.
"""

import argparse
import functools
import json
import sys
import time
from collections import defaultdict
from pathlib import Path

import mujoco
import mujoco.rollout
from page import header  # benchmarks/: the import path

from diva.study.experiments import FULL
from diva.study.experiments.bicycle import SWEEP as BICYCLE_SWEEP
from diva.study.experiments.bicycle import bicycle_jobs
from diva.study.runs.jobs import result_changes
from diva.study.runs.store import ResultStore

DOCS_STORE = Path(__file__).resolve().parent.parent / "docs" / "results.sqlite"
WORKERS = 2  # the local backend's workers on a 2-core machine
FLOOR_GOAL = 1.5  # the protocol from an empty store, at most this many times its physics


class PhysicsClock:
    """Accumulates the wall time spent inside the wrapped physics calls (outermost only)."""

    def __init__(self):
        self.seconds = 0.0
        self._depth = 0

    def wrap(self, function):
        @functools.wraps(function)
        def timed(*args, **kwargs):
            if self._depth:
                return function(*args, **kwargs)
            self._depth += 1
            start = time.perf_counter()
            try:
                return function(*args, **kwargs)
            finally:
                self.seconds += time.perf_counter() - start
                self._depth -= 1
        return timed

    def install(self) -> None:
        from diva.tasks.randlov import RandlovBicycle

        mujoco.mj_step = self.wrap(mujoco.mj_step)
        mujoco.mj_forward = self.wrap(mujoco.mj_forward)
        mujoco.rollout.Rollout.rollout = self.wrap(mujoco.rollout.Rollout.rollout)
        RandlovBicycle._euler = self.wrap(RandlovBicycle._euler)




def sampled(clock: PhysicsClock, job) -> tuple[float, float, dict]:
    """(wall s, physics s, metrics) of one run."""
    physics, start = clock.seconds, time.perf_counter()
    metrics = job.run()
    return time.perf_counter() - start, clock.seconds - physics, metrics


def classes(store: ResultStore):
    """(part, label, seed-0 job, stored rows of every run of the class) of the full
    protocol, in the order `diva reproduce` runs them."""
    for part, jobs in (("sweep", FULL.sweep_jobs()), ("bicycle", bicycle_jobs(FULL))):
        sweep = "friction" if part == "sweep" else BICYCLE_SWEEP
        rows = store.job_rows(jobs, sweep)
        groups = defaultdict(list)
        for job, row in zip(jobs, rows, strict=True):
            groups[job.config_hash()].append((job, row))
        for members in groups.values():
            job = next(j for j, _ in members if j.seed == 0)
            if part == "sweep":
                label = f"{job.method}, friction {job.friction:g}"
                episodes = job.config().get("episodes")
                if job.method == "sarsa" and episodes != FULL.sarsa_episodes:
                    label += f", {episodes} episodes"
            else:
                config = job.config()
                label = f"{config['model']}, {config['recipe']} recipe, {config['method']}"
            yield part, label, job, [row for _, row in members]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--db", type=Path, default=DOCS_STORE,
                        help="the store holding the full protocol (default docs/results.sqlite)")
    args = parser.parse_args()
    store = ResultStore(args.db, readonly=True)
    try:
        work = list(classes(store))
    finally:
        store.close()
    clock = PhysicsClock()
    clock.install()
    from tqdm.auto import tqdm

    lines, parts = [], defaultdict(lambda: [0, 0.0, 0.0, 0.0])
    methods = defaultdict(lambda: [0, 0.0, 0.0, 0.0])
    same, differing = 0, []
    for part, label, job, rows in tqdm(work, desc="samples", file=sys.stderr):
        wall, physics, metrics = sampled(clock, job)
        stored0 = next(r for r in rows if r["seed"] == 0)
        # As the store holds them (JSON).
        changes = result_changes(stored0["metrics"], json.loads(json.dumps(metrics)))
        identical = not changes
        same += identical
        if not identical:
            differing.append(f"- {part}, {label}: " + ", ".join(
                f"{name} {a!r} -> {b!r}" for name, a, b in changes))
        stored = sum(r["metrics"]["wall_s"] for r in rows)
        cost = stored * wall / stored0["metrics"]["wall_s"]
        floor = cost * physics / wall
        lines.append(f"| {part} | {label} | {len(rows)} | {wall:.2f} | {physics:.2f} | "
                     f"{wall / physics:.2f} | {'yes' if identical else 'no'} | {stored:.0f} | "
                     f"{cost:.0f} | {floor:.0f} |\n")
        method = job.config()["method"]  # a bicycle row's method is in its config
        for group in (parts[part], methods[(part, method)]):
            group[0] += len(rows)
            group[1] += stored
            group[2] += cost
            group[3] += floor
    from diva.study.oracle import solve

    start, before = time.perf_counter(), clock.seconds
    oracle = solve(0.01, *FULL.oracle_grid)
    oracle_wall, oracle_physics = time.perf_counter() - start, clock.seconds - before
    n_oracle = len(FULL.frictions)
    out = sys.stdout.write
    out(header("The physics floor of `diva reproduce`", "docs/physics_floor.md")
        + "What the full protocol's runs cost against the raw physics inside them: seed 0 "
        "of every class of run rerun in "
        "one process, one at a time, with a clock around each physics call (`mj_step`, "
        "`mj_forward`, `mujoco.rollout` with its Python wrapper, the Randløv bicycle's "
        "Euler step). A class's cost in the protocol is the stored wall time of all its "
        "runs (`docs/results.sqlite`, two workers) scaled by its sample's fresh ÷ stored "
        "time; its physics is that cost times the sample's physics share. The machine's "
        "speed drifts between runs, so each number is one measurement.\n\n"
        "## Each class (seed 0)\n\n"
        "| part | class | runs | sample wall s | sample physics s | wall ÷ physics | "
        "results as stored | stored wall s (all runs) | estimated wall s | physics s |\n"
        "|---|---|---|---|---|---|---|---|---|---|\n")
    out("".join(lines))
    out(f"\n{same} of {len(lines)} samples give their stored results"
        + (": the others differ in (stored -> this run)\n\n" + "\n".join(differing) + "\n\n"
           if differing else ".\n\n")
        + "Per method, summed over its classes: the stored wall time against the physics "
        "inside it bounds what any change that keeps the physics could gain over the stored "
        "runs (stored ÷ physics):\n\n| part | method | runs | stored s | estimated s (this "
        "code) | physics s | stored ÷ estimated | stored ÷ physics (the most any change "
        "gains) |\n|---|---|---|---|---|---|---|---|\n")
    for (part, method), (runs, stored, cost, floor) in methods.items():
        out(f"| {part} | {method} | {runs} | {stored:.0f} | {cost:.0f} | {floor:.0f} | "
            f"{stored / cost:.2f}x | {stored / floor:.2f}x |\n")
    out(f"\n"
        f"The oracle (value iteration on {FULL.oracle_grid[0]} x {FULL.oracle_grid[1]} "
        f"states, its one-step transitions by `mujoco.rollout` on every core), friction "
        f"0.01: {oracle_wall:.1f} s, of it {oracle_physics:.1f} s physics "
        f"({oracle.iterations} iterations); the report solves {n_oracle} frictions.\n\n")
    oracle_cost, oracle_floor = n_oracle * oracle_wall, n_oracle * oracle_physics
    out("## The protocol\n\n"
        "Worker seconds summed per part (the oracle's are wall seconds: it runs on the "
        f"driver, its physics on every core); wall time on {WORKERS} workers is the summed "
        f"seconds ÷ {WORKERS} (the bound no schedule beats when no single run dominates):"
        "\n\n| part | runs | stored s | estimated s (this code) | physics s | estimated ÷ "
        "physics |\n|---|---|---|---|---|---|\n")
    total_cost = total_floor = 0.0
    for part, (runs, stored, cost, floor) in parts.items():
        out(f"| {part} | {runs} | {stored:.0f} | {cost:.0f} | {floor:.0f} | "
            f"{cost / floor:.2f} |\n")
        total_cost += cost / WORKERS
        total_floor += floor / WORKERS
    out(f"| report (oracle, {n_oracle} frictions) | - | - | {oracle_cost:.0f} | "
        f"{oracle_floor:.0f} | {oracle_cost / oracle_floor:.2f} |\n\n")
    total_cost += oracle_cost
    total_floor += oracle_floor
    out(f"On {WORKERS} workers: about **{total_cost / 60:.0f} min** estimated for this code "
        f"(Fig. 1's seconds aside), against a physics floor of **{total_floor / 60:.0f} min**"
        f" — the runs' physics alone, with every other cost at zero: "
        f"{total_cost / total_floor:.2f}x the floor. The goal (`docs/PERFORMANCE.md`, "
        f"measured there from an empty store) is {FLOOR_GOAL:g}x: "
        f"{FLOOR_GOAL * total_floor / 60:.0f} min, {(FLOOR_GOAL - 1) * total_floor:.0f} s "
        "for everything that is not physics.\n")
    sarsa = methods[("sweep", "sarsa")]
    out(f"\nThe samples ran one at a time with the other core idle, the stored runs two "
        f"at a time: the floor is the physics as measured alone. SARSA(λ)'s "
        f"stored runs took {sarsa[1]:.0f} s and hold {sarsa[3]:.0f} s of physics: a change "
        f"that keeps the physics gains at most {sarsa[1] / sarsa[3]:.1f}x over them. Only "
        f"less physics (fewer or cheaper "
        f"steps, e.g. the bicycle's 5 ms timestep of `docs/bicycle_timestep_balance.md`) "
        f"moves the floor.\n")
    print(json.dumps({"estimated_s": total_cost, "floor_s": total_floor}), file=sys.stderr)


if __name__ == "__main__":
    main()
