"""The bicycle study on both models: default, ablation, recovery, diagnosis, model-free.

(The passive bicycle's fidelity moved into the package: `diva reproduce --experiment
bicycle-fidelity`, `diva.study.experiments.bicycle_fidelity`.)

    python benchmarks/bicycle_study.py default   > docs/bicycle_default.md
    python benchmarks/bicycle_study.py ablation  > docs/bicycle_ablation.md
    python benchmarks/bicycle_study.py recovery  > docs/bicycle_recovery.md
    python benchmarks/bicycle_study.py diagnosis > docs/bicycle_diagnosis.md
    python benchmarks/bicycle_study.py model-free > docs/bicycle_model_free.md
    python benchmarks/bicycle_study.py agreement > docs/bicycle_agreement.md
    python benchmarks/bicycle_study.py hold      > docs/bicycle_hold.md
    python benchmarks/bicycle_study.py mf-goal   > docs/bicycle_mf_goal.md
    python benchmarks/bicycle_study.py timestep  > docs/bicycle_timestep_balance.md

Every run learns its own utility from fresh MSS (seeded by the run's seed) and balances
for up to `--steps` control steps. Each part uses its own seed block, none of which was
used while choosing the MuJoCo default (the trial that chose it used seeds 300-319):
default 1000+, ablation 2000+, recovery 3000+, model-free and agreement 4000+,
diagnosis 5000+, mf-goal 9400+ (its variants were screened on 9100+, 9200+ and 9300+; the
recipes checked again on 9500+ and 9600+). A table row names the `diva bicycle` command
that reproduces it.
"""

import argparse
import dataclasses
import json
import math
import os
import platform
import sys
import time

import numpy as np

from diva import tasks
from diva.baselines import discrete_steering
from diva.evaluation import evaluate
from diva.lookahead import GreedyPolicy, LookAhead
from diva.qutility import model_based_agreement
from diva.simulator import MuJoCoSimulator
from diva.study.bicycle import (
    BicycleConfig,
    command_line,
    default_variant,
    learn,
    make_env,
    model_free_variant,
    run_many,
)
from diva.tasks.randlov import RandlovBicycle

HEADER = ("| command | balanced | median steps | label truthfulness | MSS states (first "
          "run) | wall s |\n|---|---|---|---|---|---|\n")


def command(config: BicycleConfig, runs: int, seed: int, recipe: str = "diva") -> str:
    return command_line(config, recipe, runs, seed)


def row(config: BicycleConfig, runs: int, seed: int, recipe: str = "diva",
        label: str | None = None) -> str:
    result = run_many(config, runs, seed=seed)
    s = result["summary"]
    text = command(config, runs, seed, recipe)
    print(f"{text}: {s['balanced']}/{runs} ({s['wall_s']:.0f} s)", file=sys.stderr)
    name = f"{label}: `{text}`" if label else f"`{text}`"
    return (f"| {name} | {s['balanced']}/{runs} | {s['median_steps']:g} | "
            f"{s['label_truthfulness']:.2f} | {result['episodes'][0]['mss_states']} | "
            f"{s['wall_s']:.0f} |\n")


def part_default(args, out):
    runs, steps = args.runs or 100, args.steps or 30000
    out(f"Runs balanced for {steps:,} control steps ({runs} runs, seeds from 1000).\n\n"
        + HEADER)
    config = default_variant("mujoco", steps=steps)
    if args.from_json:  # the CLI's own output for exactly this command
        with open(args.from_json) as handle:
            result = json.load(handle)
        if result["summary"]["runs"] != runs or result["episodes"][0]["seed"] != 1000:
            raise SystemExit(f"{args.from_json} is not the output of that command")
        s = result["summary"]
        out(f"| `{command(config, runs, 1000)}` (its `--json` output) | {s['balanced']}/"
            f"{s['runs']} | {s['median_steps']:g} | {s['label_truthfulness']:.2f} | "
            f"{result['episodes'][0]['mss_states']} | {s['wall_s']:.0f} |\n")
    else:
        result = run_many(config, runs, seed=1000)
        s = result["summary"]
        out(f"| `{command(config, runs, 1000)}` | {s['balanced']}/{s['runs']} | "
            f"{s['median_steps']:g} | {s['label_truthfulness']:.2f} | "
            f"{result['episodes'][0]['mss_states']} | {s['wall_s']:.0f} |\n")
    episodes = result["episodes"]
    fell = [(e["seed"], e["steps"]) for e in episodes if not e["success"]]
    out(row(BicycleConfig(model="mujoco", steps=steps), runs, 1000, recipe="paper",
            label="paper's recipe"))
    out("\nMuJoCo default, per run (median): learning "
        f"{np.median([e['learn_s'] for e in episodes]):.1f} s, balancing "
        f"{np.median([e['balance_s'] for e in episodes if e['success']] or [0]):.1f} s for a "
        "balanced run (wall clock of one worker; the cores were shared with other jobs). "
        f"Runs that fell (seed, steps): {fell or 'none'}.\n")
    cross = args.cross_runs
    out(f"\nOne variant for both models? Each model's default on the other ({cross} runs, "
        "seeds from 1000; Randløv's own default balanced 100/100 in "
        "`docs/bicycle_results.md`):\n\n" + HEADER)
    mujoco, randlov = default_variant("mujoco", steps=steps), default_variant("randlov")
    out(row(dataclasses.replace(mujoco, model="randlov"), cross, 1000,
            label="the MuJoCo default on Randløv's equations"))
    out(row(dataclasses.replace(randlov, model="mujoco", steps=steps), cross, 1000,
            label="Randløv's default on the MuJoCo bicycle"))


