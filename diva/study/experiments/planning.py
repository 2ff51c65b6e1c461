"""The sampling planner (`diva.planning`) beside the greedy look-ahead: the swing-ups and
the two-actuator tasks under both planners with the same utility, and standing up the
walker and the hopper (the first recipe, then widened), every row a stored row
(`rows.suite_row`). What a planning step costs is a timing: `benchmarks/planner_cost.py`."""

from __future__ import annotations

import dataclasses

from diva.study.experiments.base import Context, Experiment, Protocol, stored_parts
from diva.study.experiments.rows import suite_job

SWEEP = "planning"
PAGE = "planning.md"
SEED = 100
PLANNERS = ({"planner": "greedy"}, {"planner": "sampling"},
            {"planner": "sampling", "plan_score": "path"})
# The standing recipe: random torques from perturbed standing poses, each sequence until
# the standing region is left; the sampling planner over 20 control steps.
STAND = {"recipe": "goal", "random_mss": 100, "mss_length": 200, "planner": "sampling",
         "horizon": 20, "knots": 4}
# Chosen on selection seeds 0-2 (3 episodes each) among sequence lengths 40, 60 and 120,
# with and without the zero-torque falls and the left-right leg swap (docs/suite.md).
WIDE = {"until": "length", "mss_length": 40, "neutral_mss": 10}


@dataclasses.dataclass(frozen=True)
class Sizes:
    """How much of the page a protocol runs."""

    swingups: tuple[tuple[str, str], ...]
    standing: tuple[tuple[str, str], ...]
    two_actuators: tuple[tuple[str, str], ...]
    episodes: int | None  # None: each config's own (10)


FULL = Sizes((("cartpole", "swingup"), ("acrobot", "swingup")),
             (("walker", "stand"), ("hopper", "stand")),
             (("reacher", "easy"), ("point_mass", "easy")), None)
QUICK = Sizes((), (), (("point_mass", "easy"),), 1)  # the standing rows cost minutes


def sizes(protocol: Protocol) -> Sizes:
    """The page's sizes under `protocol`."""
    return FULL if protocol.name == "full" else QUICK


def _paper(size: Sizes, **fields):
    from diva.study.suite import paper_config

    config = paper_config(seed=SEED, **fields)
    return config if size.episodes is None else dataclasses.replace(config,
                                                                    episodes=size.episodes)


def _all_but(domain: str, task: str, left_out: str) -> tuple[str, ...]:
    from diva.features import state_names
    from diva.study.suite import make_suite_env, paper_config

    names = state_names(make_suite_env(paper_config(domain=domain, task=task)).task)
    return tuple(name for name in names if name != left_out)


def sections(size: Sizes) -> dict[str, list]:
    """Each section's configs: the same utility under each planner (swing-ups: greedy,
    sampling, sampling scored along the path; two actuators: the first two), standing up
    (DIVA, the reward planner, random), the standing recipe widened (on the walker also
    its length and its features taken back alone)."""
    widened = []
    for domain, task in size.standing:
        wide = _paper(size, domain=domain, task=task,
                      **{**STAND, **WIDE, "features": _all_but(domain, task, "rootx")})
        widened.append(wide)
        if domain == "walker":
            widened += [dataclasses.replace(wide, features=None),
                        dataclasses.replace(wide, until="fall")]
    return {
        "swingups": [_paper(size, domain=d, task=t, **p) for d, t in size.swingups
                     for p in PLANNERS],
        "standing": [_paper(size, domain=d, task=t, method=m, **(STAND if m != "random"
                                                                else {}))
                     for d, t in size.standing for m in ("diva", "reward", "random")],
        "widened": widened,
        "two_actuators": [_paper(size, domain=d, task=t, **p) for d, t in size.two_actuators
                          for p in PLANNERS[:2]],
    }


def jobs(protocol: Protocol) -> list:
    """Every stored row of the page."""
    return [suite_job(c) for configs in sections(sizes(protocol)).values() for c in configs]


