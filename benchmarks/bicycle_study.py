"""The bicycle study's parts not yet in the package: the model-free decomposition.

(Moved into the package, each a `diva reproduce --experiment` from stored rows: the passive
bicycle's fidelity (`bicycle-fidelity`), the MuJoCo default from upright and tilted with its
hold-3 and 5 ms variants (`bicycle-default`), the ablation (`bicycle-ablation`), the 4-D
utility's diagnosis (`bicycle-diagnosis`), Proposition 2's agreement (`bicycle-agreement`).)

    python benchmarks/bicycle_study.py model-free > docs/bicycle_model_free.md
    python benchmarks/bicycle_study.py labels     > docs/bicycle_labels.md
    python benchmarks/bicycle_study.py class      > docs/bicycle_class.md
    python benchmarks/bicycle_study.py data       > docs/bicycle_data.md
    python benchmarks/bicycle_study.py mf-goal    > docs/bicycle_mf_goal.md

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
import os
import platform
import sys
import time

from diva.evaluation import evaluate
from diva.lookahead import GreedyPolicy, LookAhead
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
    parser.add_argument("part", choices=("model-free", "labels", "class", "data", "mf-goal"))
    parser.add_argument("--runs", type=int, help="runs per row (default: per part)")
    parser.add_argument("--steps", type=int, help="balance target (default: per part)")
    parser.add_argument("--models", default="randlov,mujoco", help="model-free: models")
    parser.add_argument("--cross-runs", type=int, default=20,
                        help="default: runs of each model's default on the other model")
    parser.add_argument("--from-json", metavar="PATH",
                        help="mf-goal: read each row from the --json output of its "
                             "`diva bicycle` command instead of rerunning it, one file per "
                             "row in the page's order, comma-separated")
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
