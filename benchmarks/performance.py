"""Regenerates docs/PERFORMANCE.md: the paper's protocol against its physics floor, and
where the time of its runs goes.

    python benchmarks/performance.py [--reproduce-json FILE --fresh-db DB
                                      --ray-json FILE --rerun-json FILE] > docs/PERFORMANCE.md

Runs, on an otherwise idle machine: benchmarks/lookahead.py on the hill car (alone and
with `--lockstep`) and the bicycle (30,000 steps, also at 5 and 10 ms timesteps), SARSA(λ)'s
100 training episodes against the raw `mj_step` calls of the same transitions, one sweep
job per method, and profiles of a bicycle episode and of the two slowest sweep jobs. About
5 minutes on a 2-core machine.

The paper's protocol's wall time: `--reproduce-json` takes what `diva reproduce
--experiment friction --experiment bicycle --out EMPTY --json` printed
(from an empty store), measured against its physics floor (benchmarks/physics_floor.py
is run too, about 3 minutes more); `--fresh-db` that run's database: each of its runs
against the same run in docs/results.sqlite (identical results? how much faster?);
`--ray-json` the same protocol from another empty store on `--backend ray`, `--rerun-json`
the protocol run again on the filled store.
"""

import argparse
import cProfile
import io
import json
import pstats
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from page import header  # benchmarks/: the import path

from diva.study.runs.jobs import result_changes

HERE = Path(__file__).resolve().parent
LOCKSTEP = 20  # episodes in lockstep: the hill car's evaluation episodes
ROUNDS = 3  # the short timings: each variant's best of this many runs, taken in turn
PROTOCOL = "diva reproduce --experiment friction --experiment bicycle"  # the floor's runs
FLOOR_GOAL = 1.5  # the protocol from an empty store, at most this many times its physics


def run_json(script: str, *args: str) -> dict:
    done = subprocess.run([sys.executable, str(HERE / script), *args], check=True,
                          capture_output=True, text=True)
    return json.loads(done.stdout)


def profile_lines(call, lines: int = 8) -> str:
    """The top `lines` functions of `call` by own time (no machine paths)."""
    profiler = cProfile.Profile()
    profiler.runcall(call)
    stream = io.StringIO()
    stats = pstats.Stats(profiler, stream=stream).strip_dirs()  # no machine paths in docs
    stats.sort_stats("tottime").print_stats(lines)
    text = [line for line in stream.getvalue().splitlines() if line.strip()]
    start = next(i for i, line in enumerate(text) if "ncalls" in line)
    return "\n".join(text[start:start + lines + 1])


def bicycle_episode(steps: int = 3000):
    import diva
    from diva.study.bicycle import MAX_STEPS, default_variant, learn

    config = default_variant("mujoco", steps=MAX_STEPS)
    learned = learn(config, 0)
    env = learned.task.env
    policy = diva.GreedyPolicy(env, learned.utility, depth=config.depth, hold=config.hold)
    _, controls = diva.action_table(env)

    def episode():
        time_step = env.reset()
        for _ in range(steps):
            time_step = env.step(controls[policy(time_step)])
            if time_step.last():
                time_step = env.reset()

    return episode


def sarsa_timing() -> dict:
    """SARSA(λ) at friction 0.01, seed 0, 100 episodes (its best of `ROUNDS`), and the raw
    `mj_step` calls of the same transitions (15 physics steps each)."""
    import mujoco

    from diva import tasks
    from diva.baselines import SarsaConfig, SarsaLambda

    best = np.inf
    for _ in range(ROUNDS):
        env = tasks.load("hill_car", "reach_top", {"friction": 0.01})
        learner = SarsaLambda(env, SarsaConfig(), seed=0)
        start = time.perf_counter()
        learner.train()
        best = min(best, time.perf_counter() - start)
    transitions = learner.transitions
    env.reset()
    model, data = env.physics.model.ptr, env.physics.data.ptr
    data.ctrl[:] = 1.0
    start = time.perf_counter()
    for _ in range(transitions):
        mujoco.mj_step(model, data, 15)
        if data.qpos[0] >= env.task.goal_position:
            env.reset()
            data.ctrl[:] = 1.0
    return {"run_s": best, "transitions": transitions, "floor_s": time.perf_counter() - start}


