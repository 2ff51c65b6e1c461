import itertools

import mujoco
import numpy as np
import pytest
from rerun.chunk import RrdReader

from diva.study import hill_car
from diva.study.bicycle import bicycle_run
from diva.viz import figures
from diva.viz.recording import record

PNG = b"\x89PNG\r\n\x1a\n"


def entity_rows(path) -> dict:
    rows: dict = {}
    for chunk in RrdReader(str(path)).store().stream().to_chunks():
        rows[chunk.entity_path] = rows.get(chunk.entity_path, 0) + chunk.num_rows
    return rows


def archetypes(path) -> dict:
    """Entity path -> the archetypes logged there (from the chunks' column names)."""
    found: dict = {}
    for chunk in RrdReader(str(path)).store().stream().to_chunks():
        names = chunk.to_record_batch().schema.names
        found.setdefault(chunk.entity_path, set()).update(
            name.split(":")[0] for name in names if ":" in name)
    return found


def legend_hidden(view) -> bool:
    legend = view.properties["PlotLegend"]
    return not legend.visible.as_arrow_array().to_pylist()[0]


def y_range(view) -> tuple[float, float]:
    axis = view.properties["ScalarAxis"]
    return tuple(axis.range.as_arrow_array().to_pylist()[0])


def has_blueprint(path) -> bool:
    return len(RrdReader(str(path)).blueprints()) == 1


@pytest.fixture(scope="module")
def hill_car_run():  # (result, artifacts) of a small diva-mf run
    config = hill_car.HillCarConfig(friction=0.01, mss_length=400, n_pairs=400, episodes=2,
                           method="diva-mf", transitions=300, pairs=100)
    return hill_car.hill_car_run(config, record=True)


def test_rank_iterates_have_a_tab_of_their_own():
    from diva.viz.recording import TABS, _blueprint

    for tab in TABS:
        blueprint = _blueprint("hill car", "U", [], iterations=3, decisions=True, tab=tab)
        layout, _ = blueprint.root_container.contents
        _, tabs = layout.contents
        assert [str(c.name) for c in tabs.contents] == list(TABS)
        phase, iterates = tabs.contents
        assert len(phase.contents) == 2  # the field and the decisions, readable in size
        utilities, decisions = iterates.contents  # a row of U_k, a row of decisions
        assert [str(v.name) for v in utilities.contents] == ["U_0", "U_1", "U_2"]
        assert "+ /iterations/2/decisions" in [str(c) for c in decisions.contents[2].contents]
        assert tabs.active_tab == TABS.index(tab)


def test_a_recording_up_to_a_step_keeps_the_whole_runs_layout(hill_car_run, tmp_path,
                                                                monkeypatch):
    import diva.viz.recording as recording

    layouts, stream = [], recording._stream

    def keep(path, app, blueprint):
        left = blueprint.root_container.contents[0].contents[0]  # 3D scene over the series
        layouts.append([y_range(view) for view in left.contents[1:]])
        return stream(path, app, blueprint)

    monkeypatch.setattr(recording, "_stream", keep)
    result, artifacts = hill_car_run
    whole = record(tmp_path / "whole.rrd", result, artifacts, grid_shape=(8, 12))
    cut = record(tmp_path / "cut.rrd", result, artifacts, grid_shape=(8, 12), upto=5)
    rows, whole_rows = entity_rows(cut), entity_rows(whole)
    assert rows["/episode/0/position"] == 5 + 2  # steps 0..5 and the series' style
    assert rows["/world/car"] == 6 < whole_rows["/world/car"]  # the 3D replay too
    assert rows["/phase/utility"] == whole_rows["/phase/utility"] == 1
    assert layouts[0] == layouts[1] and len(layouts[0]) == 3  # the whole run's y ranges


