"""The pipeline's stage settings, declared once: ranking, look-ahead, rank iteration and the
model-free Qutility.

A study config stays flat — its fields are the `diva` flags, the JSON ``config`` and the
results store's hash, so that every stored run keeps its key — but its stage fields are not
written in it: `sections` adds them, each with the study's default, and gives the config
one property per section that reads the fields back as that section (``config.ranking``
is a `Ranking`), which is what `diva.study.pipeline` takes::

    @dataclasses.dataclass
    @sections(ranking=preset(Ranking, gamma=2.0), planning=preset(Planning, hold=20))
    class MyConfig:
        episodes: int = config_field(10, "evaluation episodes")

A study leaves out the fields it has no use for (``omit=``; the section's default then
holds), and may word a flag's help for its task (``help=``) or bound it (``maximum=``).
"""

import dataclasses
import inspect

from diva.checks import check_kappa, check_real
from diva.errors import InvalidInputError
from diva.fast_ranking import Q_RANKERS, RANKERS
from diva.iteration import EVENTS, MAX_ITERATION_RUNS, MAX_ITERATIONS
from diva.lookahead import MAX_HOLD, check_lookahead
from diva.mss import MAX_MSS_STATES
from diva.planning import PLANNERS, check_planner
from diva.ranking import CONSTRAINTS, check_constraint_count, constraint_count
from diva.study import config_field


def _positive(section, *names: str) -> None:
    for name in names:
        check_real(name, getattr(section, name), 0.0, low_open=True)


@dataclasses.dataclass(frozen=True)
class Ranking:
    """The utility's ranker and the constraints it ranks."""

    ranker: str = config_field("exact", "exact kernel RankSVM, or the Nyström + primal "
                                        "FastRankSVM (linear in the number of constraints)",
                               choices=RANKERS, since=2)
    constraints: str = config_field("sampled", "which MSS pairs become ranking constraints",
                                    choices=CONSTRAINTS)
    n_pairs: int = config_field(2000, "sampled earlier-later pairs (--constraints sampled)",
                                flag="rank-pairs")
    gamma: float = config_field(1.0, "Gaussian kernel width on [0, 1]-scaled states")
    C: float = config_field(10.0, "cost of a violated ranking constraint")
    mirror: bool = config_field(False, "also rank the mirror images through the task's "
                                       "symmetry")

    def check(self) -> None:
        """Raises `InvalidInputError` for a non-positive gamma or C."""
        _positive(self, "gamma", "C")

    def check_constraints(self, lengths) -> None:
        """Raises `InvalidInputError` if the constraints ranked from MSS of `lengths`
        (twice as many mirrored) exceed the ranker's memory bound: before any work."""
        check_constraint_count(constraint_count(lengths, self.constraints, self.n_pairs)
                               * (2 if self.mirror else 1), self.ranker)


@dataclasses.dataclass(frozen=True)
class Planning:
    """The planner stage: the greedy look-ahead over the task's action table, each action
    held `hold` control steps, or a sampling planner over continuous controls
    (`diva.planning`) scored by the same utility."""

    depth: int = config_field(1, "look-ahead depth")
    hold: int = config_field(1, "control steps each look-ahead action is held",
                             maximum=MAX_HOLD)
    planner: str = config_field("greedy", "greedy: the look-ahead over the action table; "
                                          "sampling: predictive sampling over continuous "
                                          "controls; cem: the cross-entropy method",
                                choices=PLANNERS)
    horizon: int = config_field(50, "sampling/cem: control steps each plan spans")
    knots: int = config_field(5, "sampling/cem: control vectors per plan (each held an "
                                 "equal share of the horizon)")
    samples: int = config_field(32, "sampling/cem: plans rolled out per round")
    noise: float = config_field(0.5, "sampling/cem: spread of the samples, a fraction of "
                                     "each actuator's half range",
                                check=lambda v: check_real("noise", v, 0.0))
    plan_iterations: int = config_field(3, "cem: sample-and-refit rounds per decision")
    elites: int = config_field(4, "cem: best plans the Gaussian is refitted to")
    plan_score: str = config_field("end", "sampling/cem: U at the plan's end, or its mean "
                                          "along the plan (at the end of each knot's share)",
                                   choices=("end", "path"))

    def check(self, n_actions: int, n_sub_steps: int = 1) -> None:
        """Raises `InvalidInputError` if the planner's tree or batch is too large for a
        task with `n_actions` discrete actions."""
        if self.planner == "greedy":
            check_lookahead(n_actions, self.depth, self.hold, n_sub_steps)
        else:
            cem = self.planner == "cem"
            check_planner(self.samples, self.horizon, self.knots,
                          self.plan_iterations if cem else 1, self.elites if cem else 1,
                          n_sub_steps)


MAX_ITERATION_STEPS = 10_000_000  # control steps of one greedy run of rank iteration
MAX_ITERATION_TOTAL = 1_000_000_000  # control steps of all of them