def store_comparison(fresh: Path) -> tuple[list[tuple], list[str]]:
    """Per (sweep, method), the committed store's runs against `fresh`'s (a `diva
    reproduce` from an empty store on this code): runs, wall s summed before and after,
    and how many runs' results (every metric but timings) are identical."""
    from diva.study.runs.store import ResultStore

    def rows(path):
        store = ResultStore(path, readonly=True)
        try:
            # Keyed by the run's key; its method read from its config (a bicycle row's
            # method column holds its task since the rows became `StoredJob`s).
            return {(sweep, r["config"].get("method", r["method"]), r["config_hash"],
                     r["seed"]): r
                    for sweep in ("friction", "bicycle") for r in store.rows(sweep, keys=True)}
        finally:
            store.close()

    before, after = rows(HERE.parent / "docs" / "results.sqlite"), rows(fresh)
    table, differing = {}, []
    for key, old in before.items():
        new = after.get(key)
        if new is None:
            continue
        part = table.setdefault(key[:2], [0, 0.0, 0.0, 0])
        part[0] += 1
        part[1] += old["metrics"]["wall_s"]
        part[2] += new["metrics"]["wall_s"]
        changed = result_changes(old["metrics"], new["metrics"])
        part[3] += not changed
        if changed:
            changes = ", ".join(f"{name} {a!r} -> {b!r}" for name, a, b in changed)
            where = f"friction {old['friction']} " if key[0] == "friction" else ""
            differing.append(f"{key[0]} {key[1]} {where}seed {key[3]}: {changes}")
    return [(*k, *v) for k, v in sorted(table.items())], differing


def sweep_jobs() -> tuple[list[tuple[str, float]], str, str]:
    from diva.study.runs.jobs import sweep_job

    rows = []
    for method in ("diva", "diva-mf", "diva-iter", "sarsa"):
        start = time.perf_counter()
        sweep_job(method, 0.01, 0).run()
        rows.append((method, time.perf_counter() - start))
    iteration = profile_lines(lambda: sweep_job("diva-iter", 0.01, 0).run())
    sarsa = profile_lines(lambda: sweep_job("sarsa", 0.01, 0).run())
    return rows, iteration, sarsa


def reproduce_rows(path: Path | None) -> tuple[str, float | None]:
    """The part table of a `diva reproduce --json` run, and its total (s)."""
    if path is None:
        return "", None
    done = json.loads(path.read_text())
    rows = "".join(f"| {name} | {seconds:.0f} |\n" for name, seconds in done["wall_s"].items())
    return ("| part | wall s |\n|---|---|\n" + rows
            + f"| total | {done['total_s']:.0f} |\n"), done["total_s"]


def bicycle_bound(b: dict) -> str:
    """What the raw physics alone leaves of the 15-s bicycle goal."""
    bound = b["raw_mj_step_us"] / 1e6 * 30000
    physics = (f"The bicycle's bound alone is {bound:.1f} s per 30,000 steps "
               f"({b['physics_steps_per_decision']} physics steps of "
               f"{1000 * b['timestep_s']:g} ms per decision)")
    if bound >= 15:
        return (physics + ": no look-ahead overhead cut reaches 15 s; only fewer physics "
                "steps would (a larger timestep, with the fidelity check the timestep "
                "needs, or a shorter hold).\n\n")
    return (physics + f": the episode's {b['episode_s'] - bound:.1f} s above it are the "
            "look-ahead's overhead and the real steps, what a cut to 15 s has to take "
            "from.\n\n")


def goal(met: bool) -> str:
    return "met" if met else "**not met**"


