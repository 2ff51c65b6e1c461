"""`diva reproduce --quick`: every table and figure written, from the store, resumable."""

import json

import pytest

from diva import cli
from diva.study.bicycle import model_free_variant
from diva.study.experiments import EXPERIMENTS, QUICK
from diva.study.experiments.bicycle import ROWS as BICYCLE_ROWS
from diva.study.experiments.bicycle import BicycleJob, bicycle_jobs


def _reproduce(capsys, out, *extra):
    code = cli.main(["reproduce", "--quick", "--out", str(out), "--jobs", "2", "--json",
                     *extra])
    assert code == 0
    return json.loads(capsys.readouterr().out)


@pytest.mark.slow  # two `diva reproduce --quick` runs, about 70 s
def test_quick_writes_every_table_and_figure_and_reruns_from_the_store(tmp_path, capsys):
    out = tmp_path / "docs"
    first = _reproduce(capsys, out)
    assert first["protocol"] == "quick"
    assert list(first["wall_s"]) == ["fig1", "sweep", "report", "bicycle", "bicycle page",
                                     "bicycle fidelity", "bicycle fidelity page",
                                     "D-REX comparison", "D-REX page",
                                     "index"]  # every experiment's parts, in order
    assert (out / "index.md").read_text().startswith("# The documentation, page by page")
    for name in ("figures/fig1_hill_car_f0.01.png", "figures/fig2_friction.png"):
        assert (out / name).stat().st_size > 10_000  # a drawn figure, not an empty canvas
    fig2 = (out / "figures" / "fig2_friction.md").read_text()
    budgets = [f"sarsa-{episodes}" for episodes, _, _ in QUICK.sarsa_budgets]
    for method in ("diva", "diva-mf", "diva-iter", f"sarsa-{QUICK.sarsa_episodes}", *budgets):
        assert f"| {method}: runs" in fig2 or f" {method}: runs" in fig2
    assert "## Optimality ratio" in fig2 and "grid 61 x 51" in fig2
    assert fig2.count("\n| 0 |") == 2 and fig2.count("\n| 0.02 |") == 2  # both tables
    bicycle = (out / "reproduce_bicycle.md").read_text()
    table = [line for line in bicycle.splitlines() if line.startswith(("| mujoco", "| randlov"))]
    assert len(table) == len(BICYCLE_ROWS)
    assert all(" 0/1 |" in line or " 1/1 |" in line for line in table)
    summary = (out / "reproduce.md").read_text()
    assert "| total |" in summary and "diva reproduce --quick" in summary
    assert first["files"]["sweep"]["ran"] == len(QUICK.sweep_jobs()) == \
        len(QUICK.frictions) * 4 + sum(len(f) * runs for _, f, runs in QUICK.sarsa_budgets)
    assert first["files"]["bicycle"]["ran"] == len(BICYCLE_ROWS) * QUICK.bicycle_runs

    drex = (out / "drex.md").read_text()
    assert "| 0.01 |" in drex and "| pendulum/swingup |" in drex and "| D-REX |" in drex
    assert first["files"]["D-REX comparison"]["ran"] == len(EXPERIMENTS["drex"].stored_jobs(
        QUICK))

    second = _reproduce(capsys, out)  # everything is in the store now
    assert second["files"]["sweep"]["ran"] == second["files"]["bicycle"]["ran"] == 0
    assert (out / "figures" / "fig2_friction.md").read_text() == fig2
    assert (out / "reproduce_bicycle.md").read_text() == bicycle
    assert (out / "drex.md").read_text() == drex


def test_bicycle_jobs_have_one_key_per_row_and_seed():
    jobs = bicycle_jobs(QUICK)
    assert len({(job.config_hash(), job.seed) for job in jobs}) == len(jobs)
    paper = BicycleJob("mujoco", "paper", "diva", 0, steps=QUICK.bicycle_steps)
    assert paper.bicycle_config().steps == QUICK.bicycle_steps
    assert paper.command(3) == "diva bicycle --model mujoco --recipe paper --steps 200 --runs 3"
    assert BicycleJob("randlov", "diva", "diva-mf", 0).command(20) == \
        "diva bicycle --model randlov --method diva-mf --runs 20"
    model_free = BicycleJob("randlov", "model-free", "diva-mf", 0)
    assert model_free.command(20) == "diva bicycle --model randlov --recipe model-free --runs 20"
    config = model_free.bicycle_config()
    assert config == model_free_variant("randlov") and config.method == "diva-mf"
    assert config.q_pairs == "same-state" and config.q_ranker == "quadratic"


@pytest.mark.parametrize("case", ["out_is_a_file", "db_not_sqlite", "address_no_ray"])
def test_bad_input_is_one_line_before_any_work(tmp_path, cli_error, case):
    target = tmp_path / "file.txt"
    target.write_text("not a folder, not a database")
    args = {"out_is_a_file": ["--out", str(target)],
            "db_not_sqlite": ["--out", str(tmp_path / "o"), "--db", str(target)],
            "address_no_ray": ["--out", str(tmp_path / "o"), "--address", "127.0.0.1:1"],
            }[case]
    code, err = cli_error(["reproduce", "--quick", *args])
    assert code == 2 and err.count("\n") == 1 and err.startswith("diva: error:")
    assert not (tmp_path / "o" / "figures").exists()  # nothing ran
