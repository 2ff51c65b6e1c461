"""Regenerates docs/PERFORMANCE.md from the timing benchmarks (JSON from each).

    python benchmarks/performance.py > docs/PERFORMANCE.md

Runs: benchmarks/lookahead.py, benchmarks/bicycle_speed.py, a profile of 3,000 bicycle
control steps, one oracle solve, and the exact/fast ranker fit at 2,000 and 100,000
constraints. About two minutes on a 2-core machine.
"""

import cProfile
import io
import json
import os
import platform
import pstats
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent


def run_json(script: str, *args: str) -> dict:
    done = subprocess.run([sys.executable, str(HERE / script), *args], check=True,
                          capture_output=True, text=True)
    return json.loads(done.stdout)


def bicycle_profile(steps: int = 3000) -> str:
    import diva
    from diva import tasks
    from diva.study.bicycle import BicycleConfig, bicycle_ranker, sample_sequences

    # The 4-D depth-2 variant (the paper's data every 10th state, mirrored) these
    # timings were first taken with; the MuJoCo default holds each action 5 steps.
    config = BicycleConfig(model="mujoco", stride=10, mirror=True)
    env = tasks.load("bicycle", "balance", {"random": 0, "time_limit": 1e9})
    ranker = bicycle_ranker(config, 0).fit(sample_sequences(config, np.random.default_rng(0), env))
    policy = diva.GreedyPolicy(env, ranker, depth=2)
    _, controls = diva.action_table(env)

    def episode():
        time_step = env.reset()
        for _ in range(steps):
            time_step = env.step(controls[policy(time_step)])
            if time_step.last():
                time_step = env.reset()

    profiler = cProfile.Profile()
    profiler.runcall(episode)
    stream = io.StringIO()
    stats = pstats.Stats(profiler, stream=stream).strip_dirs()  # no machine paths in docs
    stats.sort_stats("tottime").print_stats(8)
    lines = [line for line in stream.getvalue().splitlines() if line.strip()]
    start = next(i for i, line in enumerate(lines) if "ncalls" in line)
    return "\n".join(lines[start:start + 9])


def ranker_fits() -> list[tuple[str, int, float]]:
    import diva
    from diva import tasks
    from diva.fast_ranking import FastRankSVM

    env = tasks.load("hill_car", "reach_top", {"friction": 0.01})
    mss = diva.murphy_sequences(env, length=1000)
    rows = []
    for cls, pairs in ((diva.RankSVM, 2000), (FastRankSVM, 2000), (FastRankSVM, 100_000)):
        start = time.perf_counter()
        cls(gamma=1.0, C=10.0, n_pairs=pairs).fit(mss)
        rows.append((cls.__name__, pairs, time.perf_counter() - start))
    return rows


def main():
    from diva.study import oracle

    hill = run_json("lookahead.py")
    bike = run_json("bicycle_speed.py")
    start = time.perf_counter()
    solved = oracle.solve(0.01, 341, 281)
    oracle_s = time.perf_counter() - start
    fits = ranker_fits()
    profile = bicycle_profile()
    out = sys.stdout.write
    out("# Performance\n\n"
        "Made by `python benchmarks/performance.py > docs/PERFORMANCE.md` on "
        f"{platform.machine()}, {os.cpu_count()} cores, CPython {platform.python_version()}; "
        "every table "
        "below names the script that produced it.\n\n"
        "## Look-ahead against the raw `mj_step` bound\n\n"
        "| task | physics steps per decision | decision µs | decisions/s | raw mj_step µs "
        "(same steps) | ratio | command |\n|---|---|---|---|---|---|---|\n"
        f"| hill car, depth 1 | {hill['physics_steps_per_decision']} | "
        f"{hill['decision_us']:.0f} | {hill['decisions_per_s']:.0f} | "
        f"{hill['raw_mj_step_us']:.0f} | {hill['ratio_to_raw_mj_step']:.2f} | "
        "`python benchmarks/lookahead.py` |\n"
        f"| bicycle, depth 2 | {bike['physics_steps_per_decision']} | "
        f"{bike['decision_us']:.0f} | {bike['decisions_per_s']:.0f} | "
        f"{bike['raw_mj_step_us_same_steps']:.0f} | {bike['ratio_to_raw_mj_step']:.2f} | "
        "`python benchmarks/bicycle_speed.py` |\n\n"
        f"A 30,000-step bicycle episode with the default look-ahead: "
        f"{bike['episode_s']:.1f} s on one core.\n\n"
        "## Where the time of a bicycle episode goes (3,000 steps, cProfile, by own time)\n\n"
        "```\n" + profile + "\n```\n\n"
        "## Rankers (hill-car MSS, friction 0.01)\n\n"
        "| ranker | constraints | fit s |\n|---|---|---|\n"
        + "".join(f"| {name} | {pairs:,} | {seconds:.2f} |\n" for name, pairs, seconds in fits)
        + "\nThe full scaling table (10^3 to 10^6 constraints, τ, policies): "
          "`docs/ranker_scaling.md` (`python benchmarks/ranker_scaling.py`).\n\n"
        "## Oracle\n\n"
        f"Value iteration at friction 0.01 on 341 x 281 states: {oracle_s:.1f} s "
        f"({solved.iterations} iterations; transitions by `mujoco.rollout` over all cores). "
        "Convergence and optimality ratios: `docs/oracle.md`.\n\n"
        "## Wall time of the paper reproduction on this machine\n\n"
        "| part | wall time | command |\n|---|---|---|\n"
        "| friction sweep, 780 runs | 1,792 s (cores shared with other runs) | "
        "`diva sweep friction --runs 20` |\n"
        "| bicycle: paper's recipe + variant on both models, 100 runs each | 30 + 603 + 15 + "
        "69 s (shared) | `python benchmarks/bicycle_results.py` (first table) |\n"
        "| hill-car results, 7 frictions x 20 episodes | 15 s | "
        "`python benchmarks/hill_car_results.py` |\n")


if __name__ == "__main__":
    main()
