"""The experiment registry: `diva reproduce --list` and ``--experiment NAME``, the pages
rendered from the committed store, and ``docs/index.md`` holding every page."""

import json
import shutil
from pathlib import Path

import pytest

from diva import cli
from diva.study.experiments import EXPERIMENTS, FULL, find, index
from diva.study.experiments.pages import PAGES

DOCS = Path(__file__).parent.parent / "docs"


def test_the_index_lists_every_page_once_and_each_listed_page_exists():
    listed = [page for _, page, _, _ in index.rows()]
    assert len(listed) == len(set(listed))
    on_disk = {str(p.relative_to(DOCS)) for p in DOCS.glob("*.md")} - {index.PAGE}
    assert on_disk <= set(listed), sorted(on_disk - set(listed))
    assert all((DOCS / page).is_file() for page in listed)
    assert {chapter for chapter, *_ in index.rows()} <= set(index.CHAPTERS)


def test_the_committed_index_is_the_rendered_one():
    assert (DOCS / index.PAGE).read_text() == index.render()


def test_every_generated_page_names_the_command_the_catalogue_gives():
    for page in PAGES:
        if page.command:
            assert f"`{page.command}" in (DOCS / page.name).read_text(), page.name


def test_list_names_every_experiment_with_its_pages_and_stored_rows(capsys):
    assert cli.main(["reproduce", "--list", "--json"]) == 0
    listed = {e["name"]: e for e in json.loads(capsys.readouterr().out)["experiments"]}
    assert list(listed) == list(EXPERIMENTS)
    assert listed["friction"]["rows"] == len(FULL.sweep_jobs()) == 1130
    assert listed["bicycle"]["rows"] == 160 and listed["bicycle"]["pages"] == [
        "reproduce_bicycle.md"]
    with pytest.raises(Exception, match="no experiment 'fig3'"):
        find("fig3")


def test_one_experiment_renders_its_page_from_the_committed_store_and_nothing_else(
        tmp_path, capsys):
    out = tmp_path / "docs"
    out.mkdir()
    shutil.copy(DOCS / "results.sqlite", out / "results.sqlite")  # every row stored
    assert cli.main(["reproduce", "--experiment", "bicycle", "--out", str(out),
                     "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert (result["files"]["bicycle"]["ran"], result["files"]["bicycle"]["skipped"]) == (0, 160)
    page = (out / "reproduce_bicycle.md").read_text()
    committed = (DOCS / "reproduce_bicycle.md").read_text()
    # The same page but for the command, which names the other --out.
    assert page == committed.replace("`diva reproduce`", f"`diva reproduce --out {out}`")
    assert sorted(p.name for p in out.iterdir()) == ["figures", "reproduce_bicycle.md",
                                                      "results.sqlite"]


# Every experiment whose pages are rendered from stored rows (the friction sweep's are
# figures, tested by the quick reproduction), by its module.
STORED = [name.replace("-", "_") for name, e in EXPERIMENTS.items()
          if e.jobs is not None and name != "friction"]


def test_every_stored_row_experiment_is_checked_against_its_committed_pages():
    assert len(STORED) == 24 and {"bicycle_default", "drex", "hill_car_ranker", "suite_paper",
                                  "rank_iteration", "suite_tasks"} <= set(STORED)


@pytest.mark.parametrize("module", STORED)
def test_the_committed_pages_are_rendered_from_the_committed_store(module):
    import importlib

    from diva.study.experiments import Context

    chapter = importlib.import_module(f"diva.study.experiments.{module}")
    context = Context(FULL, DOCS, DOCS / "results.sqlite", "diva reproduce")
    pages = (chapter.render_pages(context) if hasattr(chapter, "render_pages")
             else {chapter.PAGE: chapter.render(context)})
    for page, text in pages.items():
        assert text == (DOCS / page).read_text(), page


def test_a_row_another_page_stored_is_the_same_row():
    # The default's upright runs of 30,000 steps from seed 1000 are the D-REX page's DIVA
    # runs: one key each, so `diva reproduce` runs them once for both pages.
    from diva.study.experiments import bicycle_default, drex

    default = {(j.config_hash(), j.seed) for j in bicycle_default.jobs(FULL)}
    diva = [j for j in drex.bicycle_jobs(drex.FULL) if dict(j.params)["method"] == "diva"]
    assert len(diva) == 20 and all((j.config_hash(), j.seed) in default for j in diva)
    others = [j for j in drex.bicycle_jobs(drex.FULL) if dict(j.params)["method"] != "diva"]
    assert not any((j.config_hash(), j.seed) in default for j in others)


def test_drex_defaults_are_the_settings_its_screen_chose():
    # The page computes the screen's choice from its stored rows and says whether
    # `--method drex` defaults to it.
    page = (DOCS / "drex.md").read_text()
    assert "(the default of `--method drex`)" in page and "(the default)." in page
    assert "**not** the default" not in page


def test_a_stored_job_experiment_runs_once_and_renders_from_its_rows(tmp_path, capsys):
    args = ["reproduce", "--experiment", "bicycle-fidelity", "--quick", "--out",
            str(tmp_path), "--json"]
    assert cli.main(args) == 0
    first = json.loads(capsys.readouterr().out)["files"]["bicycle fidelity"]
    page = (tmp_path / "bicycle_fidelity.md").read_text()
    assert (first["ran"], first["skipped"]) == (14, 0)
    assert page.count("\n| ") == 15 and "up to 1 s" in page  # header + one row per speed
    assert cli.main(args) == 0  # every row stored: nothing runs, the same page
    second = json.loads(capsys.readouterr().out)["files"]["bicycle fidelity"]
    assert (second["ran"], second["skipped"]) == (0, 14)
    assert (tmp_path / "bicycle_fidelity.md").read_text() == page
