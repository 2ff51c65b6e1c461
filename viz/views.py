"""Recordings cut at their first, middle and last step, to look at in rerun's viewer.

    python -m diva.viz.views FOLDER

Writes ``FOLDER/<name>_<first|middle|last>.rrd`` for the demo (`diva demo`), the rank
iterates (`diva hill-car --iterations 2`; and ``iterates_tab.rrd``, opening on the tab of
every iterate), the pendulum (`diva suite pendulum swingup`) and
the MuJoCo bicycle (`diva bicycle`, 2,000 steps). Each cut is the same run, its layout,
utility and fields unchanged, with the episodes' per-step data kept up to that step (the
recorders' `upto`): the viewer opens on a recording's last step, so a cut shows what its
time cursor shows at that step.
`docs/recording.md` describes screenshots of these files in the web viewer
(``rerun --serve-web FILE``, headless Chromium).

    python -m diva.viz.views --suite-default FOLDER

writes ``FOLDER/cartpole_swingup.rrd`` and ``FOLDER/walker_stand.rrd``: one episode each
under the suite default, whole.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from diva.study.bicycle import bicycle_run, default_variant
from diva.study.hill_car import HillCarConfig, hill_car_run
from diva.study.suite import paper_config, recipe_config, suite_run
from diva.viz.recording import record


def _steps(length: int) -> dict[str, int]:
    # The step each cut ends at; the first is step 1, the first action's outcome (with
    # step 0 alone the viewer finds no `step` timeline).
    return {"first": 1, "middle": (length - 1) // 2, "last": length - 1}


def _episodic(folder: Path, name: str, result, artifacts) -> list[Path]:
    longest = max(len(e["states"]) for e in artifacts.episodes[:5])
    paths = []
    for cut, step in _steps(longest).items():
        paths.append(record(folder / f"{name}_{cut}.rrd", result, artifacts, upto=step))
        print(f"{paths[-1]}: step {step} of {longest - 1}", file=sys.stderr)
    return paths


def main(folder: Path) -> None:
    """The first, middle and last cuts of the demo, the rank iterates, the pendulum and
    the MuJoCo bicycle under `folder` (the module docstring)."""
    folder.mkdir(parents=True, exist_ok=True)
    result, artifacts = hill_car_run(HillCarConfig(friction=0.01), record=True)
    _episodic(folder, "demo", result, artifacts)
    result, artifacts = hill_car_run(HillCarConfig(friction=0.01, iterations=2), record=True)
    _episodic(folder, "iterates", result, artifacts)
    # The same run opening on its second tab, every iterate's U and decisions.
    print(record(folder / "iterates_tab.rrd", result, artifacts, tab="iterates"),
          file=sys.stderr)
    result, artifacts = suite_run(paper_config(domain="pendulum", task="swingup", episodes=3),
                                  record=True)
    _episodic(folder, "pendulum", result, artifacts)

    result, artifacts = bicycle_run(default_variant("mujoco", steps=2000), seed=0, record=True)
    _episodic(folder, "bicycle", result, artifacts)


def suite_default(folder: Path) -> None:
    """One episode each of cartpole swingup and walker stand under the suite default
    (`diva suite DOMAIN TASK --episodes 1 --rrd ...`), whole: looked at by moving the
    viewer's time cursor to steps 1 and 500 (and the last, where it opens)."""
    folder.mkdir(parents=True, exist_ok=True)
    for domain, task in (("cartpole", "swingup"), ("walker", "stand")):
        result, artifacts = suite_run(recipe_config(domain=domain, task=task, episodes=1),
                                      record=True)
        print(record(folder / f"{domain}_{task}.rrd", result, artifacts),
              file=sys.stderr)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", type=Path, help="where the .rrd files are written")
    parser.add_argument("--suite-default", action="store_true",
                        help="one whole episode each of cartpole swingup and walker stand "
                             "under the suite default, instead of the cuts")
    args = parser.parse_args()
    if args.folder.exists() and not args.folder.is_dir():
        parser.error(f"{args.folder} is not a folder")
    (suite_default if args.suite_default else main)(args.folder)