def part_ablation(args, out):
    runs, steps, seed = args.runs or 10, args.steps or 10000, 2000
    base = default_variant("mujoco", steps=steps)
    out(f"MuJoCo bicycle, {runs} runs of up to {steps:,} steps each (seeds from {seed}); "
        "one change to the default per row.\n\n" + HEADER)
    out(row(base, runs, seed, label="default"))
    variants = [
        ("4-D input (θ, ω, θ̇, ω̇)", dict(features=None)),
        ("no mirror", dict(mirror=False)),
        ("20 sequences", dict(mss=20)),
        ("50 sequences", dict(mss=50)),
        ("depth 1, hold 1", dict(hold=1)),
        ("depth 1, hold 3", dict(hold=3)),
        ("depth 2, hold 3", dict(depth=2, hold=3)),
        ("the paper's look-ahead (depth 2, hold 1)", dict(depth=2, hold=1)),
        ("γ 10, C 1 (the Randløv default's)", dict(gamma=10.0, C=1.0)),
    ]
    for label, change in variants:
        out(row(dataclasses.replace(base, **change), runs, seed, label=label))


def part_recovery(args, out):
    runs, steps, seed = args.runs or 20, args.steps or 30000, 3000
    out(f"Runs balanced for {steps:,} steps from an initial tilt ({runs} runs per cell, "
        f"seeds from {seed}; handlebar and rates start at 0). The discrete steering "
        "controller (`diva.baselines.discrete_steering`) uses the same 5 actions and "
        "noise.\n\n| model | initial tilt | DIVA balanced | DIVA median steps | "
        "steering controller balanced | command |\n|---|---|---|---|---|---|\n")
    for model in ("mujoco", "randlov"):
        for tilt in (2.0, 4.0, 6.0):
            config = default_variant(model, initial_tilt=math.radians(tilt), steps=steps)
            result = run_many(config, runs, seed=seed)
            s = result["summary"]
            held = sum(controller_episode(model, tilt, steps, seed + k) >= steps
                       for k in range(runs))
            text = command(config, runs, seed)
            print(f"{text}: {s['balanced']}/{runs}, controller {held}/{runs}",
                  file=sys.stderr)
            out(f"| {model} | {tilt:g}° | {s['balanced']}/{runs} | {s['median_steps']:g} | "
                f"{held}/{runs} | `{text}` |\n")


def controller_episode(model: str, tilt: float, steps: int, seed: int) -> int:
    """Steps the discrete steering controller keeps the bicycle up from `tilt` degrees."""
    state = [0.0, math.radians(tilt), 0.0, 0.0]
    if model == "mujoco":
        env = tasks.load("bicycle", "balance", {"random": seed, "initial_state": state,
                                                "time_limit": (steps + 0.5) * 0.01})
        (episode,) = evaluate(env, lambda _: discrete_steering(
            env.task.state_vector(env.physics)), episodes=1, seed=seed)
        return min(episode["steps"], steps)
    bike = RandlovBicycle(seed=seed)
    bike.state[:] = state
    for n in range(steps):
        bike.act(discrete_steering(bike.state))
        if bike.fallen():
            return n + 1
    return steps


