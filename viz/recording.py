"""Headless rerun recordings (`.rrd` files; open them with ``rerun FILE.rrd``).

Every recording carries a default blueprint (the layout the viewer opens with): the 3D
scene drawn from the MJCF model (Z up, every geom in its colour, the bodies moving with
the time cursor), the phase plane (utility field, decisions, MSS, trajectories) and the
time series, side by side and named. Timelines: ``step`` (control steps) and ``sim_time``
(simulated seconds); per-step data go through rerun's columnar `send_columns`, so a
30,000-step episode records in well under a second.

Entities:
- ``/config``, ``/metrics``: the run's configuration and summary (text).
- ``/world/...``: the model's geoms (`diva.viz.scene`); the hill car adds ``/world/track``.
- ``/phase/utility``: U on a grid of the phase plane as a `DepthImage` (U minus its
  minimum, viridis, with its range); ``/utility`` holds the same values unshifted as a
  `Tensor` (exact value on hover). Pixel (0, 0) is the top-left corner: position to the
  right, speed (or rate) upwards.
- ``/phase/decisions`` (and ``/phase/q_decisions`` for the Qutility): the best action per
  grid state as a `SegmentationImage`, the actions named by the `AnnotationContext` at
  ``/phase`` (hill car in the paper's colours: forward red, backward blue, neutral green).
- ``/phase/axes``, ``/phase/axes/labels``, ``/phase/range``: the phase image's frame,
  labelled ticks in state units and axis names, and the field's colour range (rerun draws
  no axes over an image); the decisions have a view of their own beside the field's.
- ``/phase/mss``: the MSS states; ``/phase/trajectory/<k>``: episode ``k``'s state at each
  step, in the field's pixel coordinates (the blueprint shows them up to the cursor).
- ``/episode/<k>/<state>``, ``/episode/<k>/action``: named series (hill car, suite), one
  time-series view per kind (a task with more than 4 state components: one view for the
  state), each kind in its own hue, darker for earlier episodes; the view's title is the
  key (the legend, drawn over the data, is off; hovering a line names it) and names the
  actions' integers. Bicycle: ``/bicycle/<state>``, ``/bicycle/action`` (a view each),
  ``/bicycle/utility``.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import mujoco
import numpy as np
import rerun as rr
import rerun.blueprint as rrb
from matplotlib import colormaps

from diva.errors import InvalidInputError
from diva.tasks.randlov import DT as RANDLOV_DT
from diva.viz.scene import log_body_poses, log_model, time_indexes

ACTION_RGB = {"backward": (31, 119, 180), "neutral": (44, 160, 44), "forward": (214, 39, 40)}
_SERIES_RGB = [tuple(int(255 * c) for c in colormaps["tab10"](k)[:3]) for k in range(10)]
_KIND_MAPS = ("Blues", "Greens", "Oranges", "Purples", "Reds", "Greys")
SHOWN = 5  # episodes drawn (series, trajectories, the replay is the first's)


def _shade(kind: int, episode: int) -> tuple[int, int, int]:
    """A series' colour: its kind's hue (position blue, speed green, action orange, ...),
    darker for earlier episodes, so kinds and episodes both read apart."""
    level = 0.95 - 0.12 * (episode % 5)
    return tuple(int(255 * c) for c in colormaps[_KIND_MAPS[kind % 6]](level)[:3])


@contextmanager
def _stream(path, app: str, blueprint: rrb.Blueprint) -> Iterator[rr.RecordingStream]:
    """A recording written to a hidden temporary file beside `path`, renamed to `path` when
    the block ends; if the block raises, the temporary file is removed and `path` is left
    as it was, so a failed recording never leaves a half-written `.rrd`."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    # Beside the path (the rename stays on one file system); the name cut so that a path
    # name near the 255-byte limit still leaves room for the suffix.
    stem = path.name.encode()[:200].decode(errors="ignore")
    partial = path.with_name(f".{stem}.{os.getpid()}.partial")
    recording = rr.RecordingStream(app, recording_id=f"{app}-{path.stem}")
    try:
        recording.save(partial, default_blueprint=blueprint)
        yield recording
        recording.flush()
        recording.disconnect()  # closes the file sink: every chunk is on disk
        os.replace(partial, path)
    finally:
        if partial.exists():
            recording.disconnect()
            partial.unlink()


def _growing() -> list:
    # Show each trajectory from its first step up to the time cursor.
    return [rrb.VisibleTimeRange("step", start=rrb.TimeRangeBoundary.infinite(),
                                 end=rrb.TimeRangeBoundary.cursor_relative())]


