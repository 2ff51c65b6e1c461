"""The `diva` command line. Results go to stdout (one JSON object with --json), progress and
logs to stderr; bad input exits 2 with one line, no traceback.

- `parsers`: every command's options, the study configs' flags derived from their fields;
- `commands`: one run-and-print function per command, on `diva.study`;
- `output`: the JSON object, the human lines, the recording written after the result.
"""

import errno
import os
import signal
import sqlite3
import sys
import threading
from concurrent.futures.process import BrokenProcessPool

from diva import _gl  # noqa: F401  (the command's GL backend, before dm_control loads)
from diva.cli import commands
from diva.cli.parsers import build_parser, values_with_a_dash
from diva.errors import InvalidInputError
from diva.simulator import PhysicsDivergenceError

__all__ = ["build_parser", "main"]

COMMANDS = {"demo": commands.demo, "hill-car": commands.hill_car,
            "bicycle": commands.bicycle, "suite": commands.suite, "sweep": commands.sweep,
            "report": commands.report, "reproduce": commands.reproduce,
            "oracle": commands.oracle}


# A full disk, a quota or a file-size limit (Python ignores SIGXFSZ: the write fails).
_DISK_ERRORS = (errno.ENOSPC, errno.EDQUOT, errno.EFBIG)


class _Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread so that work ends as on Ctrl-C: parallel
    workers are shut down, finished rows stay stored."""


def _on_sigterm(signum, frame):
    raise _Terminated


def main(argv=None) -> int:
    """Entry point of the `diva` console script."""
    argv = sys.argv[1:] if argv is None else list(argv)
    args = build_parser().parse_args(values_with_a_dash(argv))
    in_main_thread = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _on_sigterm) if in_main_thread else None
    try:
        return _dispatch(args)
    finally:
        if in_main_thread:
            signal.signal(signal.SIGTERM, previous)


def _dispatch(args) -> int:
    try:
        return COMMANDS[args.command](args)
    except InvalidInputError as error:  # bad input only; a bug keeps its traceback
        print(f"diva: error: {error}", file=sys.stderr)
        return 2
    except PhysicsDivergenceError as error:  # never recorded as a result
        print(f"diva: error: the simulation diverged, no result recorded: {error}",
              file=sys.stderr)
        return 1
    except BrokenPipeError:  # stdout closed early (`diva ... --json | head`): say nothing
        # more; Python's own recipe, so that the exit flush does not raise again.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except OSError as error:  # a full disk or a file-size limit: the machine, not a bug
        if error.errno not in _DISK_ERRORS:
            raise
        print(f"diva: error: {error.strerror} while writing "
              f"{error.filename or 'a file'}; no result recorded", file=sys.stderr)
        return 1
    except sqlite3.OperationalError as error:  # the store's disk full or over its limit
        if not any(text in str(error) for text in ("full", "too big", "too large")):
            raise
        print(f"diva: error: the database could not be written ({error}); no result "
              "recorded beyond the rows already stored", file=sys.stderr)
        return 1
    except (BrokenProcessPool, MemoryError) as error:  # the machine, not the input
        what = ("a worker process was killed (most often for memory)"
                if isinstance(error, BrokenProcessPool) else "out of memory")
        print(f"diva: error: {what}, no result recorded; fewer --jobs or smaller sizes "
              f"need less", file=sys.stderr)
        return 1
    except _Terminated:
        print("diva: terminated", file=sys.stderr)
        return 143
    except KeyboardInterrupt:
        print("diva: interrupted", file=sys.stderr)
        return 130