def test_hill_car_recording_holds_the_expected_entities(hill_car_run, tmp_path):
    result, artifacts = hill_car_run
    path = record(tmp_path / "hill.rrd", result, artifacts, grid_shape=(8, 12))
    rows = entity_rows(path)
    for entity in ("/config", "/metrics", "/mss", "/phase/utility", "/phase/decisions",
                   "/phase/q_decisions", "/phase/trajectory/0", "/phase/trajectory/1",
                   "/phase/axes", "/phase/axes/labels", "/phase/range"):
        assert entity in rows, sorted(rows)
    steps = artifacts.episodes[0]["steps"]
    assert rows["/episode/0/position"] == steps + 2  # every state and the series' style
    assert rows["/episode/0/action"] == steps + 1
    assert rows["/phase/utility"] == 1
    kinds = archetypes(path)
    assert has_blueprint(path)
    assert kinds["/phase/utility"] == {"DepthImage"} and kinds["/utility"] == {"Tensor"}
    assert kinds["/phase/decisions"] == {"SegmentationImage"}
    assert kinds["/phase"] == {"AnnotationContext"}
    assert kinds["/world"] == {"ViewCoordinates"}
    assert {"Boxes3D", "Transform3D"} <= kinds["/world/car/car"]  # the MJCF geom, coloured
    assert "LineStrips3D" in kinds["/world/track"]
    assert rows["/world/car"] == steps + 1  # the car's pose at every state
    assert "Points2D" in kinds["/phase/trajectory/0"]
    assert rows["/phase/trajectory/0"] == steps + 2


def test_hill_car_recording_shows_every_rank_iterate(tmp_path):
    config = hill_car.HillCarConfig(friction=0.01, mss_length=400, n_pairs=400, episodes=1,
                                    iterations=1, iteration_runs=2, holdout=1)
    result, artifacts = hill_car.hill_car_run(config, record=True)
    path = record(tmp_path / "it.rrd", result, artifacts, grid_shape=(8, 12))
    kinds = archetypes(path)
    for it in artifacts.history:
        assert kinds[f"/iterations/{it.iteration}/utility"] == {"DepthImage"}
        assert kinds[f"/iterations/{it.iteration}/decisions"] == {"SegmentationImage"}
    assert f"/iterations/{len(artifacts.history)}/utility" not in kinds
    assert kinds["/iterations"] == {"AnnotationContext"}


def translations(path, entity: str) -> np.ndarray:
    """The per-step Transform3D translations logged at `entity`, in step order."""
    rows = []
    for chunk in RrdReader(str(path)).store().stream().to_chunks():
        if chunk.entity_path == entity:
            batch = chunk.to_record_batch()
            steps = batch.column("step").to_pylist()
            values = batch.column("Transform3D:translation").to_pylist()
            rows += [(step, value[0]) for step, value in zip(steps, values, strict=True)]
    return np.array([value for _, value in sorted(rows)])