def part_diagnosis(args, out):
    runs, seed = args.runs or 10, 5000
    out("Why the 4-D utility fails on MuJoCo and the (ω, ω̇) one does not, measured on "
        f"{runs} learned utilities each (seeds from {seed}), at 200 near-upright states "
        "(θ, ω ~ U±0.02 rad, rates ~ U±0.1 rad/s). *Leaf spread*: the range of U over the "
        "five depth-1, hold-5 look-ahead leaves when only some components of the leaves "
        "vary (the others held at the root's), as a fraction of the full spread. *Best ω̇*: "
        "the sign of argmax over ω̇ of U(0, ω, 0, ω̇) at ω = +0.02 rad; − (against the lean) "
        "is what recovers, + keeps falling.\n\n"
        "| utility input | spread, handlebar terms only | spread, tilt terms only | "
        "runs whose best ω̇ at ω = +0.02 is − | balanced 5,000 steps |\n"
        "|---|---|---|---|---|\n")
    for label, features in (("4-D", None), ("(ω, ω̇)", ("tilt", "tilt_rate"))):
        config = default_variant("mujoco", features=features, steps=5000)
        handle, tilt, against = [], [], 0
        for k in range(runs):
            learned = learn(config, seed + k)
            h, t = leaf_spread(learned, np.random.default_rng(seed + k))
            handle.append(h)
            tilt.append(t)
            rates = np.linspace(-0.5, 0.5, 201)
            probe = np.stack([np.zeros_like(rates), np.full_like(rates, 0.02),
                              np.zeros_like(rates), rates], axis=1)
            against += rates[np.argmax(learned.utility.decision_function(probe))] < 0
        balanced = run_many(config, runs, seed=seed)["summary"]["balanced"]
        out(f"| {label} | {np.median(handle):.2f} (median; {min(handle):.2f}–"
            f"{max(handle):.2f}) | {np.median(tilt):.2f} ({min(tilt):.2f}–{max(tilt):.2f}) | "
            f"{against}/{runs} | {balanced}/{runs} |\n")


def leaf_spread(learned, rng, n_states: int = 200) -> tuple[float, float]:
    env = learned.env
    sim = MuJoCoSimulator.from_env(env)
    lookahead = LookAhead(sim, learned.utility, depth=1, hold=5)
    u = learned.utility.decision_function
    ratios_h, ratios_t = [], []
    env.reset()
    for _ in range(n_states):
        state = rng.uniform([-0.02, -0.02, -0.1, -0.1], [0.02, 0.02, 0.1, 0.1])
        env.task.set_state(env.physics, state)
        leaves = lookahead.leaf_states().copy()
        full = np.ptp(u(leaves))
        if full <= 0:
            continue
        only_h, only_t = np.repeat(state[None], len(leaves), 0), np.repeat(state[None],
                                                                            len(leaves), 0)
        only_h[:, [0, 2]] = leaves[:, [0, 2]]
        only_t[:, [1, 3]] = leaves[:, [1, 3]]
        ratios_h.append(np.ptp(u(only_h)) / full)
        ratios_t.append(np.ptp(u(only_t)) / full)
    return float(np.median(ratios_h)), float(np.median(ratios_t))


def part_model_free(args, out):
    runs, steps, seed = args.runs or 6, args.steps or 3000, 4000
    out(f"Model-free DIVA (`--method diva-mf`): the Qutility decides with no simulator. "
        f"{runs} runs of up to {steps:,} steps per row (seeds from {seed}); the utility "
        "whose gains rank the pairs is the model's default.\n\n" + HEADER)
    models = args.models.split(",")
    for model in models:
        for label, change in MODEL_FREE_ROWS[model]:
            config = default_variant(model, method="diva-mf", steps=steps, **change)
            out(row(config, runs, seed, label=f"{model}, {label}"))


def part_labels(args, out):
    """Part 2 of the model-free decomposition: the rows of `part_model_free`, each with the
    observed labels and with the noise-free (exact) ones, same seeds."""
    runs, steps, seed = args.runs or 6, args.steps or 3000, 4000
    out(f"Model-free DIVA with exact labels: each pair ranked by the noise-free gain from "
        f"the simulator (`--q-labels exact`: every transition's outcome recomputed from its "
        f"recorded full state without the rider's noise; the runs, the pairs and every "
        f"random draw are those of the observed labels). {runs} runs of up to {steps:,} "
        f"steps per row (seeds from {seed}), the rows of docs/bicycle_model_free.md.\n\n"
        + HEADER)
    for model in args.models.split(","):
        for label, change in MODEL_FREE_ROWS[model]:
            for labels in ("observed", "exact"):
                config = default_variant(model, method="diva-mf", steps=steps,
                                         q_labels=labels, **change)
                out(row(config, runs, seed, label=f"{model}, {label}, {labels} labels"))


