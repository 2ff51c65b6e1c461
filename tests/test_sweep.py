import json
import sqlite3
from pathlib import Path

import pytest

import diva
import diva.study.runs.jobs as jobs
import diva.study.runs.sweep as sweep
from diva.study.runs.jobs import friction_jobs, parse_frictions, parse_methods, sweep_job
from diva.study.runs.report import write_report
from diva.study.runs.store import ResultStore


def fake_run(seed, method, friction, **config):
    """A stand-in run of a sweep job: instant, deterministic, and it counts its calls,
    each as (method, friction, seed)."""
    fake_run.calls.append((method, friction, seed))
    if getattr(fake_run, "fail_on", None) == (method, friction, seed):
        raise RuntimeError("worker died")
    steps = 100 + int(1000 * friction) + seed + (50 if method == "sarsa" else 0)
    return {"steps": steps, "success": True, "transitions": 999, "learn_s": 0.0,
            "evaluate_s": 0.0, "wall_s": 0.0}


def _named(job) -> tuple[str, float, int]:
    return job.method, job.friction, job.seed


@pytest.fixture
def fake(monkeypatch):
    fake_run.calls = []
    fake_run.fail_on = None
    monkeypatch.setattr(jobs, "sweep_run", fake_run)
    return fake_run


def test_parse_specs():
    assert parse_frictions("0:0.01:0.0025") == [0.0, 0.0025, 0.005, 0.0075, 0.01]
    assert parse_frictions("0.01,0.02") == [0.01, 0.02]
    for bad in ("0:0.1:0.01", "a:b:c", "0.02:0.01:0.005", "0:0.01:0", "", "-0.01"):
        with pytest.raises(ValueError, match="frictions"):
            parse_frictions(bad)
    assert parse_methods("diva,sarsa") == ["diva", "sarsa"]
    with pytest.raises(ValueError, match="methods"):
        parse_methods("diva,dqn")
    with pytest.raises(ValueError, match="runs"):
        friction_jobs([0.01], ["diva"], 0)


def test_config_hash_separates_configurations_not_seeds():
    assert sweep_job("diva", 0.01, 0).config_hash() == sweep_job("diva", 0.01, 5).config_hash()
    assert sweep_job("diva", 0.01, 0).config_hash() != sweep_job("diva", 0.02, 0).config_hash()
    assert sweep_job("sarsa", 0.01, 0, 100).config_hash() != \
        sweep_job("sarsa", 0.01, 0, 50).config_hash()


def test_diva_iter_jobs_are_their_own_configuration():
    iterated = sweep_job("diva-iter", 0.01, 0).config()
    assert iterated["iterations"] == jobs.ITERATIONS and iterated["method"] == "diva-iter"
    plain = sweep_job("diva", 0.01, 0).config()
    # The rank-iteration fields stay out of plain DIVA's configuration: the hashes of
    # runs stored before rank iteration existed are unchanged.
    assert "iterations" not in plain and "holdout" not in plain
    assert sweep_job("diva-iter", 0.01, 0).config_hash() != \
        sweep_job("diva", 0.01, 0).config_hash()
    assert jobs.hill_car_config("diva-iter", 0.01, 7).method == "diva"
    # The store's method and friction columns are the sweep's, not in the key.
    job = sweep_job("diva-iter", 0.01, 7)
    assert (job.method, job.friction) == ("diva-iter", 0.01)
    assert "columns" not in job.config() and job.config()["task"] == "hill_car/reach_top"


def test_a_diva_iter_job_reports_its_transitions_and_iterations(monkeypatch):
    monkeypatch.setattr(jobs, "ITERATIONS", 1)
    from diva.study import hill_car

    original = hill_car.HillCarConfig

    def small(**kwargs):  # a tiny budget: 2 greedy runs, 1 held-out start
        return original(**kwargs, iteration_runs=2, holdout=1, mss_length=300, n_pairs=300)

    monkeypatch.setattr(hill_car, "HillCarConfig", small)
    metrics = sweep_job("diva-iter", 0.01, 2).run()
    assert [h["iteration"] for h in metrics["iterations"]][:1] == [0]
    assert metrics["transitions"] == metrics["iterations"][-1]["transitions"] > 299


def test_rerun_skips_finished_runs(tmp_path, fake):
    db = tmp_path / "runs.sqlite"
    jobs = friction_jobs([0.0, 0.01], ["diva", "sarsa"], 3)
    first = sweep.run_sweep(jobs, db=db, n_jobs=1)
    assert first["ran"] == 12 and len(fake.calls) == 12
    second = sweep.run_sweep(jobs, db=db, n_jobs=1)
    assert second == {**second, "ran": 0, "skipped": 12} and len(fake.calls) == 12