def test_the_bicycle_view_follows_the_frame_over_a_long_ride(tmp_path):
    import dataclasses

    from diva.study.bicycle import default_variant

    config = dataclasses.replace(default_variant("mujoco"), steps=600)
    path = record(tmp_path / "long.rrd", *bicycle_run(config, seed=0, record=True))
    frame, follow = translations(path, "/world/frame"), translations(path, "/world/follow")
    assert len(follow) == len(frame) >= 600 - 1 and frame[-1, 0] > 10.0  # it rode away
    for step in (0, len(frame) // 2, len(frame) - 1):  # the view's origin is under it
        np.testing.assert_allclose(follow[step], [frame[step, 0], frame[step, 1], 0.0])
    from diva.viz.recording import _bicycle_blueprint

    layout, texts = _bicycle_blueprint(True, ("nothing", "steer_left"),
                                        np.zeros((3, 4))).root_container.contents
    view, (state, action, _) = layout.contents[0], layout.contents[1].contents
    assert str(view.origin) == "/world/follow"  # the 3D view takes it as its origin
    assert "0 nothing, 1 steer_left" in str(action.name)  # the integers named
    assert legend_hidden(state) and legend_hidden(action)
    assert [str(v.origin) for v in texts.contents] == ["/config"]  # the config, readable


def test_bicycle_recording_replays_the_bodies(tmp_path):
    from diva.study.bicycle import BicycleConfig

    path = record(tmp_path / "b.rrd", *bicycle_run(BicycleConfig(model="mujoco", steps=60),
                                                   seed=0, record=True))
    rows = entity_rows(path)
    for body in ("frame", "rear_wheel", "front_wheel", "fork", "rider"):
        assert rows[f"/world/{body}"] >= 40  # a pose per step, up to the fall or the limit
    assert rows["/bicycle/tilt"] == rows["/world/frame"] + 1  # plus its static style row
    assert "/bicycle/utility" in rows
    assert has_blueprint(path)
    kinds = archetypes(path)
    geoms = [e for e in kinds if e.startswith("/world/") and e.count("/") == 3]
    assert len(geoms) >= 8 and any("Cylinders3D" in kinds[g] or "Ellipsoids3D" in kinds[g]
                                   for g in geoms)  # the wheels
    assert kinds["/world"] >= {"ViewCoordinates"}


def test_randlov_recording_draws_the_state_without_bodies(tmp_path):
    from diva.study.bicycle import default_variant

    result, artifacts = bicycle_run(default_variant("randlov", steps=50, mss=5), seed=1,
                                    record=True)
    (episode,) = artifacts.episodes
    assert artifacts.env is None and "poses" not in episode
    rows = entity_rows(record(tmp_path / "r.rrd", result, artifacts))
    assert rows["/bicycle/tilt"] == len(episode["states"]) + 1  # plus its style row
    assert "/bicycle/utility" in rows and not any(e.startswith("/world/") for e in rows)


def test_the_recorder_refuses_a_run_without_states(hill_car_run, tmp_path):
    from diva.errors import InvalidInputError

    result, _ = hill_car_run
    _, unrecorded = hill_car.hill_car_run(hill_car.HillCarConfig(
        friction=0.01, mss_length=300, n_pairs=300, episodes=1))
    with pytest.raises(InvalidInputError, match="record=True"):
        record(tmp_path / "none.rrd", result, unrecorded)
    assert not (tmp_path / "none.rrd").exists()


def test_friction_sweep_figure_data_and_png(tmp_path):
    from diva.study.runs.report import significant_frictions, sweep_statistics

    rng = np.random.default_rng(0)
    rows = [{"method": m, "friction": f, "seed": i, "success": True,
             "steps": int(base + (0 if f == 0.0 or m == "sarsa" else 40) + rng.integers(5))}
            for m, base in (("diva", 120), ("sarsa", 120)) for f in (0.0, 0.01)
            for i in range(8 if (m, f) == ("diva", 0.01) else 10)]
    stats = sweep_statistics(rows)
    assert stats["diva"]["runs"] == [10, 8]
    assert all(q >= 0 for s in stats.values() for q in s["q25"])  # a band cannot go below 0
    marks = {"diva": significant_frictions(stats, "diva")}
    assert marks == {"diva": [0.01]}  # 40 steps slower at 0.01, identical-ish at 0
    path = figures.friction_sweep(stats, tmp_path / "fig2.png", significant=marks)
    data = path.read_bytes()
    assert data[:8] == PNG and len(data) > 20_000


def test_bicycle_figures_are_pngs(tmp_path):
    rows = [{"mss": m, "length": n, "balanced_fraction": f}
            for m, n, f in ((1, 5, 0.5), (5, 5, 1.0), (1, 3, 0.2), (5, 3, 0.9))]
    a = figures.bicycle_data(rows, tmp_path / "data.png")
    states = np.zeros((200, 4))
    states[:, 1] = 0.01 * np.sin(np.arange(200) / 20)
    b = figures.bicycle_trajectory(states, 0.01, tmp_path / "trajectory.png")
    for path in (a, b):
        assert path.read_bytes()[:8] == PNG and path.stat().st_size > 10_000


def test_hill_car_panels_figure(hill_car_run, tmp_path):
    _, artifacts = hill_car_run
    env = artifacts.env
    fields = {"utility": np.random.default_rng(0).uniform(size=(6, 9)),
              "diva_actions": np.zeros((6, 9), dtype=int), "mss": artifacts.sequences}
    path = figures.hill_car_panels(fields, (-1.2, 0.5, -2.1, 2.1), list(env.task.actions),
                                   tmp_path / "fig1.png")
    assert path.read_bytes()[:8] == PNG and path.stat().st_size > 30_000


def test_suite_recording_holds_states_and_the_utility_field(tmp_path):
    from diva.study.suite import paper_config, suite_run

    config = paper_config(episodes=1, mss_length=300, push_length=100, n_pairs=500, hold=1,
                         starts="hanging")
    result, artifacts = suite_run(config, record=True)
    path = record(tmp_path / "suite.rrd", result, artifacts, grid_shape=(10, 10))
    rows = entity_rows(path)
    for entity in ("/config", "/metrics", "/phase/utility", "/phase/mss",
                   "/phase/trajectory/0", "/episode/0/action"):
        assert entity in rows, sorted(rows)
    assert rows["/episode/0/hinge_angle"] == rows["/episode/0/hinge_velocity"] == 1002
    assert rows["/episode/0/utility"] == rows["/episode/0/return"] == 1002
    assert has_blueprint(path)
    assert rows["/world/pole"] == 1001  # the pole swinging in the 3D scene


_SMALL_HILL_CAR = ("hill-car", "--episodes", "2", "--mss-length", "300", "--rank-pairs", "300")


@pytest.mark.parametrize("as_json", [True, False])
def test_a_failing_recording_costs_no_result(tmp_path, capsys, monkeypatch, as_json):
    """The result is printed before the recording is written; the recording failing late
    (after its first chunks are on disk) is one stderr line and exit 1, and leaves neither
    a partial file nor a changed file at the path."""
    import json

    from diva import cli
    from diva.viz import recording

    def disk_full(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(recording, "log_body_poses", disk_full)  # the hill car's last step
    path = tmp_path / "run.rrd"
    path.write_bytes(b"an earlier recording")
    code = cli.main([*_SMALL_HILL_CAR, "--rrd", str(path), *(["--json"] if as_json else [])])
    out, err = capsys.readouterr()
    assert code == 1
    failed = [line for line in err.splitlines() if "recording failed" in line]
    assert failed == ["diva: recording failed: OSError: [Errno 28] No space left on device"]
    if as_json:
        result = json.loads(out)  # exactly the one object, printed before the recording
        assert len(result["episodes"]) == 2 and result["summary"]["success_rate"] == 1.0
    else:
        assert "success 100% of 2 episodes" in out and "rerun recording:" not in out
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.rrd"]
    assert path.read_bytes() == b"an earlier recording"


def test_a_recording_is_renamed_into_place_when_complete(tmp_path, capsys):
    from diva import cli

    path = tmp_path / "run.rrd"
    assert cli.main([*_SMALL_HILL_CAR, "--rrd", str(path)]) == 0
    out = capsys.readouterr().out
    # The summary first, then the recording's line; nothing but the finished file is left.
    assert out.index("success 100% of 2 episodes") < out.index(f"rerun recording: {path}")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.rrd"]
    assert has_blueprint(path) and "/phase/utility" in entity_rows(path)


def test_a_long_floor_is_drawn_where_the_bodies_are():
    # The suite walker's floor is a 500 m strip whose centre is 248 m down the x axis.
    from dm_control import suite

    from diva.viz.scene import _primitive

    model = suite.load("walker", "stand").physics.model.ptr
    floor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "floor")
    box = _primitive(model, floor, np.array([255, 255, 255, 255], dtype=np.uint8))
    centre = box.centers.as_arrow_array().to_pylist()[0]
    world_x = model.geom_pos[floor][0] + centre[0]
    half = box.half_sizes.as_arrow_array().to_pylist()[0][0]
    assert world_x - half <= 0.0 <= world_x + half  # the drawn piece covers the origin


def test_phase_views_have_axes_and_the_decisions_their_own_view():
    from diva.viz.recording import PhaseGrid, _blueprint, series_views

    kinds = [("position", "position (m)", np.array([-0.5, 0.5])),
             ("action", "action (0 backward, 1 neutral)", [0, 1])]
    blueprint = _blueprint("hill car", "U", series_views(kinds, episodes=3), decisions=True)
    layout, texts = blueprint.root_container.contents
    left, phase = layout.contents  # the 3D scene and the series; the phase plane
    _, position, action = left.contents  # a series view per kind, legend off the data
    assert [str(c) for c in position.contents] == [f"+ /episode/{k}/position" for k in range(3)]
    assert legend_hidden(position) and legend_hidden(action)
    # The y ranges fixed to the data (with a margin), not fitted to what has streamed in.
    assert y_range(position) == pytest.approx((-0.55, 0.55))
    assert y_range(action) == pytest.approx((-0.3, 1.3))
    field, decisions = phase.contents
    assert [str(v.origin) for v in texts.contents] == ["/config", "/metrics"]
    assert str(field.origin) == str(decisions.origin) == "/phase"
    grid = PhaseGrid([-1.2, -2.0], [0.5, 2.0], shape=(5, 9))
    # Tick positions land on the image's columns and rows at the bounds.
    np.testing.assert_allclose(grid.pixels([[-1.2, 2.0], [0.5, -2.0]]), [[0, 0], [8, 4]])


def test_the_significance_key_appears_only_where_sarsa_ran(tmp_path, monkeypatch):
    from diva.study.runs.report import sweep_statistics

    legends = []

    def keep(fig, path):
        legends.append([t.get_text() for t in fig.axes[0].get_legend().get_texts()])
        return path

    monkeypatch.setattr(figures, "_save", keep)
    rows = [{"method": m, "friction": f, "seed": i, "success": True, "steps": 100 + i}
            for m in ("diva", "sarsa") for f in (0.0, 0.01) for i in range(3)]
    figures.friction_sweep(sweep_statistics(rows), tmp_path / "a.png")
    figures.friction_sweep(sweep_statistics([r for r in rows if r["method"] == "diva"]),
                           tmp_path / "b.png")
    with_sarsa, without = legends
    assert any("differs from SARSA" in t for t in with_sarsa)
    assert not any("differs from SARSA" in t for t in without)


@pytest.mark.parametrize("frictions", [(0.0, 0.02), tuple(np.arange(13) * 0.0025)])
def test_the_friction_ticks_do_not_overlap(tmp_path, monkeypatch, frictions):
    # The quick protocol's two points once drew 9 ticks of "0.0000" .. "0.0200" into
    # each other; every tick label's box must stay clear of its neighbours'.
    from diva.study.runs.report import sweep_statistics

    boxes = []

    def keep(fig, path):
        fig.canvas.draw()
        renderer = fig.canvas.get_renderer()
        boxes.extend(t.get_window_extent(renderer) for t in fig.axes[0].get_xticklabels()
                     if t.get_text() and t.get_visible())
        return path

    monkeypatch.setattr(figures, "_save", keep)
    rows = [{"method": "diva", "friction": float(f), "seed": 0, "success": True,
             "steps": 100} for f in frictions]
    figures.friction_sweep(sweep_statistics(rows), tmp_path / "a.png")
    boxes.sort(key=lambda box: box.x0)
    assert len(boxes) >= 3
    assert all(a.x1 + 2 < b.x0 for a, b in itertools.pairwise(boxes))