# The sampling planner's fields, for studies that plan with the look-ahead only.
SAMPLING_FIELDS = ("planner", "horizon", "knots", "samples", "noise", "plan_iterations",
                   "elites", "plan_score")


@dataclasses.dataclass(frozen=True)
class Iteration:
    """Rank policy iteration (`diva.iteration`): U improved from the greedy policy's own
    runs (method 'diva' only)."""

    iterations: int = config_field(0, "rank policy iteration: at most this many "
                                      "improvements of U from the greedy policy's runs (0: "
                                      "plain DIVA)", minimum=0, maximum=MAX_ITERATIONS, since=1)
    iteration_runs: int = config_field(8, "iterations: greedy runs per iteration",
                                       maximum=MAX_ITERATION_RUNS, since=1)
    holdout: int = config_field(4, "iterations: held-out starts that decide when to stop",
                                maximum=MAX_ITERATION_RUNS, since=1)
    iteration_steps: int = config_field(1000, "iterations: step limit of each greedy run",
                                        maximum=MAX_ITERATION_STEPS, since=1)
    event: str = config_field("auto", "iterations: what a run's steps count to: goal "
                                      "(entering the success region), fall (leaving it), "
                                      "auto (the task's own)", choices=("auto", *EVENTS), since=1)

    def check(self) -> None:
        """Raises `InvalidInputError` if the iterations' greedy runs would simulate more
        than `MAX_ITERATION_TOTAL` control steps (a product of three sizes)."""
        steps = self.iterations * (self.iteration_runs + self.holdout) * self.iteration_steps
        if steps > MAX_ITERATION_TOTAL:
            raise InvalidInputError(
                f"{self.iterations} iterations x {self.iteration_runs + self.holdout} runs x "
                f"{self.iteration_steps} steps is {steps:,} control steps, more than the "
                f"{MAX_ITERATION_TOTAL:,} allowed")


@dataclasses.dataclass(frozen=True)
class ModelFree:
    """Model-free DIVA (method 'diva-mf'): a Qutility ranked from κ-close transition pairs
    by the gain of U."""

    transitions: int = config_field(1000, "diva-mf: transitions (s, a, s')",
                                    maximum=MAX_MSS_STATES)
    pairs: int = config_field(500, "diva-mf: transition pairs ranked (kappa-close, or "
                                   "same-state ones with --q-pairs same-state)")
    kappa: float = config_field(0.1, "diva-mf: closeness, a fraction of the state "
                                     "diameter, in (0, 1]", check=check_kappa)
    q_gamma: float = config_field(5.0, "diva-mf: kernel width of the Qutility")
    q_C: float = config_field(10.0, "diva-mf: cost of a violated Qutility constraint")
    q_hold: int = config_field(1, "diva-mf: each transition's action is held this many "
                                  "control steps and ranked by the gain over them (1: the "
                                  "paper's late variant, gain over two random actions)",
                               maximum=MAX_HOLD)
    q_mirror: bool = config_field(False, "diva-mf: mirror the Qutility through the task's "
                                         "symmetry (actions reflected with the state)")
    q_ranker: str = config_field("exact", "diva-mf: the Qutility's ranker (fast: for many "
                                          "pairs; quadratic: on the degree-2 monomials of "
                                          "state and action, as fast)",
                                 choices=Q_RANKERS)
    q_action_scale: float = config_field(1.0, "diva-mf: weight of the action's one-hot in "
                                              "the Qutility's kernel (large: one utility "
                                              "per action; small: shared between actions)",
                                         since=4)
    q_labels: str = config_field("observed", "diva-mf: rank the pairs by the observed gain, "
                                             "or by the noise-free (exact) one from the "
                                             "simulator (a diagnosis: the labels without "
                                             "the task's noise)",
                                 choices=("observed", "exact"), since=3)
    q_pairs: str = config_field("close", "diva-mf: the ranked pairs: κ-close transitions "
                                         "(the paper), or every action tried from each of "
                                         "transitions / actions states and paired within "
                                         "one state (same-state)",
                                choices=("close", "same-state"), since=5)

    def check(self) -> None:
        """Raises `InvalidInputError` for a non-positive q_gamma or q_C, or more pairs
        than the transitions make (the κ-close ones among them are counted once the
        transitions are drawn)."""
        _positive(self, "q_gamma", "q_C", "q_action_scale")
        candidates = self.transitions * (self.transitions - 1) // 2
        if self.pairs > candidates:
            raise InvalidInputError(f"pairs {self.pairs:,} is more than the {candidates:,} "
                                    f"pairs that {self.transitions:,} transitions make")

    def check_pairs(self) -> None:
        """Raises `InvalidInputError` (naming ``--pairs``) if the Qutility's constraints,
        mirrored copies included, exceed its ranker's memory bound (method 'diva-mf')."""
        try:
            check_constraint_count(self.pairs * (2 if self.q_mirror else 1), self.q_ranker)
        except InvalidInputError as error:
            raise InvalidInputError(f"--pairs: {error}") from None