def part_class(args, out):
    """Part 3 of the model-free decomposition: the Qutility's function class on the best
    observed-label row of each model, one change per row."""
    runs, steps, seed = args.runs or 6, args.steps or 3000, 4000
    out(f"The Qutility's function class, one change per row from each model's best row of "
        f"docs/bicycle_model_free.md (mirrored, fast ranker, 5,000 pairs; Randløv held 3 on "
        f"the 4-D state, MuJoCo held 5 on (ω, ω̇)). The kernel on (s, a) is the state's "
        f"Gaussian times exp(-γ 2 s_a² [a ≠ b]) for the action weight s_a "
        f"(`--q-action-scale`): at γ = 10 the default s_a = 1 makes that factor 2e-9, one "
        f"utility per action; s_a = 0.3 gives 0.17 and 0.1 gives 0.82, shared between "
        f"actions. {runs} runs of up to {steps:,} steps per row (seeds from {seed}).\n\n"
        + HEADER)
    bases = {"randlov": dict(q_mirror=True, q_hold=3, q_ranker="fast"),
             "mujoco": dict(q_mirror=True, q_hold=5, q_features=("tilt", "tilt_rate"),
                            q_ranker="fast")}
    changes = {
        "randlov": [("as docs/bicycle_model_free.md: one utility per action", {}),
                    ("action weight 0.3", dict(q_action_scale=0.3)),
                    ("action weight 0.1 (shared)", dict(q_action_scale=0.1)),
                    ("input (ω, ω̇), the model-based default's", dict(
                        q_features=("tilt", "tilt_rate"))),
                    ("not mirrored", dict(q_mirror=False))],
        "mujoco": [("as docs/bicycle_model_free.md: one utility per action", {}),
                   ("action weight 0.3", dict(q_action_scale=0.3)),
                   ("action weight 0.1 (shared)", dict(q_action_scale=0.1)),
                   ("input: the 4-D state", dict(q_features=None)),
                   ("not mirrored", dict(q_mirror=False))],
    }
    for model in args.models.split(","):
        for label, change in changes[model]:
            config = default_variant(model, method="diva-mf", steps=steps,
                                     **{**bases[model], **change})
            out(row(config, runs, seed, label=f"{model}, {label}"))


def part_data(args, out):
    """Part 4 of the model-free decomposition: the pairs' count on each model's best row of
    the function-class table (`part_class`)."""
    runs, steps, seed = args.runs or 6, args.steps or 3000, 4000
    out(f"More pairs for the Qutility, on each model's best row of "
        f"docs/bicycle_class.md (mirrored, fast ranker; Randløv held 3, MuJoCo held 5, both "
        f"on the 4-D state), the transitions growing with the pairs (along random-control "
        f"falls from the MSS start box). {runs} runs of up to {steps:,} steps per row "
        f"(seeds from {seed}). On the MuJoCo bicycle 10^5 pairs would need about 60,000 "
        f"transitions of 5 control steps per run (about 7 min of physics each at 1.4 ms "
        f"per control step, docs/PERFORMANCE.md), so its table stops at 20,000.\n\n"
        + HEADER)
    sizes = {"randlov": ((5_000, 5_000), (20_000, 15_000), (100_000, 60_000)),
             "mujoco": ((5_000, 5_000), (20_000, 15_000))}
    for model in args.models.split(","):
        hold = 3 if model == "randlov" else 5
        for pairs, transitions in sizes[model]:
            config = default_variant(model, method="diva-mf", steps=steps, q_mirror=True,
                                     q_hold=hold, q_ranker="fast", q_features=None,
                                     pairs=pairs, transitions=transitions)
            out(row(config, runs, seed,
                    label=f"{model}, {pairs:,} pairs of {transitions:,} transitions"))


MODEL_FREE_ROWS = {
    "randlov": [
        ("the paper's (late variant, 5,000 pairs, κ 1 %)", dict()),
        ("mirrored, each action held 3 steps (fast ranker: the mirror doubles the "
         "constraints past the exact ranker's limit)",
         dict(q_mirror=True, q_hold=3, q_ranker="fast")),
        ("mirrored, held 3, 20,000 pairs of 15,000 transitions (fast ranker)",
         dict(q_mirror=True, q_hold=3, pairs=20000, transitions=15000,
              q_ranker="fast")),
    ],
    "mujoco": [
        ("the paper's (late variant, 5,000 pairs, κ 1 %)", dict()),
        ("Qutility on (ω, ω̇), mirrored, held 5 (fast ranker)",
         dict(q_mirror=True, q_hold=5, q_features=("tilt", "tilt_rate"),
              q_ranker="fast")),
        ("Qutility on (ω, ω̇), mirrored, held 5, 20,000 pairs (fast ranker)",
         dict(q_mirror=True, q_hold=5, q_features=("tilt", "tilt_rate"), pairs=20000,
              transitions=15000, q_ranker="fast")),
    ],
}


# The default (hold 5) on the same seeds, as its own pages measured them: seeds
# 1000-1019 of docs/bicycle_default.md's 100 runs (the one fall there is seed 1089) and
# the MuJoCo rows of docs/bicycle_recovery.md.
DEFAULT_HOLD_COUNTS = {0.0: ("20/20", "docs/bicycle_default.md"),
                       2.0: ("11/20", "docs/bicycle_recovery.md"),
                       4.0: ("4/20", "docs/bicycle_recovery.md"),
                       6.0: ("2/20", "docs/bicycle_recovery.md")}


