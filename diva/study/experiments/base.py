"""What an experiment is: a name, the question it answers, the pages it writes, its stored
rows, and its parts (each timed by `diva reproduce`); and how much of the paper a
reproduction runs (`Protocol`)."""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable
from pathlib import Path
from typing import Any

from diva.study.runs.jobs import METHODS, friction_jobs, parse_frictions


@dataclasses.dataclass(frozen=True)
class Protocol:
    """How much of the paper a reproduction runs."""

    name: str
    frictions: tuple[float, ...]
    runs: int  # per friction and method
    sarsa_episodes: int
    oracle_grid: tuple[int, int]
    bicycle_runs: int  # per table row
    bicycle_steps: int
    fig1_shape: tuple[int, int]  # phase grid of Fig. 1 (speeds x positions)
    fidelity_seconds: float  # each passive bicycle run of the fidelity page
    # Other SARSA(λ) training budgets in Fig. 2's table: (episodes, frictions, runs).
    sarsa_budgets: tuple[tuple[int, tuple[float, ...], int], ...] = ()

    def sweep_jobs(self) -> list:
        """Every run of the friction sweep: all methods at every friction, and the
        other SARSA budgets."""
        jobs = friction_jobs(self.frictions, METHODS, self.runs, self.sarsa_episodes)
        for episodes, frictions, runs in self.sarsa_budgets:
            jobs += friction_jobs(frictions, ["sarsa"], runs, episodes)
        return jobs


FULL = Protocol("full", tuple(parse_frictions("0:0.03:0.0025")), runs=20, sarsa_episodes=100,
                oracle_grid=(341, 281), bicycle_runs=20, bicycle_steps=30000,
                fig1_shape=(60, 90), fidelity_seconds=60.0,
                sarsa_budgets=((50, (0.0, 0.01, 0.02), 20), (500, (0.0, 0.01, 0.02), 10)))
# Every table and figure of the full run, on a few runs: a smoke test of the whole chain.
QUICK = Protocol("quick", (0.0, 0.02), runs=1, sarsa_episodes=10, oracle_grid=(61, 51),
                 bicycle_runs=1, bicycle_steps=200, fig1_shape=(12, 18),
                 fidelity_seconds=1.0,
                 sarsa_budgets=((3, (0.0,), 1),))


@dataclasses.dataclass(frozen=True)
class Context:
    """Where an experiment's parts run and write: the protocol, the output folder and
    the store, the backend, and the command the pages name as their maker."""

    protocol: Protocol
    out: Path
    db: Path
    command: str
    backend: str = "local"
    address: str | None = None
    n_jobs: int = -1
    progress: bool = False

    def run(self, jobs: list, sweep: str) -> dict:
        """Runs the `jobs` the store lacks, under `sweep`, on the context's backend
        (`diva.study.runs.sweep.run_sweep`); returns its counts."""
        from diva.study.runs.sweep import run_sweep

        return run_sweep(jobs, self.db, sweep, self.backend, self.address, self.n_jobs,
                         self.progress)

    def rows(self, jobs: list, sweep: str) -> list[dict]:
        """The stored row of every job, in order, read without writing the store."""
        from diva.study.runs.store import ResultStore

        store = ResultStore(self.db, readonly=True)
        try:
            return store.job_rows(jobs, sweep)
        finally:
            store.close()

    def made_by(self, experiment: str) -> str:
        """A page's maker: ``Made by `COMMAND` (experiment `NAME`, P protocol)``."""
        return (f"Made by `{self.command}` (experiment `{experiment}`, {self.protocol.name} "
                "protocol)")

    def write(self, page: str, text: str) -> list[str]:
        """Writes `text` to `page` under the output folder; returns its path."""
        path = self.out / page
        path.write_text(text)
        return [str(path)]


@dataclasses.dataclass(frozen=True)
class Experiment:
    """One experiment of the registry. `parts(context)` returns its named parts in order,
    each a call whose return value `diva reproduce` reports as that part's files (a
    sweep's ``{"ran", "skipped"}`` counts its rows); `jobs(protocol)` lists its stored
    rows (None: a page computed afresh, no rows)."""

    name: str
    chapter: str
    question: str
    pages: tuple[str, ...]  # written, relative to the output folder
    parts: Callable[[Context], list[tuple[str, Callable[[], Any]]]]
    jobs: Callable[[Protocol], list] | None = None  # None: no stored rows
    page_questions: tuple[str, ...] = ()  # each page's own question, where it has several

    def questions(self) -> list[tuple[str, str]]:
        """(page, the question it answers) for each of its pages."""
        return list(zip(self.pages, self.page_questions or (self.question,) * len(self.pages),
                        strict=True))

    def stored_jobs(self, protocol: Protocol) -> list:
        """The experiment's stored rows under `protocol` (none for a page computed
        afresh)."""
        return [] if self.jobs is None else self.jobs(protocol)


def stored_parts(run: str, write: str, sweep: str, jobs: Callable[[Protocol], list],
                 pages: Callable[[Context], dict[str, str]],
                 afresh: tuple[tuple[str, Callable[[Context], list[str]]], ...] = ()
                 ) -> Callable[[Context], list[tuple[str, Callable[[], Any]]]]:
    """The parts of an experiment whose pages are rendered from its stored rows: part
    `run` runs the `jobs` the store lacks under `sweep`, part `write` writes each of the
    `pages` (page: text) rendered from the store; then each (name, `write(context)` ->
    its files) of `afresh`, a page or figure computed anew."""
    def parts(context: Context) -> list[tuple[str, Callable[[], Any]]]:
        return [(run, lambda: context.run(jobs(context.protocol), sweep)),
                (write, lambda: [path for page, text in pages(context).items()
                                 for path in context.write(page, text)]),
                *((name, functools.partial(make, context)) for name, make in afresh)]

    return parts