def series_views(kinds: list[tuple], episodes: int,
                 root: str = "/episode") -> list[rrb.TimeSeriesView]:
    """One time-series view per series kind ``(entity leaf, title, values)``, holding that
    kind for every episode ``root/<k>/<leaf>``, its y range fixed to `values` (all of
    them, so the view does not fit itself to what has streamed in so far); the key is the
    title (the legend, drawn over the data, is off; hovering a line names it)."""
    shades = " (episodes 0, 1, ...: dark to light)" if episodes > 1 else ""
    return [rrb.TimeSeriesView(
        origin=root, name=title + shades,
        contents=[f"+ {root}/{k}/{leaf}" for k in range(episodes)],
        axis_y=_y_axis(values), plot_legend=rrb.PlotLegend(visible=False))
        for leaf, title, values in kinds]


def _y_axis(values) -> rrb.ScalarAxis | None:
    # The values' range and a margin (an integer series: 0.3, less than half a step).
    if values is None or np.size(values) == 0:
        return None
    values = np.asarray(values, dtype=float)
    lo, hi = float(np.min(values)), float(np.max(values))
    if np.all(values == np.round(values)):
        margin = 0.3
    else:
        margin = 0.05 * (hi - lo) or 0.5
    return rrb.ScalarAxis(range=(lo - margin, hi + margin))


def _actions_title(actions: tuple[str, ...]) -> str:
    # The actions' names (up to 9) beside their integers, once, in the view's title.
    named = ", ".join(f"{i} {n}" for i, n in enumerate(actions))
    return "action" + (f" ({named})" if 0 < len(actions) <= 9 else "")


TABS = ("phase plane", "iterates")  # the right column's tabs with rank iteration


def _blueprint(scene: str | None, phase: str | None, series: list[rrb.TimeSeriesView],
               iterations: int = 0, decisions: bool = False,
               tab: str = TABS[0], eye: rrb.EyeControls3D | None = None) -> rrb.Blueprint:
    # Left: the 3D scene over the time series (a view per kind); right: the phase plane's
    # field and, under it in a view of their own (an overlay mixed the two colour maps),
    # the decisions, each with the axes, the MSS and the episodes; with rank iteration, a
    # second tab holds every iterate's U and decisions (in the same column they were too
    # small to read), the viewer opening on `tab`.
    left = ([rrb.Spatial3DView(origin="/world", name=scene, eye_controls=eye)]
            if scene is not None else [])
    left += series
    right = []
    if phase is not None:
        shared = ["+ /phase/axes/**", "+ /phase/mss", "+ /phase/trajectory/**"]
        right.append(rrb.Spatial2DView(origin="/phase", name=phase, time_ranges=_growing(),
                                       contents=["+ /phase/utility", "+ /phase/range",
                                                 *shared]))
        if decisions:
            right.append(rrb.Spatial2DView(
                origin="/phase", name="greedy decisions (colour = action)",
                time_ranges=_growing(),
                contents=["+ /phase/decisions", "+ /phase/q_decisions", *shared]))
    column = [rrb.Vertical(*right, name=TABS[0])] if right else []
    if iterations:
        # Per rank-iteration iterate, two views: U_k, and its greedy decisions (not one
        # over the other: mixed, neither colour map reads).
        axes = ["+ /iterations/{k}/axes/**"]
        rows = [rrb.Horizontal(*(
            rrb.Spatial2DView(origin=f"/iterations/{k}", name=name.format(k=k),
                              contents=[c.format(k=k) for c in layers + axes])
            for k in range(iterations)))
            for name, layers in (("U_{k}", ["+ /iterations/{k}/utility",
                                              "+ /iterations/{k}/range"]),
                                 ("U_{k}: greedy decisions",
                                  ["+ /iterations/{k}/decisions"]))]
        column = [rrb.Tabs(*column, rrb.Vertical(*rows, name=TABS[1]),
                           active_tab=TABS.index(tab))]
    # The 3D scene as tall as the series views together.
    shares = ([len(series)] if scene is not None else []) + [1] * len(series)
    columns = [rrb.Vertical(*left, row_shares=shares), *column]
    return _with_panels(rrb.Horizontal(*columns))


def _with_panels(layout, texts: tuple[str, ...] = ("config", "metrics")) -> rrb.Blueprint:
    # The step timeline selected (not the wall-clock log time), side panels folded away,
    # the run's config (and metrics) readable in text views under the layout.
    # `state=` is the panel argument from rerun-sdk 0.41 on (`expanded=` is gone in 0.45).
    layout = rrb.Vertical(layout, rrb.Horizontal(*(
        rrb.TextDocumentView(origin=f"/{name}", name=name) for name in texts)),
        row_shares=[4, 1])
    return rrb.Blueprint(layout, rrb.TimePanel(timeline="step", state="expanded"),
                         rrb.BlueprintPanel(state="collapsed"),
                         rrb.SelectionPanel(state="collapsed"))