def part_hold(args, out):
    """Issue 27's cheaper look-ahead: the MuJoCo default with each action held 3 control
    steps (75 physics steps per decision instead of 125) against the default's balance
    and recovery counts on the same seeds."""
    runs, steps = args.runs or 20, args.steps or 30000
    files = args.from_json.split(",") if args.from_json else [None] * 4
    if len(files) != 4:
        raise SystemExit("hold: --from-json takes 4 files (upright, 2°, 4°, 6°)")
    out("The MuJoCo default with a 3-step hold (`--hold 3`) on the default's own seed "
        f"blocks ({runs} runs per row, {steps:,} steps): upright from seed 1000, each "
        "initial tilt from seed 3000. The default's counts on the same seeds come from "
        "the page named beside them; wall s is the row's wall clock (the files were made "
        "with `--jobs 1`, one worker; the results do not depend on the workers).\n\n"
        "| start | hold 3 balanced | hold 3 median steps | wall s | command | default "
        "(hold 5) balanced |\n|---|---|---|---|---|---|\n")
    kept = against_default(out, runs, steps, files, {"hold": 3})
    out(f"\nHold 3 keeps the default's count in {sum(kept)} of {len(kept)} rows"
        + ("; it is adopted only where it keeps all of them.\n" if not all(kept) else ".\n"))


def against_default(out, runs: int, steps: int, files: list, change: dict) -> list[bool]:
    """The rows of a cheaper MuJoCo default (`change` to `default_variant("mujoco")`) from
    upright and each initial tilt, each with the default's count on the same seeds;
    returns, per row, whether the count is kept."""
    kept = []
    for tilt, path in zip((0.0, 2.0, 4.0, 6.0), files, strict=True):
        seed = 1000 if tilt == 0.0 else 3000
        config = default_variant("mujoco", initial_tilt=math.radians(tilt), steps=steps,
                                 **change)
        text = command(config, runs, seed)
        if path is None:
            result = run_many(config, runs, seed=seed)
        else:
            with open(path) as handle:
                result = json.load(handle)
            if (result["summary"]["runs"] != runs or result["episodes"][0]["seed"] != seed
                    or any(result["config"][k] != v for k, v in change.items())
                    or not math.isclose(result["config"]["initial_tilt"],
                                        math.radians(tilt))):
                raise SystemExit(f"{os.path.basename(path)} is not the output of `{text}`")
        s = result["summary"]
        count, page = DEFAULT_HOLD_COUNTS[tilt]
        kept.append(s["balanced"] >= int(count.split("/")[0]))
        out(f"| {'upright' if tilt == 0 else f'{tilt:g}°'} | {s['balanced']}/{runs} | "
            f"{s['median_steps']:g} | {s['wall_s']:.0f} | `{text}` | {count} ({page}) |\n")
    return kept


def part_timestep(args, out):
    """Issue 27's cheaper physics: the whole MuJoCo default run (its MSS, utility,
    look-ahead and episode) at a 5 ms timestep, 2 physics steps per control step instead
    of 5, against the default's balance and recovery counts on the same seeds."""
    runs, steps = args.runs or 20, args.steps or 30000
    files = args.from_json.split(",") if args.from_json else [None] * 4
    if len(files) != 4:
        raise SystemExit("timestep: --from-json takes 4 files (upright, 2°, 4°, 6°)")
    out("The MuJoCo default run entirely at a 5 ms physics timestep (`--timestep 0.005`: "
        "the MSS, the look-ahead's leaves and the episode; the fidelity of 5 ms is in "
        f"docs/bicycle_timestep.md) on the default's own seed blocks ({runs} runs per "
        f"row, {steps:,} steps): upright from seed 1000, each initial tilt from seed "
        "3000. The default's counts on the same seeds come from the page named beside "
        "them; wall s is the row's wall clock with 2 workers (not a timing: the cores "
        "were shared with other jobs; the cost per step of each timestep is in "
        "docs/PERFORMANCE.md).\n\n"
        "| start | 5 ms balanced | 5 ms median steps | wall s | command | default (2 ms) "
        "balanced |\n|---|---|---|---|---|---|\n")
    kept = against_default(out, runs, steps, files, {"timestep": 0.005})
    out(f"\nThe 5 ms timestep keeps the default's count in {sum(kept)} of {len(kept)} "
        "rows.\n")


