"""The sampling planner (`diva.planning`) beside the greedy look-ahead, and its cost.

    python benchmarks/planner_study.py swingups > docs/planning.md
    python benchmarks/planner_study.py cost    >> docs/planning.md
    python benchmarks/planner_study.py standing >> docs/planning.md
    python benchmarks/planner_study.py widened >> docs/planning.md
    python benchmarks/planner_study.py two_actuators >> docs/planning.md

`swingups`: cartpole swingup and acrobot swingup, the same utility (the suite default:
`diva suite DOMAIN swingup`, learned at seed 100) under the greedy held look-ahead and
under predictive sampling (default sizes: 32 plans of 50 control steps, 5 knots, scored
by U at the plan's end), ten episodes, seeds 100-109; each row names its `diva suite`
command. `cost`: one planning step's wall time beside the raw cost of its samples x
horizon physics steps through `mujoco.rollout` alone, split into rollout, state vectors
and utility, for 0 (calling thread), 1 and 2 rollout threads. `standing`: walker/stand
and hopper/stand, DIVA with the sampling planner beside the same planner scoring the
suite's reward, and the random policy. `widened`: the standing recipe with each sequence
run to its length, zero-torque falls beside the random ones and the horizontal position
left out of U, the length and the features also taken back alone on the walker.
`two_actuators`: reacher and point mass, the suite default utility under the greedy
look-ahead and under predictive sampling.
"""

import argparse
import dataclasses
import platform
import sys
import time

import mujoco
import numpy as np
from joblib import delayed

from diva.features import state_names
from diva.planning import SamplingPlanner
from diva.study import parallel, pipeline
from diva.study.suite import (
    SuiteTask,
    make_suite_env,
    paper_config,
    suite_run,
)
from diva.study.suite import command_line as command  # the `diva suite` line of a config


def _run(config):
    start = time.perf_counter()
    result, _ = suite_run(config)
    return config, result, time.perf_counter() - start


SWINGUPS = (("cartpole", "swingup"), ("acrobot", "swingup"))
PLANNERS = ({"planner": "greedy"}, {"planner": "sampling"},
            {"planner": "sampling", "plan_score": "path"})


def swingups() -> str:
    rows = []
    for domain, task in SWINGUPS:
        for changes in PLANNERS:
            config = paper_config(domain=domain, task=task, seed=100, **changes)
            print(command(config), file=sys.stderr, flush=True)
            start = time.perf_counter()
            result, _ = suite_run(config)
            wall = time.perf_counter() - start
            s = result["summary"]
            rows.append(f"| `{command(config)}` | {s['mean_return']:.0f} ± {s['sd_return']:.0f}"
                        f" | {s['reached']}/{s['held']} | "
                        f"{result['timings']['evaluate_s'] / 10_000 * 1e3:.1f} | {wall:.0f} |")
    return ("# The sampling planner beside the greedy look-ahead\n\n"
            "Made by `python benchmarks/planner_study.py swingups`. The same utility per task "
            "(the suite default recipe and ranker, seed 100) under each planner; ten "
            "episodes, seeds 100-109; return = the suite's own episode return. *Greedy*: "
            "the held look-ahead over the 3-per-actuator action table (each action held 20 "
            "steps). *Sampling*: predictive sampling over continuous controls (32 plans of "
            "50 control steps, 5 knots, noise 0.5 of the half range, warm-started from the "
            "shifted best plan), scored by U at the plan's end or by its mean along the "
            "plan (`--plan-score path`: U at the end of each knot's 10 steps, averaged).\n\n"
            "| command | return (mean ± sd) | reached / held | ms per decision | wall s |\n"
            "|---|---|---|---|---|\n" + "\n".join(rows) + "\n" + _machine())


STANDING = (("walker", "stand"), ("hopper", "stand"))
TWO_ACTUATORS = (("reacher", "easy"), ("point_mass", "easy"))


