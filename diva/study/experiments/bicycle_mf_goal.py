"""Model-free DIVA from same-state pairs at the goal's length (30,000 steps): the
Qutility's function class, labels, the box its states are drawn in and its data, on a
first seed block; the recipes and the ones before them on a second, the recipes on a
third; and what the MuJoCo look-ahead's choice reads (why the Qutility needs the rider).
Every run is one stored row; the choice diagnosis is one stored row too."""

from __future__ import annotations

import dataclasses
import statistics

from diva.study.experiments.base import Context, Experiment, Protocol, stored_parts
from diva.study.experiments.bicycle_tables import RUN_S, head, stored_metrics
from diva.study.experiments.rows import bicycle_job, row_job
from diva.study.runs.jobs import StoredJob

SWEEP = "bicycle-mf-goal"
PAGE = "bicycle_mf_goal.md"
FIRST, SECOND, THIRD = 9400, 9500, 9600  # the seed blocks (variants screened on 9100-9300+)
BOX_NAMES = {1.0: "", 0.5: ", half box", 0.25: ", quarter box"}
RESETS = ("the balance state alone (`set_state`: the rest as at a start)",
          "the rider's displacement and rate set to 0", "the rider's rate set to 0",
          "the frame's yaw rate set to 0", "nothing reset (the check: the same choice)")


@dataclasses.dataclass(frozen=True)
class Sizes:
    """How much of the page a protocol runs."""

    runs: int  # per row and block
    steps: int
    rows: int  # of each table, the first
    choice_steps: int  # the look-ahead's episode the choice diagnosis reads


FULL = Sizes(20, 30000, 1000, 1000)
QUICK = Sizes(1, 100, 2, 50)


def sizes(protocol: Protocol) -> Sizes:
    """The page's sizes under `protocol`."""
    return FULL if protocol.name == "full" else QUICK


def same_state_rows(steps: int) -> list[tuple[str, object, str]]:
    """The first table's rows (label, config, recipe): same-state pairs (the model-free
    recipe, `model_free_variant`) by function class, labels, the box the states are drawn
    in and the data size, and the look-ahead whose choice the Randløv gains describe."""
    from diva.study.bicycle import default_variant, model_free_variant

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


def fresh_rows(steps: int) -> list[tuple[tuple, tuple]]:
    """The fresh blocks' rows, per model: (its recipe, the recipe before it), each a row
    (label, config, recipe) — Randløv's before the quarter box, MuJoCo's before the 40,000
    transitions."""
    from diva.study.bicycle import model_free_variant

    return [(("randlov, quarter box (the recipe)", model_free_variant("randlov", steps=steps),
              "model-free"),
             ("randlov, MSS box (the recipe before)",
              model_free_variant("randlov", steps=steps, q_box=1.0), "model-free")),
            (("mujoco, balance state + rider, half box, 40,000 transitions (the recipe)",
              model_free_variant("mujoco", steps=steps), "model-free"),
             ("mujoco, balance state + rider, half box, 20,000 transitions (the recipe "
              "before)", model_free_variant("mujoco", steps=steps, transitions=20000,
                                            pairs=20000), "model-free"))]


def blocks(size: Sizes) -> list[tuple[int, list[tuple[str, object, str]]]]:
    """(first seed, rows) of the page's three tables."""
    pairs = fresh_rows(size.steps)
    return [(FIRST, same_state_rows(size.steps)[:size.rows]),
            (SECOND, [row for pair in pairs for row in pair][:size.rows]),
            (THIRD, [recipe for recipe, _ in pairs][:size.rows])]


def choice_run(seed: int, steps: int) -> dict:
    """What the MuJoCo default look-ahead's choice reads: over the states of its own
    episode from upright (run `seed`'s utility, `steps` control steps), the fraction of
    decisions left unchanged when one part of the physics state is reset (the rest kept),
    for each reset of `RESETS`."""
    from diva.evaluation import evaluate
    from diva.lookahead import GreedyPolicy, LookAhead
    from diva.simulator import MuJoCoSimulator
    from diva.study.bicycle import default_variant, learn, make_env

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

    def yaw_rate():  # the free joint's angular velocity about the frame's own z axis
        p.data.qvel[5] = 0.0

    resets = (balance_only, lambda: p.set_rider(0.0, 0.0),
              lambda: p.set_rider(p.rider_displacement(), 0.0), yaw_rate, None)
    same = []
    for reset in resets:
        kept = 0
        for (qpos, qvel), action in zip(states, chosen, strict=True):
            p.data.qpos[:], p.data.qvel[:] = qpos, qvel
            p.forward()
            if reset is not None:
                reset()
                p.forward()
            kept += int(look.best_action() == action)
        same.append(kept / len(states))
    return {"steps": len(states), "success": same[-1] == 1.0, "same": same}


