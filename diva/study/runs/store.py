"""The SQLite store of finished runs (`ResultStore`), and the one place a database is checked.

Two tables: ``runs`` (one row per finished run, keyed by configuration hash and seed) and
``oracle`` (the hill-car oracle's optimal episodes, keyed by model hash, friction, grid
and seed, so a report solves value iteration once). Schema version 1, ``runs`` alone, is
read as it is and gains ``oracle`` when a writer opens it.

A database is decided on before anything opens it for writing: `inspect` reads it as it
stands, without changing a byte of it or leaving a file beside it (read-only and
``immutable`` where no journal or ``-wal`` file exists, else a private copy of the file and
its journal, so that a stray ``-wal`` is replayed into the copy and never into the store),
runs SQLite's ``quick_check`` and compares the whole schema (tables, indexes, views,
triggers, column types) with ours. Only a database that passes is opened for writing; a
refusal is one `InvalidInputError` line. Every row read back is checked too (types, ranges,
JSON objects), and a bad row is refused by its rowid.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import sqlite3
import stat
import tempfile
import urllib.parse
from pathlib import Path

from diva.checks import check_output_file
from diva.errors import InvalidInputError
from diva.tasks.hill_car import EPISODE_STEPS  # the oracle table holds hill-car episodes

DEFAULT_DB = "diva-sweeps.sqlite"
APPLICATION_ID = 0x44495641  # "DIVA": PRAGMA application_id of our databases
SCHEMA_VERSION = 2  # PRAGMA user_version: the `runs` and `oracle` tables below
_RUNS = """
CREATE TABLE IF NOT EXISTS runs (
    config_hash TEXT NOT NULL,
    seed INTEGER NOT NULL,
    sweep TEXT NOT NULL,
    method TEXT NOT NULL,
    friction REAL NOT NULL,
    config TEXT NOT NULL,
    metrics TEXT NOT NULL,
    steps INTEGER NOT NULL,
    success INTEGER NOT NULL,
    wall_s REAL NOT NULL,
    versions TEXT NOT NULL,
    finished_at TEXT NOT NULL,
    PRIMARY KEY (config_hash, seed)
)
"""
# The hill-car oracle's optimal episodes, solved once per model, friction and grid (a
# rerun's report reads them instead of solving value iteration again).
_ORACLE = """
CREATE TABLE IF NOT EXISTS oracle (
    model_hash TEXT NOT NULL,
    friction REAL NOT NULL,
    grid TEXT NOT NULL,
    seed INTEGER NOT NULL,
    steps INTEGER NOT NULL,
    success INTEGER NOT NULL,
    PRIMARY KEY (model_hash, friction, grid, seed)
)
"""
# Schema version 1 (runs only) is read as it is and upgraded by the first writer.
_SCHEMAS = {1: (_RUNS,), 2: (_RUNS, _ORACLE)}
_SQLITE_MAGIC = b"SQLite format 3\x00"
_JOURNALS = ("-wal", "-journal")  # files SQLite would replay or roll back on opening
MAX_SEED = 2**31 - 1


def _schema_of(connection: sqlite3.Connection) -> tuple:
    """Every object of the schema (type, name, table) and the columns of `runs` and
    `oracle` (name, declared type, not-null, primary-key position)."""
    objects = tuple(sorted(connection.execute(
        "SELECT type, name, tbl_name FROM sqlite_master")))
    columns = tuple(tuple((*row[1:4], row[5])
                          for row in connection.execute(f"PRAGMA table_info({table})"))
                    for table in ("runs", "oracle"))
    return objects, columns


def _our_schema(version: int) -> tuple:
    connection = sqlite3.connect(":memory:")
    for table in _SCHEMAS[version]:
        connection.execute(table)
    schema = _schema_of(connection)
    connection.close()
    return schema


OUR_SCHEMAS = {version: _our_schema(version) for version in _SCHEMAS}
OUR_SCHEMA = OUR_SCHEMAS[SCHEMA_VERSION]


def _regular_file(where: str, path: Path) -> None:
    mode = path.stat().st_mode
    if not stat.S_ISREG(mode):
        raise InvalidInputError(f"{where} is not a regular file (a FIFO, device or socket "
                                "cannot hold a database)")


def check_database_path(path, readonly: bool) -> Path:
    """The database path, checked before any work: a regular file (not in memory, not a
    folder, not a FIFO), writable where results will be written, an SQLite file if it
    exists, not truncated, with regular journal files if any."""
    text = os.fspath(path) if isinstance(path, (str, os.PathLike)) else None
    if not text:
        raise InvalidInputError(f"--db must be a file path, got {path!r}")
    if text == ":memory:" or text.startswith("file:"):
        raise InvalidInputError(f"--db must be a file on disk, got {text!r} (an in-memory or "
                                "URI database would lose the results)")
    where = f"--db {text!r}"
    target = Path(text)
    if readonly:
        if not target.exists():
            raise InvalidInputError(f"no results database at {text!r}; run `diva sweep` first")
        if target.is_dir():
            raise InvalidInputError(f"{where} is a folder, not a file")
    else:
        check_output_file("--db", text)
    if not target.exists():
        return target
    _regular_file(where, target)
    for suffix in _JOURNALS:
        journal = Path(f"{target}{suffix}")
        if journal.exists() or journal.is_symlink():
            _regular_file(f"{where}: its {suffix} file", journal)
    size = target.stat().st_size
    if size == 0:
        if readonly:
            raise InvalidInputError(f"{where} is an empty file, not a results database")
        return target
    try:
        with open(target, "rb") as file:
            head = file.read(100)
    except OSError as error:
        raise InvalidInputError(f"{where} cannot be read ({error.strerror})") from None
    if not head.startswith(_SQLITE_MAGIC):
        raise InvalidInputError(f"{where} is not an SQLite database")
    page_size = int.from_bytes(head[16:18], "big")
    page_size = 65536 if page_size == 1 else page_size
    pages = int.from_bytes(head[28:32], "big")
    if len(head) < 100 or size < pages * page_size:
        raise InvalidInputError(f"{where} is a truncated SQLite file ({size} bytes, its "
                                f"header says {pages * page_size})")
    return target


class _Snapshot:
    """A read-only view of the database as SQLite would see it on opening (journals
    applied), that changes nothing: the file itself, read-only and immutable, where no
    journal or ``-wal`` file is beside it; read-only through SQLite's own locks where a
    ``-wal`` and its ``-shm`` index are (a writer may be live: a concurrent sweep, whose
    files these are); else (a ``-wal`` that no live connection holds, or a rollback
    journal) a private copy of the file and its journals, opened (and so recovered) in a
    temporary folder, so that whatever the journal holds reaches the copy only."""

    def __init__(self, path: Path):
        self.folder = None
        journals = [suffix for suffix in _JOURNALS if Path(f"{path}{suffix}").exists()]
        uri = "file:" + urllib.parse.quote(str(path.absolute())) + "?mode=ro"
        if not journals:
            self.connection = sqlite3.connect(uri + "&immutable=1", uri=True)
            return
        if journals == ["-wal"] and Path(f"{path}-shm").exists():
            self.connection = sqlite3.connect(uri, uri=True, timeout=60.0)
            return
        self.folder = tempfile.mkdtemp(prefix="diva-db-")
        copy = Path(self.folder) / "runs.sqlite"
        try:
            shutil.copyfile(path, copy)
            for suffix in journals:
                shutil.copyfile(f"{path}{suffix}", f"{copy}{suffix}")
        except OSError as error:
            self.close()
            raise InvalidInputError(f"--db {str(path)!r} cannot be read ({error.strerror})") \
                from None
        self.connection = sqlite3.connect(copy)

    def close(self) -> None:
        if hasattr(self, "connection"):
            self.connection.close()
        if self.folder is not None:
            shutil.rmtree(self.folder, ignore_errors=True)


def inspect(path: Path, readonly: bool) -> _Snapshot | None:
    """Checks the database at `path` (already `check_database_path`-ed) without changing
    it: SQLite's ``quick_check``, then the mark and the whole schema. Returns the open
    snapshot (the caller closes it), or None for a file that does not exist yet or is
    empty (a new store). Raises `InvalidInputError` with one line."""
    if not path.exists() or path.stat().st_size == 0:
        return None
    where = f"--db {str(path)!r}"
    try:
        snapshot = _Snapshot(path)
    except sqlite3.DatabaseError as error:
        raise InvalidInputError(f"{where} cannot be opened ({error})") from None
    try:
        connection = snapshot.connection
        try:
            check = [row[0] for row in connection.execute("PRAGMA quick_check(5)")]
        except sqlite3.DatabaseError as error:
            check = [str(error)]
        if check != ["ok"]:
            raise InvalidInputError(f"{where} fails SQLite's integrity check ({check[0]})")
        app_id = connection.execute("PRAGMA application_id").fetchone()[0]
        version = connection.execute("PRAGMA user_version").fetchone()[0]
        objects, columns = _schema_of(connection)
    except sqlite3.DatabaseError as error:
        snapshot.close()
        raise InvalidInputError(f"{where} is not a usable SQLite database ({error})") from None
    except InvalidInputError:
        snapshot.close()
        raise
    names = [f"{kind} {name}" for kind, name, _ in objects]
    ours = (objects, columns) in OUR_SCHEMAS.values()
    if app_id == APPLICATION_ID and version not in OUR_SCHEMAS:
        problem = (f"is a diva-rl database of schema version {version}; this diva-rl reads "
                   f"versions {', '.join(map(str, OUR_SCHEMAS))}")
    elif app_id == APPLICATION_ID and (objects, columns) != OUR_SCHEMAS[version]:
        problem = (f"is marked as a diva-rl database but its schema differs from ours "
                   f"({', '.join(names) or 'empty'})")
    elif app_id not in (0, APPLICATION_ID) or (objects and not ours):
        problem = (f"is not a diva-rl results database (application_id {app_id}, "
                   f"{', '.join(names)}); refusing to use it")
    elif readonly and not objects:
        problem = "is an empty SQLite database, not a results database"
    else:
        return snapshot
    snapshot.close()
    raise InvalidInputError(f"{where} {problem}")


def _is_seed(value) -> bool:
    return not isinstance(value, bool) and isinstance(value, int) and 0 <= value <= MAX_SEED


def _is_steps(value) -> bool:
    return isinstance(value, int) and value >= 0


def _is_flag(value) -> bool:  # a stored bool: the integer 0 or 1 (not 1.0)
    return value in (0, 1) and not isinstance(value, float)


def _grid_key(grid: tuple[int, int]) -> str:
    return f"{int(grid[0])}x{int(grid[1])}"


def _parsed_row(row: tuple) -> tuple[dict | None, str | None]:
    """One stored row (rowid first, then the columns read) as its entry, or None and what
    is wrong with it."""
    _, method, friction, seed, steps, success, metrics, config, key, sweep = row
    if not all(isinstance(v, str) for v in (method, metrics, config, key, sweep)):
        return None, "holds a text column of another type"
    if not _is_seed(seed):
        return None, f"has seed {seed!r} (expected an integer in [0, {MAX_SEED}])"
    if not _is_steps(steps):
        return None, f"has steps {steps!r} (expected an integer >= 0)"
    if not _is_flag(success):
        return None, f"has success {success!r} (expected 0 or 1)"
    if not isinstance(friction, (int, float)) or not math.isfinite(friction) or friction < 0:
        return None, f"has friction {friction!r} (expected a finite number >= 0)"
    parsed = {}
    for name, text in (("metrics", metrics), ("config", config)):
        try:
            parsed[name] = json.loads(text)
        except (ValueError, RecursionError):
            return None, f"has {name} that are not JSON"
        if not isinstance(parsed[name], dict):
            return None, f"has {name} that are not a JSON object ({text[:40]!r})"
    if (parsed["metrics"].get("steps") != steps
            or parsed["metrics"].get("success") is not bool(success)):
        return None, "has metrics that disagree with its steps and success columns"
    return {"method": method, "friction": float(friction), "seed": seed, "steps": steps,
            "success": bool(success), **parsed, "config_hash": key}, None


class ResultStore:
    """The SQLite file of finished runs, marked as ours (``PRAGMA application_id`` and
    ``user_version``); a database of anything else is refused, never written to.

    Args:
      path: the database file (created if missing, unless `readonly`).
      readonly: open for reading only (`report`): nothing is written and no file is left
        beside the database.
    """

    def __init__(self, path: str | Path = DEFAULT_DB, readonly: bool = False):
        self.path = check_database_path(path, readonly)
        self.readonly = readonly
        self._snapshot = inspect(self.path, readonly)  # before anything may write it
        if readonly:
            self.connection = self._snapshot.connection
            return
        if self._snapshot is not None:
            self._snapshot.close()
            self._snapshot = None
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self.connection = sqlite3.connect(self.path, timeout=60.0)
            self.connection.execute("PRAGMA busy_timeout=60000")
            # Ours, new, or written before databases were marked: mark it, and prove it
            # can be written before any run starts.
            self.connection.execute("PRAGMA journal_mode=WAL")
            with self.connection:
                for table in _SCHEMAS[SCHEMA_VERSION]:  # a version-1 store gains `oracle`
                    self.connection.execute(table)
                self.connection.execute(f"PRAGMA application_id={APPLICATION_ID}")
                self.connection.execute(f"PRAGMA user_version={SCHEMA_VERSION}")
        except sqlite3.OperationalError as error:
            raise InvalidInputError(f"--db {str(self.path)!r} cannot be written ({error})") \
                from None
        except sqlite3.DatabaseError as error:
            raise InvalidInputError(f"--db {str(self.path)!r} is not a usable SQLite "
                                    f"database ({error})") from None

    def close(self) -> None:
        """Closes the connection."""
        if self._snapshot is not None:
            self._snapshot.close()
        else:
            self.connection.close()

    def finished(self) -> set[tuple[str, int]]:
        """The (configuration hash, seed) keys of the stored runs."""
        rows = self.connection.execute("SELECT config_hash, seed FROM runs")
        return {(h, s) for h, s in rows}

    def add(self, sweep: str, job, metrics: dict, versions: dict) -> None:
        """Writes one finished run atomically (ignored if that run is already stored)."""
        with self.connection:  # one transaction: the row is there whole or not at all
            self.connection.execute(
                "INSERT OR IGNORE INTO runs VALUES (?,?,?,?,?,?,?,?,?,?,?,datetime('now'))",
                (job.config_hash(), job.seed, sweep, job.method, job.friction,
                 json.dumps(job.config(), sort_keys=True), json.dumps(metrics),
                 int(metrics["steps"]), int(bool(metrics["success"])),
                 float(metrics["wall_s"]), json.dumps(versions)))

    def rows(self, sweep: str | None = None, keys: bool = False) -> list[dict]:
        """The stored runs (of one sweep, if given), with their metrics and configurations
        (and with `keys`, their ``config_hash``); raises `InvalidInputError` naming the
        first malformed row."""
        query = ("SELECT rowid, method, friction, seed, steps, success, metrics, config, "
                 "config_hash, sweep FROM runs")
        args: tuple = ()
        if sweep is not None:
            query += " WHERE sweep = ?"
            args = (sweep,)
        rows = []
        try:
            stored = self.connection.execute(query, args).fetchall()
        except sqlite3.DatabaseError as error:
            raise InvalidInputError(f"--db {str(self.path)!r} cannot be read ({error})") \
                from None
        for row in stored:
            entry, problem = _parsed_row(row)
            if problem:
                raise InvalidInputError(f"--db {str(self.path)!r}: run row {row[0]} {problem}")
            if not keys:
                del entry["config_hash"]
            rows.append(entry)
        return rows

    def oracle_episodes(self, model_hash: str, friction: float,
                        grid: tuple[int, int]) -> dict[int, dict]:
        """The stored optimal episodes of the oracle on `grid`, ``{seed: {"seed", "steps",
        "success"}}`` (empty where none are, or the store predates the table); raises
        `InvalidInputError` naming the first malformed row."""
        return self._oracle_rows(" WHERE model_hash = ? AND friction = ? AND grid = ?",
                                 (model_hash, float(friction), _grid_key(grid)))

    def check(self) -> None:
        """Checks every stored run and oracle row (`InvalidInputError` naming the first bad
        one): what a writer runs before it writes anything."""
        self.rows()
        self.check_oracle()

    def check_oracle(self) -> None:
        """Checks every stored oracle row (`InvalidInputError` naming the first bad one)."""
        self._oracle_rows("", ())

    def _oracle_rows(self, where: str, args: tuple) -> dict[int, dict]:
        try:
            if not self.connection.execute("SELECT 1 FROM sqlite_master WHERE type = 'table' "
                                           "AND name = 'oracle'").fetchone():
                return {}
            stored = self.connection.execute(
                "SELECT rowid, seed, steps, success FROM oracle" + where, args).fetchall()
        except sqlite3.DatabaseError as error:
            raise InvalidInputError(f"--db {str(self.path)!r} cannot be read ({error})") \
                from None
        found = {}
        for rowid, seed, steps, success in stored:
            if not (_is_seed(seed) and _is_steps(steps) and _is_flag(success)) \
                    or (success and steps < 1) or steps > EPISODE_STEPS:
                # a reached goal takes a step at least, and at most an episode's steps
                raise InvalidInputError(f"--db {str(self.path)!r}: oracle row {rowid} has seed "
                                        f"{seed!r}, steps {steps!r}, success {success!r}")
            found[seed] = {"seed": seed, "steps": steps, "success": bool(success)}
        return found

    def add_oracle(self, model_hash: str, friction: float, grid: tuple[int, int],
                   episodes) -> None:
        """Stores the oracle's optimal episodes (dicts with ``seed``, ``steps``,
        ``success``) in one transaction."""
        with self.connection:
            self.connection.executemany(
                "INSERT OR REPLACE INTO oracle VALUES (?,?,?,?,?,?)",
                [(model_hash, float(friction), _grid_key(grid), int(e["seed"]),
                  int(e["steps"]), int(bool(e["success"]))) for e in episodes])

    def job_rows(self, jobs, sweep: str) -> list[dict]:
        """The stored row of each job, in the jobs' order (without its key), whichever
        sweep stored it (a key is one run: a page may ask for another page's rows);
        raises `InvalidInputError`, naming `sweep`, if any is missing."""
        stored = {(row.pop("config_hash"), row["seed"]): row
                  for row in self.rows(keys=True)}
        found = [stored.get((job.config_hash(), job.seed)) for job in jobs]
        missing = sum(row is None for row in found)
        if missing:
            raise InvalidInputError(f"the database {str(self.path)!r} lacks {missing} of the "
                                    f"{len(found)} runs of sweep {sweep!r}")
        return found


def check_existing_store(path: str | Path) -> None:
    """If a store exists at `path`, checks it read-only, every row (`ResultStore.check`),
    before a command writes to it or runs anything: a malformed store is refused before a
    row is added to it."""
    if Path(path).exists():
        store = ResultStore(path, readonly=True)
        try:
            store.check()
        finally:
            store.close()