def _text(recording, config: dict | None, summary: dict | None) -> None:
    if config is not None:
        recording.log("config", rr.TextDocument(json.dumps(config, indent=1)), static=True)
    if summary is not None:
        recording.log("metrics", rr.TextDocument(json.dumps(summary, indent=1)), static=True)


def _series(recording, entity: str, values, dt: float, name: str | None = None,
            colour=None) -> None:
    # An action's integers drawn as they are: zoomed out, the viewer's default averages
    # neighbouring points (actions 0 and 2 would read as 1).
    exact = "Off" if entity.endswith("/action") else None
    recording.log(entity, rr.SeriesLines(names=[name or entity.rsplit("/", 1)[-1]],
                                         colors=[colour or _SERIES_RGB[0]],
                                         aggregation_policy=exact), static=True)
    recording.send_columns(
        entity, indexes=time_indexes(len(values), dt),
        columns=rr.Scalars.columns(scalars=np.asarray(values, dtype=float)))


def _field(recording, values: np.ndarray, dims: tuple[str, str], entity="phase/utility"):
    """U on the grid: a viridis depth image (U - min, with its range) for the phase view,
    and the unshifted values as a tensor."""
    recording.log(entity, _depth(values), static=True)
    recording.log("utility", rr.Tensor(values.astype(np.float32), dim_names=dims,
                                       value_range=(float(np.min(values)),
                                                    float(np.max(values)))), static=True)


def _depth(values: np.ndarray) -> rr.DepthImage:
    """A field as a viridis depth image, shifted to start at 0, with its range."""
    lo, hi = float(np.min(values)), float(np.max(values))
    return rr.DepthImage((values - lo).astype(np.float32), meter=1.0, colormap="viridis",
                         depth_range=(0.0, hi - lo))


def _annotate_actions(recording, names, root: str = "phase") -> None:
    palette = [ACTION_RGB.get(n, _SERIES_RGB[(k + 1) % 10]) for k, n in enumerate(names)]
    recording.log(root, rr.AnnotationContext(
        [rr.AnnotationInfo(id=k, label=n, color=palette[k]) for k, n in enumerate(names)]),
                  static=True)


def _trajectory(recording, entity: str, points: np.ndarray, dt: float, colour) -> None:
    recording.log(entity, rr.Points2D.from_fields(colors=[colour], radii=[0.6]), static=True)
    recording.send_columns(
        entity, indexes=time_indexes(len(points), dt),
        columns=rr.Points2D.columns(positions=points))


class PhaseGrid:
    """A (position, speed) grid and the map between states and image pixels."""

    def __init__(self, low, high, shape=(60, 90)):
        self.low, self.high = np.asarray(low, float), np.asarray(high, float)
        self.rows, self.cols = shape
        self.positions = np.linspace(self.low[0], self.high[0], self.cols)
        self.speeds = np.linspace(self.high[1], self.low[1], self.rows)  # top row = fast
        grid = np.stack(np.meshgrid(self.positions, self.speeds), axis=-1)
        self.states = grid.reshape(-1, 2)

    def pixels(self, states) -> np.ndarray:
        """Image coordinates (column, row) of (position, speed) states."""
        states = np.asarray(states, float)
        col = (states[:, 0] - self.low[0]) / (self.high[0] - self.low[0]) * (self.cols - 1)
        row = (self.high[1] - states[:, 1]) / (self.high[1] - self.low[1]) * (self.rows - 1)
        return np.stack([col, row], axis=1)


