"""What the `diva` commands print: one JSON object on stdout with ``--json`` (`print_json`,
the one place that writes it), else human lines; progress lines and the recording's
outcome on stderr."""

import json
import sys
import time
from pathlib import Path


def print_json(result: dict) -> None:
    """Writes `result` as exactly one JSON object (one line) on stdout."""
    json.dump(result, sys.stdout)
    sys.stdout.write("\n")
    sys.stdout.flush()


def echo(line: str) -> None:
    """A progress line on stderr."""
    print(f"diva: {line}", file=sys.stderr)


def emit(result: dict, args, print_human) -> None:
    """Prints the result: one JSON object with --json, else `print_human(result)`. With
    --rrd, ``result["recording"]`` names the file that `record` writes after this."""
    if args.rrd is not None:
        result["recording"] = str(Path(args.rrd).resolve())
    if args.json:
        print_json(result)
    else:
        print_human(result)
        sys.stdout.flush()


def record(args, write) -> int:
    """Writes the recording (`write()`) after the result was printed: a recording that
    fails is one line on stderr and exit 1, with the result already out and no
    half-written file at the path (the writers rename a finished temporary file)."""
    if args.rrd is None:
        return 0
    print(f"diva: writing the rerun recording {args.rrd} ...", file=sys.stderr)
    start = time.perf_counter()
    try:
        write()
    except Exception as error:  # a side output: any failure of it is reported, not raised
        print(f"diva: recording failed: {type(error).__name__}: {error}".splitlines()[0],
              file=sys.stderr)
        return 1
    path = Path(args.rrd).resolve()
    message = (f"rerun recording: {path} (open with `rerun {path}`; recording took "
               f"{time.perf_counter() - start:.1f} s)")
    print(message, file=sys.stderr if args.json else sys.stdout)
    return 0


def print_iterations(result: dict, what: str) -> None:
    """One line per rank-iteration iterate (``--iterations``), the selected one marked."""
    for it in result.get("iterations", ()):
        print(f"  iteration {it['iteration']}: {what} {abs(it['holdout_score']):g}, "
              f"{it['transitions']:,} transitions so far"
              + (" (selected)" if it["iteration"] == result["selected_iteration"] else ""))