def _table(context: Context, configs: list, transitions: bool) -> str:
    from diva.study.suite import command_line

    lines = []
    for config, row in zip(configs, context.rows([suite_job(c) for c in configs], SWEEP),
                           strict=True):
        m = row["metrics"]
        if transitions:
            cell = f"{m['transitions']:,}" if config.method == "diva" else "—"
        else:
            cell = f"{m['evaluate_s'] / m['control_steps'] * 1e3:.1f}"
        lines.append(f"| `{command_line(config)}` | {m['mean_return']:.0f} ± "
                     f"{m['sd_return']:.0f} | {m['reached']}/{m['held']} | {cell} | "
                     f"{m['wall_s']:.0f} |\n")
    return (f"| command | return (mean ± sd) | reached / held | "
            f"{'transitions DIVA used' if transitions else 'ms per decision'} | run s |\n"
            "|---|---|---|---|---|\n" + "".join(lines))


def render(context: Context) -> str:
    """The page from the stored rows."""
    found = sections(sizes(context.protocol))
    return (
        "# The sampling planner beside the greedy look-ahead\n\n"
        f"{context.made_by(EXPERIMENT.name)} from its stored rows. Episode seeds from "
        f"{SEED}, the suite's own starts; return = the suite's own episode return; reached "
        "/ held: the goal region entered at some step / occupied at the last step. *run s*: "
        "the row's wall clock (learning and episodes, one worker, two rows at a time on "
        "two cores): per-decision times are shared-core times. What these rows say is read "
        "in `suite.md`; what a planning step costs is `planner_cost.md`.\n\n"
        "## The swing-ups\n\nThe same utility per task (the falls recipe and its ranker, "
        f"seed {SEED}) under each planner. *Greedy*: the held look-ahead over the "
        "3-per-actuator action table (each action held 20 steps). *Sampling*: predictive "
        "sampling over continuous controls (32 plans of 50 control steps, 5 knots, noise "
        "0.5 of the half range, warm-started from the shifted best plan, restarted from "
        "each episode's seed), scored by U at the plan's end or by its mean along the plan "
        "(`--plan-score path`: U at the end of each knot's 10 steps, averaged).\n\n"
        + _table(context, found["swingups"], False)
        + "\n## Standing up the walker and the hopper\n\n`dm_control.suite` walker/stand and "
        "hopper/stand through the generic adapter with three declarations "
        "(`diva.tasks.suite.DECLARED`: the goal region is the task's own standing terms — "
        "the walker's torso at least 1.2 m high and within 25 degrees of upright, the "
        "hopper's torso 0.6 to 2 m above its foot —, the target the model's standing pose "
        "at rest, goal states that pose perturbed). DIVA: 100 sequences of random torques "
        "from perturbed standing poses, each until the standing region is left; RankSVM "
        "(the falls recipe's); predictive sampling over the continuous torques (32 plans of "
        "20 control steps, 4 knots) scored by U at the plan's end. *Reward*: the same "
        "planner scoring the suite's reward summed over the plan. *Random*: uniform random "
        "actions of the 3-per-actuator table.\n\n"
        + _table(context, found["standing"], True)
        + "\n## The standing recipe widened\n\nThe recipe above with three changes: each "
        f"sequence runs its {WIDE['mss_length']} control steps (`--until length`: the fall "
        "and what follows it, where the recipe above stopped each at leaving the standing "
        f"region), {WIDE['neutral_mss']} zero-torque falls from perturbed standing poses "
        "beside the 100 random-torque ones (`--neutral-mss`), and the horizontal position "
        "`rootx` left out of U (`--features`: no standing value depends on it; the rankers "
        "scale each component to the range the sequences cover, which for `rootx` is a few "
        "centimetres). On the walker the length and the features are also taken back "
        "alone.\n\n" + _table(context, found["widened"], True)
        + "\n## Two actuators: reacher and point mass\n\nThe falls recipe's utility of each "
        f"task (seed {SEED}) under the greedy held look-ahead (9 actions, each held 20 "
        "steps) and under predictive sampling (the default sizes, scored by U at the "
        "plan's end).\n\n" + _table(context, found["two_actuators"], False))


_parts = stored_parts("planning", "planning page", SWEEP, jobs,
                      lambda context: {PAGE: render(context)})
EXPERIMENT = Experiment("planning", "suite", "Does the sampling planner beat the greedy "
                        "look-ahead on the suite, and can it stand the walker up?", (PAGE,),
                        _parts, jobs)