MAX_DREX_EPISODES = 10_000  # demonstrations, or rollouts per noise level
MAX_DREX_STATES = 20_000_000  # snippet states ranked (an int index each, twice per pair)


@dataclasses.dataclass(frozen=True)
class Drex:
    """The D-REX baseline (method 'drex', `diva.baselines.drex`): a reward learned by
    T-REX's loss from the demonstrator's clone rolled out at noise ε in (0.02, 0.25, 0.5,
    0.75, 1), ranked less noisy first; planned by the study's own planner. It sees the
    state components DIVA's utility sees, mirrored where DIVA's ranking is."""

    drex_demos: int = config_field(5, "drex: demonstrator episodes (the demonstrations)",
                                   maximum=MAX_DREX_EPISODES, since=11)
    drex_rollouts: int = config_field(5, "drex: rollouts per noise level",
                                      maximum=MAX_DREX_EPISODES, since=11)
    drex_snippet: int = config_field(20, "drex: states per ranked snippet",
                                     maximum=MAX_MSS_STATES, since=11)
    drex_pairs: int = config_field(2000, "drex: ranked snippet pairs",
                                   maximum=MAX_DREX_STATES, since=11)
    drex_gamma: float = config_field(1.0, "drex: Gaussian kernel width of the reward (Nyström "
                                          "features on [0, 1]-scaled states)", since=11)
    drex_C: float = config_field(10.0, "drex: weight of the T-REX loss against the "
                                       "reward's norm", since=11)
    drex_policy: str = config_field("cloned", "drex: the policy the noise is injected into: "
                                              "cloned from the demonstrations (the paper), "
                                              "or the demonstrator itself",
                                    choices=("cloned", "demonstrator"), since=11)
    drex_score: str = config_field("end", "drex: plan on the learned reward at the plan's "
                                          "end (as on U) or summed along it (as on the "
                                          "task's reward)", choices=("end", "sum"), since=11)

    def check(self) -> None:
        """Raises `InvalidInputError` for a non-positive kernel width or loss weight, or
        more snippet states (pairs x 2 x snippet) than `MAX_DREX_STATES`."""
        _positive(self, "drex_gamma", "drex_C")
        states = 2 * self.drex_pairs * self.drex_snippet
        if states > MAX_DREX_STATES:
            raise InvalidInputError(f"{self.drex_pairs:,} snippet pairs of {self.drex_snippet:,} "
                                    f"states rank {states:,} snippet states, more than the "
                                    f"{MAX_DREX_STATES:,} allowed")


@dataclasses.dataclass(frozen=True)
class Preset:
    """How one study uses a section: its defaults, the fields it leaves out, and its own
    wording or bounds of some flags (`preset` builds it)."""

    section: type
    defaults: dict
    omit: tuple[str, ...] = ()
    help: dict = dataclasses.field(default_factory=dict)
    maximum: dict = dataclasses.field(default_factory=dict)

    def fields(self) -> list[dataclasses.Field]:
        """The section's fields this study has, in the section's order."""
        return [f for f in dataclasses.fields(self.section) if f.name not in self.omit]


def preset(section: type, *, omit: tuple[str, ...] = (), help: dict | None = None,
           maximum: dict | None = None, **defaults) -> Preset:
    """A study's use of `section` (see the module's docstring); raises `TypeError` for a
    name the section does not have."""
    names = {f.name for f in dataclasses.fields(section)}
    for name in (*defaults, *omit, *(help or {}), *(maximum or {})):
        if name not in names:
            raise TypeError(f"{section.__name__} has no field {name!r}")
    return Preset(section, defaults, tuple(omit), dict(help or {}), dict(maximum or {}))


def sections(**presets: Preset):
    """Class decorator, applied below ``@dataclasses.dataclass``: adds the fields of each
    section preset to a study config (after its own) and a read-only property per section
    name that returns the section built from the config's fields."""

    def decorate(cls):
        annotations = dict(inspect.get_annotations(cls))
        for name, use in presets.items():
            for field in use.fields():
                if field.name in annotations:
                    raise TypeError(f"{cls.__name__}.{field.name} is declared by the "
                                    f"{use.section.__name__} section")
                metadata = dict(field.metadata)
                if field.name in use.help:
                    metadata["help"] = use.help[field.name]
                if field.name in use.maximum:
                    metadata["maximum"] = use.maximum[field.name]
                annotations[field.name] = field.type
                setattr(cls, field.name, dataclasses.field(
                    default=use.defaults.get(field.name, field.default), metadata=metadata))
            setattr(cls, name, property(_reader(use), doc=f"The config's "
                                        f"{use.section.__name__} section."))
        cls.__annotations__ = annotations
        return cls

    return decorate


def _reader(use: Preset):
    kept = [f.name for f in use.fields()]
    # Left-out fields hold the study's default for them, else the section's.
    fixed = {name: value for name, value in use.defaults.items() if name not in kept}

    def read(config):
        return use.section(**fixed, **{name: getattr(config, name) for name in kept})

    return read
