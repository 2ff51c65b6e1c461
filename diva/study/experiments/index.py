"""``docs/index.md``: every page of the documentation with its question in one line and
what makes it, rendered from the registry (`diva.study.experiments.EXPERIMENTS`) and the
catalogue of the other pages (`diva.study.experiments.pages.PAGES`)."""

from __future__ import annotations

from diva.study.experiments.base import Context, Experiment
from diva.study.experiments.pages import PAGES

PAGE = "index.md"
CHAPTERS = ("overview", "hill car", "rank iteration", "bicycle", "bicycle, model-free", "suite",
            "baselines", "engineering")


def rows() -> list[tuple[str, str, str, str]]:
    """(chapter, page, question, made by) for every page: the registry's experiments'
    pages first (made by ``diva reproduce --experiment NAME``), then the catalogue's."""
    from diva.study.experiments import EXPERIMENTS

    made = [(e.chapter, page, question, f"`diva reproduce --experiment {e.name}`")
            for e in EXPERIMENTS.values() if e.name != "index"
            for page, question in e.questions()]
    made += [(p.chapter, p.name, p.question, f"`{p.command}`" if p.command else "by hand")
             for p in PAGES]
    return made


def render() -> str:
    """The index page."""
    from diva.study.experiments import EXPERIMENTS

    lines = ["# The documentation, page by page\n\n",
             "Made by `diva reproduce --experiment index` from the experiment registry "
             "(`diva.study.experiments`, whose experiments `diva reproduce --list` names) "
             "and the catalogue of the pages no experiment writes yet "
             "(`diva.study.experiments.pages`). *Made by* is the command that writes the "
             "page (a `diva reproduce --experiment` page is rendered from the stored rows "
             "of `docs/results.sqlite`), or *by hand*: a page written from the pages and "
             f"commands it names. {len(EXPERIMENTS) - 1} experiments, "
             f"{len(rows())} pages.\n"]
    every = rows()
    for chapter in CHAPTERS:
        lines.append(f"\n## {chapter[0].upper()}{chapter[1:]}\n\n"
                     "| page | question | made by |\n|---|---|---|\n")
        lines += [f"| [{page}]({page}) | {question} | {made} |\n"
                  for where, page, question, made in every if where == chapter]
    return "".join(lines)


def _parts(context: Context):
    return [("index", lambda: context.write(PAGE, render()))]


EXPERIMENT = Experiment("index", "engineering", "Which page answers which question, and "
                        "what makes it?", (PAGE,), _parts)