@dataclasses.dataclass(frozen=True)
class _Choice:  # the choice diagnosis's key
    steps: int


def choice_job(size: Sizes) -> StoredJob:
    """The choice diagnosis's stored row."""
    return row_job("bicycle/choice", f"{__name__}:choice_run", _Choice(size.choice_steps),
                   FIRST)


def jobs(protocol: Protocol) -> list[StoredJob]:
    """Every stored row of the page."""
    size = sizes(protocol)
    return [bicycle_job(config, seed + k) for seed, rows in blocks(size)
            for _, config, _ in rows for k in range(size.runs)] + [choice_job(size)]


def _table(context: Context, seed: int, rows, size: Sizes) -> str:
    from diva.study.bicycle import command_line

    lines = ["| row | balanced | median steps | fell (seed, steps) | run s | command |\n"
             "|---|---|---|---|---|---|\n"]
    for label, config, recipe in rows:
        found = stored_metrics(context, config, seed, size.runs, SWEEP)
        fell = ", ".join(f"({m['seed']}, {m['steps']})" for m in found if not m["success"])
        lines.append(f"| {label} | {sum(m['success'] for m in found)}/{size.runs} | "
                     f"{statistics.median(m['steps'] for m in found):g} | {fell or 'none'} "
                     f"| {sum(m['wall_s'] for m in found):.0f} | "
                     f"`{command_line(config, recipe, size.runs, seed)}` |\n")
    return "".join(lines)


def render(context: Context) -> str:
    """The page from the stored rows."""
    size = sizes(context.protocol)
    (first, rows), (second, checks), (third, recipes) = blocks(size)
    (choice,) = context.rows([choice_job(size)], SWEEP)
    return (
        head(context, "mf-goal", EXPERIMENT.name)
        + "Same-state pairs (`--q-pairs same-state`): every action tried from each of 4,000 "
        "states (8,000 in the rows of 40,000 transitions) drawn in the MSS start box (θ, ω "
        "~ U±0.05 rad, rates ~ U±0.2 rad/s) or a smaller one, held 3 control steps on "
        "Randløv's equations (as the depth-1 look-ahead of the sixth row; the model's "
        "default plans depth 2 without a hold) and 5 on the MuJoCo bicycle (as its default "
        "look-ahead holds them), 20,000 pairs of one state's outcomes (40,000 in those "
        "rows), the Qutility mirrored; the Gaussian class (one utility per action) against "
        "the quadratic one (`--q-ranker quadratic`: Q(s, a) = c_a + l_a·s + sᵀMs, the form "
        "a quadratic utility's gain takes under linear dynamics); observed labels against "
        "noise-free (exact) ones. On the MuJoCo bicycle the Qutility sees the balance state "
        "alone (as on Randløv's equations), or with the rider's sideways displacement d and "
        "its rate after it (`--q-rider`; each box state then also draws d ~ U±0.02 m and "
        "its rate ~ U±0.15 m/s; the last table says why). The box the states are drawn in: "
        "the MSS box, half of it (`--q-box 0.5`: θ, ω ~ U±0.025 rad, rates ~ U±0.1 rad/s; "
        "the MuJoCo recipe) or a quarter (`--q-box 0.25`: θ, ω ~ U±0.0125 rad, rates ~ "
        f"U±0.05 rad/s; the Randløv recipe). {size.runs} runs of up to {size.steps:,} steps "
        f"per row on seeds from {first}, then the recipes on seeds from {second} and from "
        f"{third}; the runs that fell are listed as (seed, steps); {RUN_S}.\n\n"
        + _table(context, first, rows, size)
        + f"\n## The recipes on a second block (seeds from {second})\n\n"
        + _table(context, second, checks, size)
        + f"\n## The recipes on a third block (seeds from {third})\n\n"
        + _table(context, third, recipes, size)
        + "\n## What the MuJoCo look-ahead's choice reads\n\n"
        "The MuJoCo default look-ahead (depth 1, each action held 5 control steps) in its "
        f"own episode from upright (run {FIRST}'s utility, {size.choice_steps:,} steps); at "
        "each of its states, one part of the physics state is reset (the rest kept) and the "
        "look-ahead decides again. The fraction of its decisions left unchanged:\n\n"
        "| reset | same choice |\n|---|---|\n"
        + "".join(f"| {label} | {same:.3f} |\n"
                  for label, same in zip(RESETS, choice["metrics"]["same"], strict=True))
        + "\nThe reading of these tables is in docs/bicycle.md (same-state pairs).\n")


_parts = stored_parts("bicycle mf-goal", "bicycle mf-goal page", SWEEP, jobs,
                      lambda context: {PAGE: render(context)})
EXPERIMENT = Experiment("bicycle-mf-goal", "bicycle, model-free", "Which model-free recipe "
                        "balances 19-20 of 20 on each model?", (PAGE,), _parts, jobs)