def part_agreement(args, out):
    """Proposition 2 on near-upright states: how often argmax_a Q_U(s, a) is the model-based
    look-ahead's choice with the same utility (one learned utility per model and row)."""
    seeds = range(4000, 4000 + (args.runs or 2))
    out("Proposition 2, empirically: the fraction of 200 near-upright states (θ, ω ~ "
        "U±0.02 rad, rates ~ U±0.1 rad/s) where the Qutility's choice equals the model-based "
        "look-ahead's (the model's default depth and hold, the same utility), and the "
        f"actions the Qutility picks there; seeds {seeds.start}–{seeds.stop - 1}.\n\n"
        "| model | Qutility | agreement | actions chosen (nothing, steer L, steer R, lean L, "
        "lean R) |\n|---|---|---|---|\n")
    settings = {"randlov": ("the paper's", {}), "mujoco": ("the paper's", {})}
    best = {"randlov": ("mirrored, held 3, 20,000 pairs (fast)",
                        dict(q_mirror=True, q_hold=3, pairs=20000, transitions=15000,
                             q_ranker="fast")),
            "mujoco": ("on (ω, ω̇), mirrored, held 5 (fast)",
                       dict(q_mirror=True, q_hold=5, q_features=("tilt", "tilt_rate"),
                            q_ranker="fast"))}
    for model in args.models.split(","):
        for label, change in (settings[model], best[model]):
            config = default_variant(model, method="diva-mf", **change)
            agree, counts = [], np.zeros(5, dtype=int)
            for seed in seeds:
                a, c = agreement(config, seed)
                agree.append(a)
                counts += c
            each = ", ".join(f"{x:.2f}" for x in agree)
            out(f"| {model} | {label} | {np.mean(agree):.2f} ({each}) "
                f"| {', '.join(map(str, counts))} |\n")


def agreement(config: BicycleConfig, seed: int, n_states: int = 200):
    from diva.study.bicycle import fit_qutility

    learned = learn(config, seed)
    qutility = fit_qutility(config, learned.utility, learned.rng, learned.env, learned.world)
    rng = np.random.default_rng(seed)
    states = rng.uniform([-0.02, -0.02, -0.1, -0.1], [0.02, 0.02, 0.1, 0.1], (n_states, 4))
    if config.model == "mujoco":
        learned.env.reset()
        sim = set_state = None  # the look-ahead on the env's own physics
    else:
        sim = RandlovBicycle(config.actions, noise=0.0)
        set_state = sim.set_state
    same = model_based_agreement(learned.env, qutility, learned.utility, states,
                                 depth=config.depth, hold=config.hold, simulator=sim,
                                 set_state=set_state)
    return same, np.bincount(qutility.best_actions(states), minlength=5)


def same_state_rows(steps: int) -> list[tuple[str, BicycleConfig, str]]:
    """Part mf-goal's rows (label, config, recipe): same-state pairs (the model-free
    recipe, `model_free_variant`) by function class, labels, the box the states are drawn
    in and the data size, and the look-ahead whose choice the Randløv gains describe."""
    rows = []
    for model in ("randlov", "mujoco"):
        # First 20,000 transitions in the MSS box without the rider's state, then on
        # MuJoCo with the rider; then in smaller boxes; then (MuJoCo) more transitions.
        recipe = model_free_variant(model)
        cases = (((False, 1.0, 20000), (False, 0.25, 20000)) if model == "randlov" else
                 ((False, 1.0, 20000), (True, 1.0, 20000), (True, 0.5, 20000),
                  (True, 0.25, 20000), (True, 0.5, 40000)))
        for rider, box, n in cases:
            for ranker, labels in (("fast", "observed"), ("quadratic", "observed"),
                                   ("quadratic", "exact")):
                if (rider or box != 1.0) and ranker == "fast":
                    continue
                if labels == "exact" and (box < recipe.q_box or n > 20000):
                    continue  # the diagnosis at the first data size, in boxes not too small
                name = {"fast": "Gaussian (Nyström, fast ranker)",
                        "quadratic": "quadratic"}[ranker]
                if (box, n, ranker, labels) == (recipe.q_box, recipe.transitions,
                                                "quadratic", "observed"):
                    name += " (the recipe)"
                seen = ({"randlov": "", "mujoco": ", balance state + rider" if rider
                         else ", balance state only"}[model] + BOX_NAMES[box]
                        + (f", {n:,} transitions" if n != 20000 else ""))
                change = {"q_box": box, "transitions": n, "pairs": n} \
                    | ({"q_rider": rider} if model == "mujoco" else {})
                rows.append((f"{model}{seen}, {name}, {labels} labels", model_free_variant(
                    model, steps=steps, q_ranker=ranker, q_labels=labels, **change),
                    "model-free"))
        if model == "randlov":
            rows.append(("randlov, the look-ahead the gains describe (depth 1, hold 3), "
                         "simulator at decision time",
                         default_variant(model, steps=steps, depth=1, hold=3), "diva"))
    return rows


BOX_NAMES = {1.0: "", 0.5: ", half box", 0.25: ", quarter box"}


def fresh_rows(steps: int) -> list[tuple[tuple, tuple]]:
    """Part mf-goal's checks on fresh seed blocks, per model: (its recipe, the recipe before
    it), each a row (label, config, recipe) — Randløv's before the quarter box, MuJoCo's
    before the 40,000 transitions."""
    return [(("randlov, quarter box (the recipe)", model_free_variant("randlov", steps=steps),
              "model-free"),
             ("randlov, MSS box (the recipe before)",
              model_free_variant("randlov", steps=steps, q_box=1.0), "model-free")),
            (("mujoco, balance state + rider, half box, 40,000 transitions (the recipe)",
              model_free_variant("mujoco", steps=steps), "model-free"),
             ("mujoco, balance state + rider, half box, 20,000 transitions (the recipe "
              "before)", model_free_variant("mujoco", steps=steps, transitions=20000,
                                            pairs=20000), "model-free"))]