def physics_floor_s() -> float:
    """The paper's protocol's physics floor on this machine now
    (benchmarks/physics_floor.py, which prints it as JSON on stderr)."""
    done = subprocess.run([sys.executable, str(HERE / "physics_floor.py")], check=True,
                          capture_output=True, text=True)
    return json.loads(done.stderr.strip().splitlines()[-1])["floor_s"]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reproduce-json", type=Path,
                        help="the --json output of the paper's protocol from an empty store")
    parser.add_argument("--fresh-db", type=Path,
                        help="that run's results.sqlite: its runs against docs/results.sqlite")
    parser.add_argument("--ray-json", type=Path,
                        help="the same protocol from an empty store with --backend ray")
    parser.add_argument("--rerun-json", type=Path,
                        help="the same protocol again on the filled store (--json)")
    args = parser.parse_args()
    for flag in ("reproduce_json", "fresh_db", "ray_json", "rerun_json"):
        path = getattr(args, flag)
        if path is not None and not path.is_file():  # before ten minutes of timings
            parser.error(f"--{flag.replace('_', '-')}: no file {path}")
    # The hill car's decisions take ~0.2 ms, where this machine's speed drifts between
    # invocations: each variant is run ROUNDS times in turn and its fastest run kept
    # (each run's ratio is against its own raw mj_step).
    variants = {"batched": [], "lockstep": ["--lockstep", str(LOCKSTEP)]}
    best: dict[str, dict] = {}
    for _ in range(ROUNDS):
        for name, flags in variants.items():
            result = run_json("lookahead.py", "--task", "hill_car", *flags)
            if name not in best or result["decision_us"] < best[name]["decision_us"]:
                best[name] = result
    h, together = best["batched"], best["lockstep"]
    b = run_json("lookahead.py", "--task", "bicycle")
    coarse = {dt: run_json("lookahead.py", "--task", "bicycle", "--timestep", str(dt))
              for dt in (0.005, 0.01)}
    sarsa = sarsa_timing()
    jobs, iteration_profile, sarsa_profile = sweep_jobs()
    bike_profile = profile_lines(bicycle_episode())
    table, total = reproduce_rows(args.reproduce_json)
    floor = None if total is None else physics_floor_s()
    stores, differing = store_comparison(args.fresh_db) if args.fresh_db else ([], [])
    speedups = {(sweep, method): before / after
                for sweep, method, _, before, after, _ in stores}

    hill_utility = h["utility_us"] / h["raw_mj_step_us"]
    out = sys.stdout.write
    shown = {"--reproduce-json": "<its --json>", "--fresh-db": "<its results.sqlite>",
             "--ray-json": "<the Ray run's --json>", "--rerun-json": "<the rerun's --json>"}
    command = "python benchmarks/performance.py" + "".join(
        f" {flag} {shown[flag]}" for flag in shown
        if getattr(args, flag[2:].replace("-", "_")) is not None)  # no machine paths
    out(header("Performance", "docs/PERFORMANCE.md", command=command, about=
               "The hill car's look-ahead timings are each variant's best of "
               f"{ROUNDS} runs taken in turn, as this machine's speed drifts between runs. "
               "Every speed change keeps results bit-identical by seed "
               "(`tests/test_speed.py`, `tests/test_lockstep.py`, `tests/test_sarsa.py`"
               + ("; the stored runs against a fresh reproduction: the last section)."
                  if args.fresh_db else ").")))
    out("## Goals\n\n| goal | measured | |\n|---|---|---|\n")
    if total is None:
        out(f"| the paper's protocol from an empty store ≤ {FLOOR_GOAL:g}x its physics floor "
            "| not measured in this run (it takes `--reproduce-json` of a fresh run; the "
            "estimate from stored costs: `docs/physics_floor.md`) | |\n")
    else:
        out(f"| the paper's protocol from an empty store ≤ {FLOOR_GOAL:g}x its physics floor "
            f"| {total / 60:.0f} min against {floor / 60:.0f} min ({total / floor:.2f}x) | "
            f"{goal(total <= FLOOR_GOAL * floor)} |\n")
    ray_table, ray_total = reproduce_rows(args.ray_json)
    if ray_total is not None:
        out(f"| (no goal) the same on Ray, two local workers | {ray_total / 60:.0f} min "
            f"({ray_total / floor:.2f}x the floor) | |\n")
    if args.rerun_json is not None:
        rerun = reproduce_rows(args.rerun_json)[1]
        out(f"| a rerun of it on the filled store ≤ 60 s | {rerun:.0f} s | "
            f"{goal(rerun <= 60)} |\n")
    for method in ("sarsa", "diva-iter"):
        if ("friction", method) in speedups:
            out(f"| (no goal) the sweep's {method} runs, stored ÷ fresh wall s over the same "
                f"runs | {speedups['friction', method]:.2f}x | |\n")
    ratio = together["ratio_to_raw_mj_step"]
    out(f"| hill-car decision ÷ raw `mj_step` ≤ 1.3 in lockstep ({LOCKSTEP} episodes), per "
        f"episode | {ratio:.2f} | {goal(ratio <= 1.3)} |\n")
    out(f"| 30,000-step MuJoCo bicycle episode, default look-ahead, one core ≤ 15 s | "
        f"{b['episode_s']:.1f} s | {goal(b['episode_s'] <= 15)} |\n"
        f"| look-ahead ÷ raw `mj_step` of the same physics steps ≤ 1.3, hill car | "
        f"{h['ratio_to_raw_mj_step']:.2f} | {goal(h['ratio_to_raw_mj_step'] <= 1.3)} |\n"
        f"| the same, MuJoCo bicycle | {b['ratio_to_raw_mj_step']:.2f} | "
        f"{goal(b['ratio_to_raw_mj_step'] <= 1.3)} |\n"
        f"| utility scoring ≤ 0.5 of the physics time per decision, hill car | "
        f"{hill_utility:.2f} | {goal(hill_utility <= 0.5)} |\n"
        f"| the same, MuJoCo bicycle | {b['utility_share_of_physics']:.2f} | "
        f"{goal(b['utility_share_of_physics'] <= 0.5)} |\n\n"
        "The raw physics inside the full protocol's runs, measured run class by run class: "
        "`docs/physics_floor.md` (`python benchmarks/physics_floor.py`).\n\n")
    out(f"SARSA(λ)'s floor: its {sarsa['transitions']:,} transitions at friction 0.01 (100 "
        f"episodes, seed 0) as raw `mj_step(15)` calls take {sarsa['floor_s']:.2f} s "
        f"({1e6 * sarsa['floor_s'] / sarsa['transitions']:.0f} µs each); the run takes "
        f"{sarsa['run_s']:.2f} s ({1e6 * sarsa['run_s'] / sarsa['transitions']:.0f} µs).\n\n")
    out("## Look-ahead against the raw `mj_step` bound\n\n"
        "| task | physics steps per decision | decision µs | decisions/s | raw mj_step µs "
        "(same steps) | ratio | utility µs | command |\n|---|---|---|---|---|---|---|---|\n"
        f"| hill car, depth 1 | {h['physics_steps_per_decision']} | {h['decision_us']:.0f} | "
        f"{h['decisions_per_s']:.0f} | {h['raw_mj_step_us']:.0f} | "
        f"{h['ratio_to_raw_mj_step']:.2f} | {h['utility_us']:.0f} | "
        "`python benchmarks/lookahead.py --task hill_car` |\n"
        f"| MuJoCo bicycle, depth 1, hold 5 | {b['physics_steps_per_decision']} | "
        f"{b['decision_us']:.0f} | {b['decisions_per_s']:.0f} | "
        f"{b['raw_mj_step_us']:.0f} | {b['ratio_to_raw_mj_step']:.2f} | "
        f"{b['utility_us']:.0f} | `python benchmarks/lookahead.py --task bicycle` |\n\n"
        + bicycle_bound(b))
    out("## Larger physics timesteps on the MuJoCo bicycle (not the default)\n\n"
        "The same utility and look-ahead with the model's 2 ms timestep replaced (the "
        "utility learned at 2 ms); what a larger timestep changes in the physics: "
        "`docs/bicycle_timestep.md` (`python benchmarks/bicycle_timestep.py`).\n\n"
        "| timestep | physics steps per decision | decision µs | 30,000-step episode s | "
        "command |\n|---|---|---|---|---|\n"
        f"| 2 ms (default) | {b['physics_steps_per_decision']} | {b['decision_us']:.0f} | "
        f"{b['episode_s']:.1f} | `python benchmarks/lookahead.py --task bicycle` |\n"
        + "".join(f"| {dt * 1000:g} ms | {r['physics_steps_per_decision']} | "
                  f"{r['decision_us']:.0f} | {r['episode_s']:.1f} | `{r['command']}` |\n"
                  for dt, r in coarse.items()) + "\n")
    out("## One sweep job per method (friction 0.01, seed 0)\n\n"
        "| method | wall s |\n|---|---|\n"
        + "".join(f"| {method} | {seconds:.1f} |\n" for method, seconds in jobs)
        + "\nWhere the time goes, by own time (cProfile):\n\n"
          "diva-iter (three exact-ranker fits on up to ~6,000 pairs):\n\n```\n"
        + iteration_profile + "\n```\n\nsarsa (100 training episodes through raw steps, "
          "`diva.stepping`):\n\n```\n" + sarsa_profile + "\n```\n\n")
    out("## A MuJoCo bicycle episode (3,000 steps, default look-ahead)\n\n```\n"
        + bike_profile + "\n```\n\n")
    if table:
        out("\n## `diva reproduce` from an empty store\n\n"
            f"Wall time per part of the paper's protocol (`{PROTOCOL} --out <empty folder>`, "
            "both cores, the local joblib backend):\n\n" + table)
    if ray_table:
        out("\nThe same with `--backend ray` (a local Ray instance, two workers), from "
            "another empty store:\n\n" + ray_table)
    if stores:
        same, runs = sum(row[5] for row in stores), sum(row[2] for row in stores)
        out("\n## The stored runs against that fresh run\n\n"
            "Each run of `docs/results.sqlite` (made by the code before these changes) "
            "against the same run of the fresh reproduction (wall s summed over the runs, "
            f"two workers both times; results: every metric but the timings). {same:,} of "
            f"{runs:,} runs identical. The stored times were measured in an earlier run, not "
            "side by side with the fresh one, so the machine's load differed: a method no "
            "change touched shows by how much.\n\n"
            "| sweep | method | runs | stored wall s | fresh wall s | speed-up | identical |\n"
            "|---|---|---|---|---|---|---|\n"
            + "".join(f"| {sweep} | {method} | {n} | {before:.0f} | {after:.0f} | "
                      f"{before / after:.2f}x | {same_n}/{n} |\n"
                      for sweep, method, n, before, after, same_n in stores))
        if differing:
            out("\nRuns whose results differ (metric names):\n\n"
                + "".join(f"- {line}\n" for line in differing))


if __name__ == "__main__":
    main()