def log_axes(recording, root: str, grid: PhaseGrid, names: tuple[str, str],
             values: np.ndarray | None = None, ticks: int = 5) -> None:
    """Axes drawn around the phase image at `root` (rerun's 2D views have none over an
    image): a frame, `ticks` labelled ticks per axis in state units, the axes' names and,
    for a field `values`, its colour range (viridis: dark = low U, yellow = high U)."""
    w, h = grid.cols - 1, grid.rows - 1
    tick = 0.025 * max(w, h)
    strips = [np.array([[-0.5, -0.5], [w + 0.5, -0.5], [w + 0.5, h + 0.5], [-0.5, h + 0.5],
                        [-0.5, -0.5]])]
    points, labels = [], []

    def text(value, span):  # 3 significant digits of the span: no -0.000642 for 0
        return f"{0.0 if abs(value) < 1e-3 * span else value:.3g}"

    span = grid.high - grid.low
    for value in np.linspace(grid.low[0], grid.high[0], ticks):  # x: the first component
        col = grid.pixels([[value, grid.low[1]]])[0, 0]
        strips.append(np.array([[col, h + 0.5], [col, h + 0.5 + tick]]))
        points.append([col, h + 0.5 + 3 * tick])
        labels.append(text(value, span[0]))
    for value in np.linspace(grid.low[1], grid.high[1], ticks):  # y: the second, upwards
        row = grid.pixels([[grid.low[0], value]])[0, 1]
        strips.append(np.array([[-0.5, row], [-0.5 - tick, row]]))
        points.append([-0.5 - 4 * tick, row])
        labels.append(text(value, span[1]))
    points += [[w / 2, h + 0.5 + 6 * tick], [-0.5 - 4 * tick, -0.5 - 3 * tick]]
    labels += [f"{names[0]} →", f"↑ {names[1]}"]
    recording.log(f"{root}/axes", rr.LineStrips2D(strips, colors=[(90, 90, 90)],
                                                  radii=[0.08]), static=True)
    recording.log(f"{root}/axes/labels", rr.Points2D(points, labels=labels, radii=[0.01],
                                                     colors=[(40, 40, 40)],
                                                     show_labels=True), static=True)
    if values is not None:  # the field's colour range, below the x axis's name
        recording.log(f"{root}/range", rr.Points2D(
            [[w / 2, h + 0.5 + 10 * tick]], radii=[0.01], colors=[(40, 40, 40)],
            labels=[f"U: {np.min(values):.3g} (dark) to {np.max(values):.3g} (yellow)"],
            show_labels=True), static=True)


def decision_map(env, utility, grid: PhaseGrid) -> np.ndarray:
    """Best depth-1 action index of `utility` at every grid state, ``(rows, cols)``."""
    from diva.hooks import hook
    from diva.lookahead import LookAhead
    from diva.simulator import MuJoCoSimulator, preserved

    sim = MuJoCoSimulator.from_env(env)
    lookahead = LookAhead(sim, utility, depth=1)
    set_state = hook(env.task, "set_state", needed_for="a decision map")
    actions = np.empty(len(grid.states), dtype=int)
    with preserved(sim):
        for i, state in enumerate(grid.states):
            set_state(env.physics, state)
            actions[i] = lookahead.best_action()
    return actions.reshape(grid.rows, grid.cols)


