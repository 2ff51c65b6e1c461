"""`diva reproduce --quick`: every table and figure written, from the store, resumable."""

import json

import pytest

from diva import cli
from diva.study.bicycle import model_free_variant
from diva.study.experiments import EXPERIMENTS, QUICK
from diva.study.experiments.bicycle import ROWS as BICYCLE_ROWS
from diva.study.experiments.bicycle import bicycle_job, bicycle_jobs, row_command, row_config


def _reproduce(capsys, out, *extra):
    code = cli.main(["reproduce", "--quick", "--out", str(out), "--jobs", "2", "--json",
                     *extra])
    assert code == 0
    return json.loads(capsys.readouterr().out)


@pytest.mark.slow  # two `diva reproduce --quick` runs, about 2 min
def test_quick_writes_every_table_and_figure_and_reruns_from_the_store(tmp_path, capsys):
    out = tmp_path / "docs"
    first = _reproduce(capsys, out)
    assert first["protocol"] == "quick"
    assert list(first["wall_s"]) == ["fig1", "hill car", "hill car page", "hill car ranker",
                                     "hill car ranker page", "oracle", "oracle page",
                                     "sweep", "report", "model-free", "model-free page",
                                     "rank iteration", "rank iteration pages",
                                     "rank iteration maps",
                                     "bicycle", "bicycle page",
                                     "bicycle default", "bicycle default pages",
                                     "bicycle ablation", "bicycle ablation page",
                                     "bicycle visibility", "bicycle visibility page",
                                     "bicycle diagnosis", "bicycle diagnosis page",
                                     "bicycle qutility", "bicycle qutility page",
                                     "bicycle signal", "bicycle signal page",
                                     "bicycle model-free", "bicycle model-free pages",
                                     "bicycle same-state", "bicycle same-state page",
                                     "bicycle agreement", "bicycle agreement page",
                                     "bicycle mf-goal", "bicycle mf-goal page",
                                     "bicycle results", "bicycle results page",
                                     "bicycle data figure", "bicycle trajectory figure",
                                     "bicycle search", "bicycle search page",
                                     "bicycle fidelity", "bicycle fidelity page",
                                     "suite paper recipes", "suite paper pages",
                                     "suite reversibility", "suite default",
                                     "suite default page", "suite tasks",
                                     "suite tasks pages", "planning", "planning page",
                                     "D-REX comparison", "D-REX page",
                                     "index"]  # every experiment's parts, in order
    assert (out / "index.md").read_text().startswith("# The documentation, page by page")
    for name in ("figures/fig1_hill_car_f0.01.png", "figures/fig2_friction.png",
                 "figures/rank_iteration_maps.png", "figures/bicycle_data.png",
                 "figures/bicycle_trajectory.png"):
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
    # The model-free page ran three of the table's rows before it (Randløv's equations: the
    # paper's recipe, model-based and model-free, and this project's variant): one run each.
    names = list(EXPERIMENTS)
    before = {(j.config_hash(), j.seed) for name in names[:names.index("bicycle")]
              for j in EXPERIMENTS[name].stored_jobs(QUICK)}
    table_jobs = bicycle_jobs(QUICK)
    assert len(table_jobs) == len(BICYCLE_ROWS) * QUICK.bicycle_runs
    assert sum((j.config_hash(), j.seed) in before for j in table_jobs) == 3
    assert first["files"]["bicycle"]["ran"] == len(table_jobs) - 3

    drex = (out / "drex.md").read_text()
    assert "| 0.01 |" in drex and "| pendulum/swingup |" in drex and "| D-REX |" in drex
    # A row an earlier experiment stored is not run again (the default's upright run is
    # D-REX's DIVA run on the bicycle, the hill-car page's at friction 0.01 on the hill car).
    earlier = {(j.config_hash(), j.seed) for name in names[:names.index("drex")]
               for j in EXPERIMENTS[name].stored_jobs(QUICK)}
    drex_jobs = EXPERIMENTS["drex"].stored_jobs(QUICK)
    shared = sum((j.config_hash(), j.seed) in earlier for j in drex_jobs)
    assert shared == 2  # the hill car's DIVA row at friction 0.01 too
    assert first["files"]["D-REX comparison"]["ran"] == len(drex_jobs) - shared
    # Every page of the bicycle chapter has its table, one row per row of its experiment.
    for name in ("bicycle-default", "bicycle-ablation", "bicycle-visibility",
                 "bicycle-diagnosis", "bicycle-qutility",
                 "bicycle-signal", "bicycle-model-free", "bicycle-same-state",
                 "bicycle-agreement", "bicycle-mf-goal", "bicycle-results",
                 "bicycle-search"):
        for page in (p for p in EXPERIMENTS[name].pages if p.endswith(".md")):
            text = (out / page).read_text()
            lines = text.splitlines()
            heads = {lines[k - 1] for k, line in enumerate(lines) if line.startswith("|---")}
            body = [line for line in lines if line.startswith("| ") and line not in heads]
            assert len(body) >= 2 and f"(experiment `{name}`, quick protocol)" in text, page
    default = (out / "bicycle_default.md").read_text()
    assert "| `diva bicycle --model mujoco --steps 200 --runs 1 --seed 1000` | " in default

    second = _reproduce(capsys, out)  # everything is in the store now
    assert second["files"]["sweep"]["ran"] == second["files"]["bicycle"]["ran"] == 0
    assert (out / "figures" / "fig2_friction.md").read_text() == fig2
    assert (out / "reproduce_bicycle.md").read_text() == bicycle
    assert (out / "drex.md").read_text() == drex
    # Several experiments, in the order given, once each; no summary page for a part.
    (out / "reproduce.md").unlink()
    some = _reproduce(capsys, out, "--experiment", "oracle", "--experiment", "hill-car",
                      "--experiment", "oracle")
    assert list(some["wall_s"]) == ["oracle", "oracle page", "hill car", "hill car page"]
    assert "summary" not in some["files"] and not (out / "reproduce.md").exists()


def test_bicycle_jobs_have_one_key_per_row_and_seed():
    jobs = bicycle_jobs(QUICK)
    assert len({(job.config_hash(), job.seed) for job in jobs}) == len(jobs)
    assert row_config("mujoco", "paper", "diva", QUICK.bicycle_steps).steps == 200
    assert row_command("mujoco", "paper", "diva", 200, 3) == \
        "diva bicycle --model mujoco --recipe paper --steps 200 --runs 3"
    assert row_command("randlov", "diva", "diva-mf", 30000, 20) == \
        "diva bicycle --model randlov --method diva-mf --runs 20"
    assert row_command("randlov", "model-free", "diva-mf", 30000, 20) == \
        "diva bicycle --model randlov --recipe model-free --runs 20"
    config = row_config("randlov", "model-free", "diva-mf", 30000)
    assert config == model_free_variant("randlov") and config.method == "diva-mf"
    assert config.q_pairs == "same-state" and config.q_ranker == "quadratic"
    # The recipe's name is in the key, not passed to the run: the run is the config's.
    job = bicycle_job("randlov", "model-free", "diva-mf", 7)
    assert job.config()["recipe"] == "model-free" and job.params[job.labels:] == tuple(
        (k, v) for k, v in job.params if k != "recipe")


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