def choice_diagnosis(seed: int = 9400, steps: int = 1000) -> list[tuple[str, float]]:
    """What the MuJoCo default look-ahead's choice reads: over the states of its own
    episode from upright (run `seed`'s utility), the fraction of decisions left unchanged
    when one part of the physics state is reset (the rest kept)."""
    config = default_variant("mujoco", steps=steps)
    learned = learn(config, seed)
    env = make_env(config, seed)
    physics = env.physics
    policy = GreedyPolicy(env, learned.utility, depth=config.depth, hold=config.hold)
    states, chosen = [], []

    def decide(time_step=None):
        states.append((physics.data.qpos.copy(), physics.data.qvel.copy()))
        chosen.append(policy(time_step))
        return chosen[-1]

    evaluate(env, decide, episodes=1, seed=seed)
    probe = make_env(config, seed)
    probe.reset()
    look = LookAhead(MuJoCoSimulator.from_env(probe), learned.utility, depth=config.depth,
                     hold=config.hold)
    p = probe.physics

    def balance_only():  # what `set_state` makes of the balance state: the rest reset
        probe.task.set_state(p, probe.task.state_vector(p))

    def rider():
        p.set_rider(0.0, 0.0)

    def rider_rate():
        p.set_rider(p.rider_displacement(), 0.0)

    def yaw_rate():  # the free joint's angular velocity about the frame's own z axis
        p.data.qvel[5] = 0.0

    rows = []
    for label, reset in (("the balance state alone (`set_state`: the rest as at a start)",
                          balance_only),
                         ("the rider's displacement and rate set to 0", rider),
                         ("the rider's rate set to 0", rider_rate),
                         ("the frame's yaw rate set to 0", yaw_rate),
                         ("nothing reset (the check: the same choice)", None)):
        same = 0
        for (qpos, qvel), action in zip(states, chosen, strict=True):
            p.data.qpos[:], p.data.qvel[:] = qpos, qvel
            p.forward()
            if reset is not None:
                reset()
                p.forward()
            same += int(look.best_action() == action)
        rows.append((label, same / len(states)))
    return rows


def _checked_result(config: BicycleConfig, runs: int, seed: int, recipe: str, path):
    """`run_many` of the row, or (`path`) the `--json` output of exactly its command."""
    if path is None:
        return run_many(config, runs, seed=seed)
    with open(path) as handle:
        result = json.load(handle)
    # A field added after the file was written is at its default there.
    got = {f.name: f.default for f in dataclasses.fields(config)} | result["config"]
    same = all(got[f.name] == (list(v) if isinstance(v := getattr(config, f.name), tuple)
                               else v)
               for f in dataclasses.fields(config))
    if not same or result["summary"]["runs"] != runs or result["episodes"][0]["seed"] != seed:
        raise SystemExit(f"{os.path.basename(path)} is not the output of "
                         f"`{command(config, runs, seed, recipe)}`")
    return result


def _result_table(rows, files, runs: int, seed: int, out) -> None:
    out("| row | balanced | median steps | fell (seed, steps) | wall s | command |\n"
        "|---|---|---|---|---|---|\n")
    for (label, config, recipe), path in zip(rows, files, strict=True):
        result = _checked_result(config, runs, seed, recipe, path)
        s, episodes = result["summary"], result["episodes"]
        fell = ", ".join(f"({e['seed']}, {e['steps']})" for e in episodes if not e["success"])
        out(f"| {label} | {s['balanced']}/{runs} | {s['median_steps']:g} | {fell or 'none'} "
            f"| {s['wall_s']:.0f} | `{command(config, runs, seed, recipe)}` |\n")