def test_a_key_listed_twice_runs_once(tmp_path, fake):
    # Two pages' rows may be one run: the list holds it twice, the sweep runs it once.
    jobs = friction_jobs([0.0], ["diva"], 2)
    result = sweep.run_sweep([*jobs, jobs[0]], db=tmp_path / "runs.sqlite", n_jobs=1)
    assert (result["ran"], result["skipped"]) == (2, 1) and len(fake.calls) == 2


def test_a_crash_mid_sweep_loses_nothing_and_redoes_nothing(tmp_path, fake):
    db = tmp_path / "runs.sqlite"
    jobs = friction_jobs([0.0, 0.01], ["diva"], 4)
    fake.fail_on = _named(jobs[5])
    with pytest.raises(RuntimeError, match="worker died"):
        sweep.run_sweep(jobs, db=db, n_jobs=1)
    store = ResultStore(db)
    stored = store.finished()
    store.close()
    assert len(stored) == 5  # the five runs before the crash, each whole
    fake.fail_on = None
    fake.calls = []
    sweep.run_sweep(jobs, db=db, n_jobs=1)
    assert fake.calls == [_named(j) for j in jobs[5:]]  # only the missing runs ran
    rows = sqlite3.connect(db).execute("SELECT COUNT(*), COUNT(DISTINCT seed) FROM runs")
    assert rows.fetchone() == (8, 4)


def test_two_stores_on_one_database(tmp_path, fake):
    db = tmp_path / "runs.sqlite"
    a, b = ResultStore(db), ResultStore(db)
    job = sweep_job("diva", 0.01, 0)
    metrics = fake_run(0, "diva", 0.01)
    a.add("friction", job, metrics, {})
    b.add("friction", job, metrics, {})  # the same run from a second sweep: ignored
    b.add("friction", sweep_job("diva", 0.01, 1), metrics, {})
    assert len(a.finished()) == 2 and len(b.finished()) == 2
    row = json.loads(a.connection.execute("SELECT config FROM runs").fetchone()[0])
    assert row["method"] == "diva" and row["friction"] == 0.01
    a.close()
    b.close()