def two_actuators() -> str:
    """Reacher and point mass (two actuators each): the suite default utility under the
    greedy look-ahead and under predictive sampling, rows two at a time."""
    configs = [paper_config(domain=d, task=t, seed=100, **changes)
               for d, t in TWO_ACTUATORS for changes in PLANNERS[:2]]
    rows = []
    for config, result, wall in parallel(delayed(_run)(c) for c in configs):
        s = result["summary"]
        steps = sum(e["steps"] for e in result["episodes"])
        rows.append(f"| `{command(config)}` | {s['mean_return']:.0f} ± {s['sd_return']:.0f}"
                    f" | {s['reached']}/{s['held']} | "
                    f"{result['timings']['evaluate_s'] / steps * 1e3:.1f} | {wall:.0f} |")
    return ("\n## Two actuators: reacher and point mass\n\n"
            "Made by `python benchmarks/planner_study.py two_actuators` (rows two at a "
            "time, so the per-decision times are shared-core times). The suite default "
            "utility of each task (seed 100, docs/suite_tasks.md: the tasks' hooks from "
            "the generic adapter) under the greedy held look-ahead (9 actions, each held 20 "
            "steps) and under predictive sampling (the default sizes, scored by U at the "
            "plan's end); ten episodes, seeds 100-109. The reward planner of "
            "docs/suite_tasks.md returns 986 (reacher) and 816 (point mass).\n\n"
            "| command | return (mean ± sd) | reached / held | ms per decision | wall s |\n"
            "|---|---|---|---|---|\n" + "\n".join(rows) + "\n" + _machine())


# The standing recipe: random torques from perturbed standing poses, each sequence until
# the standing region is left; the sampling planner over 20 control steps.
STAND = {"recipe": "goal", "random_mss": 100, "mss_length": 200, "planner": "sampling",
         "horizon": 20, "knots": 4}
# Chosen on selection seeds 0-2 (3 episodes each) among sequence lengths 40, 60 and 120,
# with and without the zero-torque falls and the left-right leg swap (docs/planning.md).
WIDE = {"until": "length", "mss_length": 40, "neutral_mss": 10}


def standing() -> str:
    rows = []
    for domain, task in STANDING:
        for method in ("diva", "reward", "random"):
            changes = STAND if method != "random" else {}
            config = paper_config(domain=domain, task=task, seed=100, method=method, **changes)
            print(command(config), file=sys.stderr, flush=True)
            start = time.perf_counter()
            result, _ = suite_run(config)
            s = result["summary"]
            used = f"{result['transitions']:,}" if "transitions" in result else "—"
            rows.append(f"| `{command(config)}` | {s['mean_return']:.0f} ± {s['sd_return']:.0f}"
                        f" | {s['reached']}/{s['held']} | {used} | "
                        f"{time.perf_counter() - start:.0f} |")
    return ("\n## Standing up the walker and the hopper\n\n"
            "Made by `python benchmarks/planner_study.py standing`. `dm_control.suite` "
            "walker/stand and hopper/stand through the generic adapter with three "
            "declarations (`diva.tasks.suite.DECLARED`: the goal region is the task's own "
            "standing terms — the walker's torso at least 1.2 m high and within 25 degrees "
            "of upright, the hopper's torso 0.6 to 2 m above its foot —, the target the "
            "model's standing pose at rest, goal states that pose perturbed). DIVA: 100 "
            "sequences of random torques from perturbed standing poses, each until the "
            "standing region is left; RankSVM (the suite default); predictive sampling over "
            "the continuous torques (32 plans of 20 control steps, 4 knots) scored by U at "
            "the plan's end. *Reward*: the same planner scoring the suite's reward summed "
            "over the plan. *Random*: uniform random actions of the 3-per-actuator table. "
            "Ten episodes, seeds 100-109, the suite's own starts (random joint angles, "
            "dropped); return = the suite's episode return; reached / held: the standing "
            "region entered at some step / occupied at the last step.\n\n"
            "| command | return (mean ± sd) | reached / held | transitions DIVA used | "
            "wall s |\n|---|---|---|---|---|\n" + "\n".join(rows) + "\n" + _machine())


def _all_but(domain: str, task: str, left_out: str) -> tuple[str, ...]:
    names = state_names(make_suite_env(paper_config(domain=domain, task=task)).task)
    return tuple(name for name in names if name != left_out)