def part_mf_goal(args, out):
    """Part 6 of the model-free decomposition: same-state pairs at the goal's length, on
    fresh seeds, by the Qutility's function class, labels, box and data size; the
    recipes (and the ones before them) on a second fresh block, the recipes on a third."""
    runs, steps, seed, fresh_seed, third_seed = (args.runs or 20, args.steps or 30000, 9400,
                                                 9500, 9600)
    rows, pairs = same_state_rows(steps), fresh_rows(steps)
    checks = [row for pair in pairs for row in pair]  # the second block: both
    recipes = [recipe for recipe, _ in pairs]  # the third block: the recipes
    wanted = len(rows) + len(checks) + len(recipes)
    files = args.from_json.split(",") if args.from_json else [None] * wanted
    if len(files) != wanted:
        raise SystemExit(f"mf-goal: --from-json takes {wanted} files, one per row")
    out(f"Same-state pairs (`--q-pairs same-state`): every action tried from each of 4,000 "
        f"states (8,000 in the rows of 40,000 transitions) drawn in the MSS start box (θ, "
        f"ω ~ U±0.05 rad, rates ~ U±0.2 rad/s) or a smaller one, held 3 control steps on "
        f"Randløv's equations (as the depth-1 look-ahead of the sixth row; the model's "
        f"default plans depth 2 without a hold) and 5 on the MuJoCo bicycle (as its default "
        f"look-ahead holds them), 20,000 pairs of one state's outcomes (40,000 in those "
        f"rows), the Qutility mirrored; the Gaussian class (one utility "
        f"per action) against the quadratic one (`--q-ranker quadratic`: Q(s, a) = c_a + "
        f"l_a·s + sᵀMs, the form a quadratic utility's gain takes under linear dynamics); "
        f"observed labels against noise-free (exact) ones. On the MuJoCo bicycle the "
        f"Qutility sees the balance state alone (as on Randløv's equations), or with the "
        f"rider's sideways displacement d and its rate after it (`--q-rider`; each box "
        f"state then also draws d ~ U±0.02 m and its rate ~ U±0.15 m/s; the last table "
        f"says why). The box the states are drawn in: the MSS box, half of it (`--q-box "
        f"0.5`: θ, ω ~ U±0.025 rad, rates ~ U±0.1 rad/s; the MuJoCo recipe) or a quarter "
        f"(`--q-box 0.25`: θ, ω ~ U±0.0125 rad, rates ~ U±0.05 rad/s; the Randløv recipe). "
        f"{runs} runs of up to {steps:,} steps per row on seeds from {seed}, then the "
        f"recipes on seeds from {fresh_seed} and from {third_seed}; the runs that fell are "
        f"listed as (seed, steps)."
        + (" Each row was read from the `--json` output of a `diva bicycle` command with "
           "exactly the row's configuration (checked field by field); wall s is that "
           "command's wall clock with 2 workers (the cores were shared with other jobs)."
           if args.from_json else "") + "\n\n")
    _result_table(rows, files[:len(rows)], runs, seed, out)
    out(f"\n## The recipes on a second block (seeds from {fresh_seed})\n\n")
    _result_table(checks, files[len(rows):len(rows) + len(checks)], runs, fresh_seed, out)
    out(f"\n## The recipes on a third block (seeds from {third_seed})\n\n")
    _result_table(recipes, files[len(rows) + len(checks):], runs, third_seed, out)
    diagnosis_seed, diagnosis_steps = 9400, 1000
    out(f"\n## What the MuJoCo look-ahead's choice reads\n\n"
        f"The MuJoCo default look-ahead (depth 1, each action held 5 control steps) in its "
        f"own episode from upright (run {diagnosis_seed}'s utility, {diagnosis_steps:,} "
        f"steps); at each of its states, one part of the physics state is reset (the rest "
        f"kept) and the look-ahead decides again. The fraction of its decisions left "
        f"unchanged:\n\n| reset | same choice |\n|---|---|\n")
    for label, same in choice_diagnosis(diagnosis_seed, diagnosis_steps):
        out(f"| {label} | {same:.3f} |\n")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("part", choices=("default", "ablation", "recovery", "diagnosis",
                                         "model-free", "labels", "class", "data",
                                         "agreement", "hold", "mf-goal", "timestep"))
    parser.add_argument("--runs", type=int, help="runs per row (default: per part)")
    parser.add_argument("--steps", type=int, help="balance target (default: per part)")
    parser.add_argument("--models", default="randlov,mujoco", help="model-free: models")
    parser.add_argument("--cross-runs", type=int, default=20,
                        help="default: runs of each model's default on the other model")
    parser.add_argument("--from-json", metavar="PATH",
                        help="default: read the MuJoCo row from the --json output of its "
                             "`diva bicycle` command instead of rerunning it; hold: 4 "
                             "such files, comma-separated (upright, 2°, 4°, 6°); "
                             "mf-goal: one per row, in the page's order")
    args = parser.parse_args()
    out = sys.stdout.write
    start = time.perf_counter()
    # A --from-json file is named by its basename only: no machine paths in docs.
    argv = " ".join(",".join(os.path.basename(p) for p in a.split(",")) if ".json" in a
                    else a for a in sys.argv[1:])
    out(f"# Bicycle: {args.part}\n\nMade by `python benchmarks/bicycle_study.py {argv}` on "
        f"{platform.machine()} with {os.cpu_count()} cores.\n\n")
    globals()[f"part_{args.part.replace('-', '_')}"](args, out)
    out(f"\nWall time {time.perf_counter() - start:.0f} s.\n")


if __name__ == "__main__":
    main()