def test_report_writes_the_figure_and_table(tmp_path, fake):
    db = tmp_path / "runs.sqlite"
    sweep.run_sweep(friction_jobs([0.0, 0.01, 0.02], ["diva", "sarsa"], 4), db=db, n_jobs=1)
    written = write_report(db=db, out=tmp_path / "out")
    png = (tmp_path / "out" / "fig2_friction.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000
    table = (tmp_path / "out" / "fig2_friction.md").read_text()
    assert "| 0.01 | 4 / 0 / 112 ± 1 | 4 / 0 / 162 ± 1 | p = 0.029 (DIVA faster) |" in table
    assert written["runs"] == 24


def test_report_and_sweep_cli_errors(tmp_path, cli_error):
    for args, message in ((["report", "--db", str(tmp_path / "none.sqlite")], "no results"),
                          (["sweep", "friction", "--frictions", "0:1:0.1"], "frictions"),
                          (["sweep", "friction", "--methods", "ppo"], "methods"),
                          (["sweep", "friction", "--runs", "0"], "--runs")):
        code, err = cli_error(args)
        assert code == 2 and message in err and "Traceback" not in err


@pytest.mark.xdist_group("ray")  # one local Ray instance at a time
def test_ray_backend_runs_a_tiny_sweep(tmp_path, monkeypatch):
    ray = pytest.importorskip("ray")
    # A RAY_ADDRESS where nothing answers: without --address the sweep still starts its
    # own local instance (ray.init alone would try to join that address).
    monkeypatch.setenv("RAY_ADDRESS", "127.0.0.1:1")
    db = tmp_path / "runs.sqlite"
    jobs = friction_jobs([0.01], ["diva"], 2)
    result = sweep.run_sweep(jobs, db=db, backend="ray", n_jobs=2)
    assert result["ran"] == 2 and not ray.is_initialized()
    store = ResultStore(db)
    rows = store.rows()
    store.close()
    assert sorted(r["seed"] for r in rows) == [0, 1] and all(r["success"] for r in rows)


def test_a_version_1_store_is_read_as_it_is_and_upgraded_by_a_writer(tmp_path, fake):
    from diva.study.runs import store as store_module

    db = tmp_path / "v1.sqlite"
    old = sqlite3.connect(db)  # a store as diva-rl wrote it before the oracle table
    old.execute(store_module._RUNS)
    old.execute(f"PRAGMA application_id={store_module.APPLICATION_ID}")
    old.execute("PRAGMA user_version=1")
    old.commit()
    old.close()
    before = db.read_bytes()
    reader = ResultStore(db, readonly=True)
    assert reader.rows() == [] and reader.oracle_episodes("key", 0.01, (5, 5)) == {}
    reader.close()
    assert db.read_bytes() == before  # reading changed nothing
    writer = ResultStore(db)
    assert writer.connection.execute("PRAGMA user_version").fetchone()[0] == 2
    writer.add_oracle("key", 0.01, (5, 5), [{"seed": 0, "steps": 90, "success": True}])
    assert writer.oracle_episodes("key", 0.01, (5, 5)) == {
        0: {"seed": 0, "steps": 90, "success": True}}
    assert writer.oracle_episodes("key", 0.01, (7, 5)) == {}  # another grid: not that one
    writer.close()


def test_the_oracle_is_solved_once_and_read_back_after(tmp_path, fake, monkeypatch):
    import diva.study.oracle as oracle

    db = tmp_path / "runs.sqlite"
    sweep.run_sweep(friction_jobs([0.0, 0.01], ["diva"], 3), db=db, n_jobs=1)
    solved = []
    real_solve = oracle.solve

    def counted(friction, *grid, **kwargs):
        solved.append(friction)
        return real_solve(friction, *grid, **kwargs)

    monkeypatch.setattr(oracle, "solve", counted)
    # In this process (n_jobs=1), where the counter sees every solve.
    first = write_report(db=db, out=tmp_path / "a", oracle=True, grid=(31, 25), n_jobs=1)
    assert sorted(solved) == [0.0, 0.01]
    stored = db.read_bytes()
    write_report(db=db, out=tmp_path / "b", oracle=True, grid=(31, 25))
    assert sorted(solved) == [0.0, 0.01]  # the second report solved nothing
    # ... and, with nothing new to keep, wrote nothing: the same bytes, no -wal beside.
    assert db.read_bytes() == stored and not Path(f"{db}-wal").exists()
    a, b = (Path(first["table"]).read_text(), (tmp_path / "b" / "fig2_friction.md").read_text())
    assert a.split("## Optimality ratio")[1] == b.split("## Optimality ratio")[1]
    write_report(db=db, out=tmp_path / "c", oracle=True, grid=(33, 25), n_jobs=1)
    assert len(solved) == 4  # another grid is another oracle
    # A store whose oracle row was tampered with is refused in one line.
    connection = sqlite3.connect(db)
    connection.execute("UPDATE oracle SET steps = -3 WHERE seed = 1")
    connection.commit()
    connection.close()
    with pytest.raises(diva.InvalidInputError, match="oracle row"):
        write_report(db=db, out=tmp_path / "d", oracle=True, grid=(31, 25))


def test_a_report_on_a_read_only_store_solves_the_oracle_and_stores_nothing(
        tmp_path, fake, monkeypatch):
    import diva.study.runs.report as report

    db = tmp_path / "runs.sqlite"
    sweep.run_sweep(friction_jobs([0.01], ["diva"], 2), db=db, n_jobs=1)
    before = db.read_bytes()
    # Not writable (as a read-only file or folder is to a user who is not root).
    monkeypatch.setattr(report.os, "access", lambda path, mode: False)
    lines = []
    write_report(db=db, out=tmp_path / "out", oracle=True, grid=(31, 25), echo=lines.append)
    assert "not stored" in lines[0] and db.read_bytes() == before
    assert not Path(f"{db}-wal").exists()
    from diva.study.oracle import model_hash

    reader = ResultStore(db, readonly=True)
    assert reader.oracle_episodes(model_hash(), 0.01, (31, 25)) == {}
    reader.close()


def test_result_changes_names_differing_leaves_and_ignores_timings_and_new_metrics():
    from diva.study.runs.jobs import result_changes

    stored = {"steps": 120, "success": True, "wall_s": 1.0,
              "iterations": [{"close_pairs": 98545}, {"close_pairs": 3}]}
    same = {**stored, "wall_s": 2.5, "transitions": 400}  # a timing, and a newer metric
    assert result_changes(stored, same) == []
    moved = {**same, "iterations": [{"close_pairs": 98546}, {"close_pairs": 3}]}
    assert result_changes(stored, moved) == [("iterations.0.close_pairs", 98545, 98546)]
    assert result_changes(stored, {**same, "steps": 121}) == [("steps", 120, 121)]


def test_the_oracle_solved_one_friction_per_process_gives_the_same_episodes():
    from diva.study.runs.report import solve_optimal

    wanted = [(0.0, 3), (0.02, 3)]
    in_turn = solve_optimal(wanted, (31, 25), n_jobs=1)  # each rollout on every core
    solved = []
    assert solve_optimal(wanted, (31, 25), solved=solved, n_jobs=2) == in_turn
    assert [(friction, grid) for _, friction, grid, _ in solved] == [(0.0, (31, 25)),
                                                                    (0.02, (31, 25))]