def widened() -> str:
    """The standing recipe widened: each sequence runs its length (the fall and what
    follows it), zero-torque falls beside the random ones, the horizontal position left
    out of U; the first and the last taken back alone on the walker."""
    configs = []
    for domain, task in STANDING:
        kept = _all_but(domain, task, "rootx")
        wide = paper_config(domain=domain, task=task, seed=100,
                           **{**STAND, **WIDE, "features": kept})
        configs.append(wide)
        if domain == "walker":
            configs += [dataclasses.replace(wide, features=None),
                        dataclasses.replace(wide, until="fall")]
    for config in configs:
        print(command(config), file=sys.stderr, flush=True)
    rows = []
    for config, result, wall in parallel(delayed(_run)(c) for c in configs):
        s = result["summary"]
        rows.append(f"| `{command(config)}` | {s['mean_return']:.0f} ± {s['sd_return']:.0f}"
                    f" | {s['reached']}/{s['held']} | {result['transitions']:,} | "
                    f"{wall:.0f} |")
    return ("\n## The standing recipe widened\n\n"
            "Made by `python benchmarks/planner_study.py widened` (its rows run two at a "
            "time). The recipe above with three changes: each sequence runs its "
            f"{WIDE['mss_length']} control steps (`--until length`: the fall and what "
            "follows it, where the recipe above stopped each at leaving the standing "
            "region, about 6 steps), "
            f"{WIDE['neutral_mss']} zero-torque falls from perturbed standing poses "
            "beside the 100 random-torque ones (`--neutral-mss`), and the horizontal "
            "position `rootx` left out of U (`--features`: no standing value depends on it; "
            "tried because the rankers scale each component to the range the sequences "
            "cover, which for `rootx` is a few centimetres). On the walker the length and "
            "the features are also taken back alone. The same planner, seeds and "
            "yardsticks as the table above (reward planner: walker 766 ± 345, hopper "
            "11 ± 19; random: 143 ± 17, 3 ± 7).\n\n"
            "| command | return (mean ± sd) | reached / held | transitions DIVA used | "
            "wall s |\n|---|---|---|---|---|\n" + "\n".join(rows) + "\n" + _machine())


def _timed(call, repeats: int) -> float:
    call()  # warm: pools and buffers built
    start = time.perf_counter()
    for _ in range(repeats):
        call()
    return (time.perf_counter() - start) / repeats


def cost() -> str:
    config = paper_config(domain="cartpole", task="swingup", seed=100)
    env = make_suite_env(config)
    utility = pipeline.learn(SuiteTask(config, env), config.ranking).utility
    env.reset()
    rows = []
    for threads in (0, 1, 2):
        planner = SamplingPlanner(env, utility, nthread=threads, seed=0)
        plans = np.clip(planner.nominal + np.random.default_rng(0).normal(
            0, 0.5, (planner.samples, *planner.nominal.shape)), planner.low, planner.high)
        repeats = 30
        decision = _timed(planner.plan, repeats)
        physics = _timed(lambda p=planner, x=plans: p.rollout(x), repeats)
        finals = planner.rollout(plans)[:, -1]
        vectors = _timed(lambda p=planner, x=finals: p.state_vectors(x), repeats)
        states = planner.state_vectors(finals)
        scoring = _timed(lambda x=states: utility.decision_function(x), repeats)
        steps = planner.samples * planner.horizon * planner.n_sub_steps
        model, data = env.physics.model.ptr, mujoco.MjData(env.physics.model.ptr)
        raw = _timed(lambda m=model, d=data, n=steps: mujoco.mj_step(m, d, n), 5)
        rows.append(f"| {threads} | {steps:,} | {decision * 1e3:.2f} | {physics * 1e3:.2f} | "
                    f"{vectors * 1e3:.2f} | {scoring * 1e3:.2f} | {raw * 1e3:.2f} | "
                    f"{decision / physics:.2f} | {1 / decision:.0f} |")
        planner.close()
    return ("\n## What a planning step costs\n\n"
            "Made by `python benchmarks/planner_study.py cost`. Cartpole swingup, the "
            "default sizes (32 plans x 50 control steps, scored by U at the end), the "
            "utility learned at seed 100 (its support vectors scored on the 32 leaves). "
            "*Rollout*: the one `mujoco.rollout` call of 32 plans (inputs built, states "
            "read back); *raw physics*: the same number of `mj_step`s in one C call on one "
            "`MjData`; *decision ÷ rollout* is the planner's overhead over its physics. Mean "
            "of 30 decisions after one warm-up, milliseconds.\n\n"
            "| rollout threads | physics steps per decision | decision ms | rollout ms | "
            "state vectors ms | utility ms | raw physics ms (one thread) | decision ÷ "
            "rollout | decisions per s |\n|---|---|---|---|---|---|---|---|---|\n"
            + "\n".join(rows) + "\n" + _machine())


def _machine() -> str:
    import os

    return (f"\nMachine: {platform.machine()}, {os.cpu_count()} cores, Python "
            f"{platform.python_version()}, MuJoCo {mujoco.__version__}.\n")


PARTS = {"swingups": swingups, "cost": cost, "standing": standing, "widened": widened,
         "two_actuators": two_actuators}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("part", choices=sorted(PARTS))
    args = parser.parse_args()
    sys.stdout.write(PARTS[args.part]())


if __name__ == "__main__":
    main()
