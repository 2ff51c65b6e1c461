"""The header and tables of every page a benchmark writes (benchmarks/ is the import path).

A page opens with its title and one line naming the command that made it (the script's own
arguments as given) and the machine it ran on, so that every number below it has its
command beside it.
"""

import os
import platform
import sys
from pathlib import Path

import mujoco


def machine() -> str:
    """This machine and the versions that shape its timings."""
    return (f"{platform.machine()}, {os.cpu_count()} cores, CPython "
            f"{platform.python_version()}, mujoco {mujoco.__version__}")


def header(title: str, page: str | None = None, about: str = "",
           command: str | None = None) -> str:
    """``# title`` and "Made by `python benchmarks/SCRIPT ARGS [> page]` on MACHINE.",
    then `about` (what the page measures, how) as its first paragraph. `command`: the
    command to show instead of the one given (placeholders for its paths)."""
    if command is None:
        command = " ".join(["python", f"benchmarks/{Path(sys.argv[0]).name}", *sys.argv[1:]])
    if page is not None:
        command += f" > {page}"
    return (f"# {title}\n\nMade by `{command}` on {machine()}."
            + (f" {about.strip()}" if about else "") + "\n\n")


def table(columns: list[str], rows: list) -> str:
    """A markdown table of `rows` (each a sequence of cells, already formatted)."""
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    lines += ["| " + " | ".join(str(cell) for cell in row) + " |" for row in rows]
    return "\n".join(lines) + "\n"