def poses_from_states(env, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The world poses ``(T, nbody, 3)``, ``(T, nbody, 4)`` of every body at each state
    vector (set through the task's `set_state`, forward kinematics only); the physics is
    restored afterwards."""
    from diva.hooks import hook
    from diva.simulator import MuJoCoSimulator, preserved

    set_state = hook(env.task, "set_state", needed_for="a 3D replay")
    model, data = env.physics.model.ptr, env.physics.data.ptr
    positions = np.empty((len(states), model.nbody, 3))
    quaternions = np.empty((len(states), model.nbody, 4))
    with preserved(MuJoCoSimulator.from_env(env)):
        for t, state in enumerate(states):
            set_state(env.physics, state)
            mujoco.mj_kinematics(model, data)
            positions[t], quaternions[t] = data.xpos, data.xquat
    return positions, quaternions


def _until(episodes: list[dict], upto: int | None) -> list[dict]:
    """The episodes' states and actions up to step `upto` (all of them for None)."""
    if upto is None:
        return episodes
    return [{**e, "states": e["states"][:upto + 1], "actions": e["actions"][:upto + 1]}
            for e in episodes]


def record(path, result: dict, artifacts, grid_shape: tuple[int, int] | None = None,
           upto: int | None = None, tab: str = TABS[0]) -> Path:
    """Writes the recording of a preset's run (`diva.study.presets`: its ``run(config,
    record=True)`` returns `result` and `artifacts`) to `path`, laid out for its task:
    the hill car's phase plane, the bicycle's balance state (3D on MuJoCo), a suite
    task's body and a slice of U.

    Args:
      grid_shape: rows and columns of the utility field (None: the task's own).
      upto: the episodes' steps up to that one only, the layout and the fields as for the
        whole run (the viewer, which opens on the last step, shows step `upto`).
      tab: with rank iteration, the tab of `TABS` the viewer opens on (the hill car's).
    """
    if tab not in TABS:
        raise InvalidInputError(f"tab must be one of {TABS}, got {tab!r}")
    if not artifacts.episodes or "states" not in artifacts.episodes[0]:
        raise InvalidInputError("nothing to record: run the preset with record=True")
    from diva.study import bicycle, hill_car  # their task names (the study's, not ours)

    task = result["task"]
    if task == hill_car.TASK:
        if artifacts.ranker is None:
            raise InvalidInputError("the hill car's recording draws the utility: record a "
                                    "DIVA run, not a yardstick")
        return _record_hill_car(path, result, artifacts, grid_shape or (60, 90), upto, tab)
    if task == bicycle.TASK:
        return _record_bicycle(path, result, artifacts, upto)
    return _record_suite(path, result, artifacts, grid_shape or (90, 90), upto)


def _config_text(result: dict) -> dict:
    return {"task": result["task"], **result["config"]}


def _record_hill_car(path, result: dict, artifacts, grid_shape, upto, tab) -> Path:
    history = getattr(artifacts, "history", None)
    shown = artifacts.episodes[:SHOWN]
    states = np.concatenate([e["states"] for e in shown]) if shown else np.zeros((0, 2))
    actions = np.concatenate([e["actions"] for e in shown]) if shown else np.zeros(0)
    names = tuple(artifacts.env.task.actions)
    kinds = [("position", "position (m)", states[:, 0]), ("speed", "speed (m/s)", states[:, 1]),
             ("action", _actions_title(names), [0, len(names) - 1] if len(actions) else None)]
    blueprint = _blueprint("hill car", "utility U, MSS, episodes",
                           series_views(kinds, len(shown)),
                           iterations=len(history or ()), decisions=True, tab=tab)
    with _stream(path, "diva_hill_car", blueprint) as recording:
        _log_hill_car(recording, result, artifacts, grid_shape, upto)
    return Path(path)


def _log_hill_car(recording, result: dict, artifacts, grid_shape, upto) -> None:
    env, ranker = artifacts.env, artifacts.ranker
    names = list(env.task.actions)
    history = getattr(artifacts, "history", None)
    _text(recording, _config_text(result), result["summary"])
    model = env.physics.model.ptr
    log_model(recording, model)
    low, high = env.task.state_bounds()
    track_x = np.linspace(low[0], high[0], 200)
    track = np.stack([track_x, np.zeros_like(track_x),
                      [env.physics.track_height(x) for x in track_x]], axis=1)
    recording.log("world/track", rr.LineStrips3D([track], colors=[(90, 90, 90)],
                                                 radii=[0.004]), static=True)
    grid = PhaseGrid(low, [env.task.goal_position, high[1]], grid_shape)
    utility = ranker.decision_function(grid.states).reshape(grid.rows, grid.cols)
    _field(recording, utility, ("speed", "position"))
    log_axes(recording, "phase", grid, ("position (m)", "speed (m/s)"), utility)
    _annotate_actions(recording, names)
    for sequence in artifacts.sequences:
        recording.log("phase/mss", rr.Points2D(grid.pixels(sequence), radii=0.4,
                                               colors=(255, 255, 255)), static=True)
        recording.log("mss", rr.Points2D(sequence, radii=0.004), static=True)
    decisions = decision_map(env, ranker, grid)
    recording.log("phase/decisions", rr.SegmentationImage(decisions), static=True)
    for it in history or ():
        # Each iterate's utility and greedy decisions, beside the selected one's (phase/,
        # whose map is not computed again).
        values = it.utility.decision_function(grid.states).reshape(grid.rows, grid.cols)
        recording.log(f"iterations/{it.iteration}/utility", _depth(values), static=True)
        log_axes(recording, f"iterations/{it.iteration}", grid,
                 ("position (m)", "speed (m/s)"), values, ticks=3)
        recording.log(f"iterations/{it.iteration}/decisions", rr.SegmentationImage(
            decisions if it.utility is ranker else decision_map(env, it.utility, grid)),
                      static=True)
    if history:
        _annotate_actions(recording, names, "iterations")
    policy = artifacts.policy
    if hasattr(policy, "qutility"):
        q_actions = policy.qutility.best_actions(grid.states).reshape(grid.rows, grid.cols)
        recording.log("phase/q_decisions", rr.SegmentationImage(q_actions, opacity=0.5),
                      static=True)
    dt = env.control_timestep()
    episodes = _until(artifacts.episodes[:SHOWN], upto)
    for k, episode in enumerate(episodes):
        states, colour = episode["states"], _SERIES_RGB[k % 10]
        _trajectory(recording, f"phase/trajectory/{k}", grid.pixels(states), dt, colour)
        _series(recording, f"episode/{k}/position", states[:, 0], dt, f"position {k} (m)",
                _shade(0, k))
        _series(recording, f"episode/{k}/speed", states[:, 1], dt, f"speed {k} (m/s)",
                _shade(1, k))
        _series(recording, f"episode/{k}/action", episode["actions"], dt, f"action {k}",
                _shade(2, k))
    if episodes:
        log_body_poses(recording, model, *poses_from_states(env, episodes[0]["states"]), dt)


def _record_suite(path, result: dict, artifacts, grid_shape, upto) -> Path:
    """A suite task's recording: the body in 3D, framed by the model's extent; per
    episode U(s_t), the return so far and the planner's best predicted score per
    decision; the state's positions and velocities (named), the controls; and a 2-D slice
    of U through the first episode's states over two components (`slice_components`)."""
    from diva.actions import action_table
    from diva.hooks import hook

    env, ranker = artifacts.env, artifacts.ranker
    bounds = hook(env.task, "state_bounds")
    pair = (slice_components(env, ranker, artifacts.episodes[0]["states"])
            if ranker is not None and bounds is not None and artifacts.episodes else None)
    action_names, _ = action_table(env)
    names = _state_names(env, artifacts.episodes)
    derived = _derived_series(artifacts)
    phase = None if pair is None else (
        "utility, MSS, episodes" if len(names) == 2 else
        f"U over {names[pair[0]]} x {names[pair[1]]}, the rest at episode 0's mean state")
    blueprint = _blueprint(result["task"], phase,
                           _suite_series(env, artifacts, action_names, derived),
                           eye=_framing(env.physics.model.ptr))
    with _stream(path, "diva_suite", blueprint) as recording:
        _log_suite(recording, result, artifacts, derived, bounds, pair, grid_shape, upto)
    return Path(path)


def _state_names(env, episodes) -> list[str]:
    from diva.hooks import hook

    width = episodes[0]["states"].shape[1] if episodes else 0
    return list(hook(env.task, "state_names") or [f"state_{i}" for i in range(width)])


def _framing(model) -> rrb.EyeControls3D:
    """The 3D view's eye: at the model's centre (`mjModel.stat`), looking at it from the
    front and a little above, three extents away, Z up."""
    centre = np.asarray(model.stat.center, dtype=float)
    extent = float(model.stat.extent)
    return rrb.EyeControls3D(position=centre + extent * np.array([0.0, -2.5, 0.8]),
                             look_target=centre, eye_up=(0.0, 0.0, 1.0))


def slice_components(env, utility, states: np.ndarray) -> tuple[int, int]:
    """The two state components a recording's 2-D slice of U spans: the task's
    ``slice_components`` hook if it declares one, else the two along which U changes most
    over `states` (each moved across its bounds, the others kept)."""
    from diva.hooks import hook

    declared = hook(env.task, "slice_components")
    if declared is not None:
        return int(declared[0]), int(declared[1])
    width = states.shape[1]
    if width == 2:
        return 0, 1
    low, high = hook(env.task, "state_bounds")()
    probe = states[:: max(1, len(states) // 50)]
    spread = []
    for i in range(width):
        moved = [probe.copy(), probe.copy()]
        moved[0][:, i], moved[1][:, i] = low[i], high[i]
        values = [utility.decision_function(m) for m in moved]
        spread.append(float(np.mean(np.abs(values[1] - values[0]))))
    first, second = np.argsort(spread)[::-1][:2]
    return int(first), int(second)


def _derived_series(artifacts) -> list[dict[str, np.ndarray]]:
    """Per shown episode, the series computed from it, once for the views' ranges and the
    logged lines: ``utility`` (U at each state), ``return`` (the return so far, from 0 at
    the start) and ``predicted`` (each decision's best predicted score), where known."""
    derived = []
    for episode in artifacts.episodes[:SHOWN]:
        series = {}
        if artifacts.ranker is not None:
            series["utility"] = np.asarray(
                artifacts.ranker.decision_function(episode["states"]), dtype=float)
        if "rewards" in episode:
            series["return"] = np.concatenate([[0.0], np.cumsum(episode["rewards"])])
        if "scores" in episode:
            series["predicted"] = episode["scores"]
        derived.append(series)
    return derived


_DERIVED_TITLES = {"utility": "U(s_t): the learned utility along the episode",
                   "return": "return so far (the task's reward, summed)",
                   "predicted": "planner: best plan's predicted score"}


def _suite_series(env, artifacts, action_names, derived) -> list[rrb.TimeSeriesView]:
    """The views: U(s_t), the return so far and the planner's predicted score (each
    episode), the state's positions and velocities (a view per group, its components
    named in its title; a 2-component state: a view each), and the actions or
    controls."""
    episodes = artifacts.episodes[:SHOWN]
    if not episodes:
        return []
    names = _state_names(env, episodes)
    model = env.physics.model.ptr
    states = np.concatenate([e["states"] for e in episodes])
    actions = np.concatenate([e["actions"] for e in episodes])
    views = []
    for leaf, title in _DERIVED_TITLES.items():
        values = [series[leaf] for series in derived if leaf in series]
        if values:
            views += series_views([(leaf, title, np.concatenate(values))], len(episodes))
    if len(names) <= 2:
        views += series_views([(n, n, states[:, i]) for i, n in enumerate(names)],
                              len(episodes))
    else:
        for group, members in _groups(names).items():
            views.append(_grouped("/episode", [f"{k}/{names[i]}" for k in range(len(episodes))
                                               for i in members],
                                  f"{group}: " + ", ".join(names[i] for i in members),
                                  states[:, members]))
    if actions.ndim == 2:
        views.append(_grouped("/episode", [
            f"{k}/control/{_actuator(model, j)}" for k in range(len(episodes))
            for j in range(model.nu)],
            "controls: " + ", ".join(_actuator(model, j) for j in range(model.nu)), actions))
    else:
        views += series_views([("action", _actions_title(tuple(action_names)),
                                [0, len(action_names) - 1])], len(episodes))
    return views


def _groups(names: list[str]) -> dict[str, list[int]]:
    """State components by kind: velocities (named ``*_velocity``), positions, the rest
    (activations, episode parameters)."""
    groups: dict[str, list[int]] = {"positions": [], "velocities": [], "other": []}
    for i, name in enumerate(names):
        kind = ("velocities" if name.endswith("velocity") else
                "other" if name.startswith(("act_", "geom_", "body_", "site_")) else
                "positions")
        groups[kind].append(i)
    return {k: v for k, v in groups.items() if v}


def _grouped(root: str, leaves: list[str], title: str, values) -> rrb.TimeSeriesView:
    return rrb.TimeSeriesView(origin=root, name=title + " (hover a line for its name)",
                              contents=[f"+ {root}/{leaf}" for leaf in leaves],
                              axis_y=_y_axis(values),
                              plot_legend=rrb.PlotLegend(visible=False))


def _actuator(model, j: int) -> str:
    return mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, j) or f"u{j}"


def _log_suite(recording, result: dict, artifacts, derived, bounds, pair, grid_shape,
               upto) -> None:
    from diva.hooks import hook

    env, ranker = artifacts.env, artifacts.ranker
    _text(recording, _config_text(result), result["summary"])
    model = env.physics.model.ptr
    log_model(recording, model)
    names = _state_names(env, artifacts.episodes)
    dt = env.control_timestep()
    whole = artifacts.episodes[:SHOWN]
    episodes = _until(whole, upto)
    for k, episode in enumerate(episodes):
        states = episode["states"]
        for i in range(states.shape[1]):
            _series(recording, f"episode/{k}/{names[i]}", states[:, i], dt,
                    f"{names[i]} {k}", _shade(i, k))
        kinds = states.shape[1]
        # U and the return per state, the predicted score per decision, up to the cut.
        for shade, (leaf, label) in enumerate((("utility", "U"), ("return", "return"),
                                               ("predicted", "predicted")), start=1):
            if leaf in derived[k]:
                values = derived[k][leaf]
                _series(recording, f"episode/{k}/{leaf}", values[:len(states)], dt,
                        f"{label} {k}", _shade(kinds + shade, k))
        actions = episode["actions"]
        if actions.ndim == 2:  # a sampling planner's controls: one series per actuator
            for j in range(actions.shape[1]):
                name = _actuator(model, j)
                _series(recording, f"episode/{k}/control/{name}", actions[:, j], dt,
                        f"{name} {k}", _shade(kinds + j, k))
        else:
            _series(recording, f"episode/{k}/action", actions, dt, f"action {k}",
                    _shade(kinds, k))
    if episodes and hook(env.task, "set_state") is not None:
        log_body_poses(recording, model, *poses_from_states(env, episodes[0]["states"]), dt)
    if pair is not None:  # U on a 2-D slice through the first episode's states
        i, j = pair
        shown = np.concatenate([*artifacts.sequences, *(e["states"] for e in whole)])
        # The task's bounds, widened to every state drawn on the slice (spins exceed them).
        low = np.minimum(bounds()[0], shown.min(axis=0))[[i, j]]
        high = np.maximum(bounds()[1], shown.max(axis=0))[[i, j]]
        grid = PhaseGrid(low, high, grid_shape)
        full = np.repeat(whole[0]["states"].mean(axis=0)[None], len(grid.states), axis=0)
        full[:, [i, j]] = grid.states
        values = ranker.decision_function(full).reshape(grid.rows, grid.cols)
        _field(recording, values, (names[j], names[i]))
        log_axes(recording, "phase", grid, (names[i], names[j]), values)
        for sequence in artifacts.sequences:
            recording.log("phase/mss", rr.Points2D(grid.pixels(sequence[:, [i, j]]),
                                                   radii=0.4, colors=(255, 255, 255)),
                          static=True)
        for k, episode in enumerate(episodes):
            _trajectory(recording, f"phase/trajectory/{k}",
                        grid.pixels(episode["states"][:, [i, j]]), dt, _SERIES_RGB[k % 10])


_BICYCLE_STATES = ("handlebar", "tilt", "handlebar_rate", "tilt_rate")


def _bicycle_actions(config: dict | None) -> tuple[str, ...]:
    from diva.tasks.bicycle import control_table  # the run's table: the paper's 5 or 9

    return tuple(control_table((config or {}).get("actions", "5"), 0.0))


def _record_bicycle(path, result: dict, artifacts, upto) -> Path:
    """A bicycle recording: on MuJoCo every body's pose per step (the episode's
    ``poses``) over the model's geoms; on either model the balance state and actions
    over time, and a slice of U."""
    (episode,) = artifacts.episodes
    states, actions, poses = episode["states"], episode["actions"], episode.get("poses")
    if upto is not None:
        end = upto + 1
        states, actions = states[:end], actions[:end]
        poses = None if poses is None else (poses[0][:end], poses[1][:end])
    env = artifacts.env
    dt = env.control_timestep() if env is not None else RANDLOV_DT
    ranker = artifacts.ranker
    blueprint = _bicycle_blueprint(poses is not None, _bicycle_actions(result["config"]),
                                   states)
    with _stream(path, "diva_bicycle", blueprint) as recording:
        _log_bicycle(recording, states, actions, dt,
                     None if ranker is None else ranker.decision_function,
                     {**_config_text(result), "seed": episode["seed"]})
        if poses is not None:
            model = env.physics.model.ptr
            log_model(recording, model)
            log_body_poses(recording, model, *poses, dt)
            log_follow(recording, model, poses[0], dt)
    return Path(path)


FOLLOW = "world/follow"  # the 3D view's origin: the frame's ground point, without its turn


def log_follow(recording, model, positions: np.ndarray, dt: float) -> None:
    """Logs `FOLLOW` per step at the bicycle frame's (x, y) on the ground: the 3D view
    takes it as its origin, so its camera moves with the bicycle (not rolling with its
    lean) over a 30,000-step ride of hundreds of metres."""
    frame = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "frame")
    ground = positions[:, frame].copy()
    ground[:, 2] = 0.0
    recording.send_columns(FOLLOW, indexes=time_indexes(len(positions), dt),
                           columns=rr.Transform3D.columns(translation=ground))


def _bicycle_blueprint(scene: bool, actions: tuple[str, ...],
                       states: np.ndarray) -> rrb.Blueprint:
    state = rrb.TimeSeriesView(
        origin="/bicycle", name="balance state (rad, rad/s): handlebar blue, tilt orange, "
        "handlebar_rate green, tilt_rate red",
        contents=[f"+ /bicycle/{name}" for name in _BICYCLE_STATES],
        axis_y=_y_axis(states), plot_legend=rrb.PlotLegend(visible=False))
    action = rrb.TimeSeriesView(origin="/bicycle", name=_actions_title(actions),
                                contents="+ /bicycle/action",
                                axis_y=_y_axis([0, len(actions) - 1]),
                                plot_legend=rrb.PlotLegend(visible=False))
    utility = rrb.Spatial2DView(origin="/bicycle/utility",
                                name="U(tilt, tilt rate), handlebar at rest")
    view = rrb.Spatial3DView(origin="/" + FOLLOW, contents="/world/**",
                             name="bicycle (camera follows the frame)",
                             eye_controls=rrb.EyeControls3D(
                                 position=(-3.0, -3.0, 2.0), look_target=(0.5, 0.0, 0.6)))
    return _with_panels(rrb.Horizontal(*([view] if scene else []),
                                       rrb.Vertical(state, action, utility)),
                        texts=("config",))


def _log_bicycle(recording, states, actions, dt, utility, config) -> None:
    _text(recording, config, None)
    for k, name in enumerate(_BICYCLE_STATES):
        _series(recording, f"bicycle/{name}", states[:, k], dt, f"{name} (rad, rad/s)",
                _SERIES_RGB[k])
    _series(recording, "bicycle/action", actions, dt, "action", _SERIES_RGB[4])
    if utility is not None:  # U over (tilt, tilt rate), handlebar and its rate at 0
        grid = PhaseGrid([-0.2, -1.0], [0.2, 1.0], (61, 81))
        states_grid = np.zeros((len(grid.states), 4))
        states_grid[:, 1], states_grid[:, 3] = grid.states[:, 0], grid.states[:, 1]
        values = utility(states_grid).reshape(grid.rows, grid.cols)
        _field(recording, values, ("tilt_rate", "tilt"), entity="bicycle/utility")
        log_axes(recording, "bicycle/utility", grid, ("tilt (rad)", "tilt rate (rad/s)"),
                 values, ticks=3)  # a small view: 5 labels per axis ran together
