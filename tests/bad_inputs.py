"""Bad inputs to the `diva` command and the loaders, and what each one gets.

    python tests/bad_inputs.py > docs/reliability.md

runs every case below on the command line (a fresh process each, as a user would) and
writes the table: the input, the exit code, the first line on stderr, whether a Python
traceback appeared, and the wall time (a refusal comes before any work, so within the
import time). `tests/test_reliability.py` runs the same cases in-process and asserts
them.
"""

import contextlib
import dataclasses
import hashlib
import http.server
import json
import os
import sqlite3
import subprocess
import sys
import tempfile
import threading
import time
import zipfile
from collections.abc import Callable
from pathlib import Path

import numpy as np

LONG_NAME = "x" * 300
LONG_PATH = "a/" * 2100  # 4,200 bytes of folders: over Linux's 4,096-byte paths


@dataclasses.dataclass(frozen=True)
class Case:
    """One bad input: a class, the `diva` arguments (``{tmp}`` is a scratch folder
    prepared by `prepare`), the text its one error line must hold, and whether it must
    be refused (exit 2) or accepted (exit 0, for inputs that are normalised)."""

    kind: str
    args: tuple[str, ...]
    message: str
    refused: bool = True
    in_tmp: bool = False  # run from the scratch folder (where `prepare` wrote user modules)


def prepare(tmp: Path) -> None:
    """The files the cases point at."""
    (tmp / "file.txt").write_text("not a folder\n")
    (tmp / "diva_case_factories.py").write_text(USER_FACTORIES)
    (tmp / "diva_case_syntax.py").write_text("def make_env(random=None:\n    pass\n")
    (tmp / "diva_case_raiser.py").write_text("raise ValueError('at import')\n")
    (tmp / "colorsys.py").write_text("raise RuntimeError('the working folder shadowed the "
                                     "standard library')\n")
    os.mkfifo(tmp / "fifo")  # what `--rrd /dev/null` would be: no regular file to replace
    (tmp / "read-only.rrd").write_bytes(b"an earlier recording")
    (tmp / "read-only.rrd").chmod(0o444)
    (tmp / "random.sqlite").write_bytes(np.random.default_rng(0).bytes(4096))
    good = tmp / "good.sqlite"
    connection = sqlite3.connect(good)
    connection.execute("CREATE TABLE t (x)")
    connection.executemany("INSERT INTO t VALUES (?)", [(i,) for i in range(5000)])
    connection.commit()
    connection.close()
    data = good.read_bytes()
    (tmp / "truncated.sqlite").write_bytes(data[: len(data) // 2])
    for name, schema in (("foreign_runs.sqlite", "CREATE TABLE runs (id INTEGER, name TEXT)"),
                         ("foreign_other.sqlite", "CREATE TABLE invoices (id INTEGER)")):
        connection = sqlite3.connect(tmp / name)
        connection.execute(schema)
        connection.commit()
        connection.close()
    prepare_stores(tmp)


# User code given to `diva suite --env` (written into the scratch folder by `prepare`).
USER_FACTORIES = """
from dm_control import mujoco
from dm_control.rl import control
from dm_control.suite import base

XML = ('<mujoco><worldbody><body><joint name="j" type="hinge"/>'
       '<geom type="capsule" fromto="0 0 0 0 0 0.5" size="0.03"/></body></worldbody>'
       '<actuator><motor joint="j" ctrlrange="-1 1"/></actuator></mujoco>')


class Task(base.Task):
    def get_observation(self, physics):
        return {"q": physics.position()}

    def get_reward(self, physics):
        return 0.0


class NotCallable(Task):
    success = 3


class Raising(Task):
    def success(self, physics):
        raise KeyError("nope")


def _env(task, random):
    return control.Environment(mujoco.Physics.from_xml_string(XML), task(random=random),
                               time_limit=1.0)


def raises(random=None):
    raise RuntimeError("boom")


def no_random():
    return None


def exits(random=None):
    raise SystemExit(0)


def prints(random=None):
    print("a factory's own line")
    return 3


def not_callable(random=None):
    return _env(NotCallable, random)


def raising(random=None):
    return _env(Raising, random)


def no_actuators(random=None):
    xml = XML.replace('<actuator><motor joint="j" ctrlrange="-1 1"/></actuator>', '')
    return control.Environment(mujoco.Physics.from_xml_string(xml), Task(random=random),
                               time_limit=1.0)
"""

_ROW = {"config_hash": "0123456789abcdef", "seed": 0, "sweep": "friction", "method": "diva",
        "friction": 0.01, "config": "{}", "metrics": '{"steps": 120, "success": true}',
        "steps": 120, "success": 1, "wall_s": 1.0, "versions": "{}",
        "finished_at": "2026-01-01 00:00:00"}


def our_store(path: Path, rows: int = 1, sql: str = "", **change) -> Path:
    """A store of ours (made by `ResultStore`) holding `rows` runs, each `_ROW` with
    `change` applied, then `sql` run on it."""
    from diva.study.runs.store import ResultStore

    ResultStore(path).close()
    connection = sqlite3.connect(path)
    with connection:
        for i in range(rows):
            row = {**_ROW, "config_hash": f"{i:016x}", **change}
            connection.execute(f"INSERT INTO runs VALUES ({','.join('?' * len(row))})",
                               tuple(row.values()))
        if sql:
            connection.executescript(sql)
    connection.execute("PRAGMA wal_checkpoint(TRUNCATE)")
    connection.close()
    return path


def stray_wal(folder: Path) -> Path:
    """A good store with another database's ``-wal`` file beside it."""
    folder.mkdir()
    other = sqlite3.connect(folder / "other.sqlite")
    other.execute("PRAGMA journal_mode=WAL")
    other.execute("PRAGMA wal_autocheckpoint=0")
    with other:
        other.execute("CREATE TABLE z (x)")
    with other:
        other.execute("INSERT INTO z VALUES (1)")
    wal = (folder / "other.sqlite-wal").read_bytes()
    other.close()
    store = our_store(folder / "good.sqlite")
    Path(f"{store}-wal").write_bytes(wal)
    return store


def prepare_stores(tmp: Path) -> None:
    """Stores of ours malformed in one way each, and other files where a store goes."""
    stray_wal(tmp / "stray")
    (tmp / "empty.sqlite").write_bytes(b"")
    connection = sqlite3.connect(tmp / "view.sqlite")
    connection.execute("CREATE VIEW v AS SELECT 1 AS x")
    connection.close()
    our_store(tmp / "text_metrics.sqlite", metrics="not json")
    our_store(tmp / "text_config.sqlite", config="{config")
    our_store(tmp / "text_steps.sqlite", steps="many")
    our_store(tmp / "null_metrics.sqlite", metrics="null")
    our_store(tmp / "empty_metrics.sqlite", metrics="{}")
    our_store(tmp / "trigger.sqlite", sql="CREATE TRIGGER t AFTER INSERT ON runs BEGIN "
                                          "DELETE FROM runs; END;")
    from diva.study.oracle import model_hash

    our_store(tmp / "bad_oracle.sqlite", sql="INSERT INTO oracle VALUES "
              f"('{model_hash()}', 0.01, '341x281', 0, -1, 1);")
    our_store(tmp / "zero_oracle.sqlite", sql="INSERT INTO oracle VALUES "
              f"('{model_hash()}', 0.01, '341x281', 0, 0, 1);")
    our_store(tmp / "friction_05.sqlite", friction=0.5)
    our_store(tmp / "friction_1e300.sqlite", friction=1e300)
    our_store(tmp / "steps_5000.sqlite", steps=5000,
              metrics='{"steps": 5000, "success": true}')
    our_store(tmp / "huge_oracle.sqlite", sql="INSERT INTO oracle VALUES "
              f"('{model_hash()}', 0.01, '341x281', 0, {2**62}, 1);")
    our_store(tmp / "huge_seed.sqlite", seed=2_000_000_000)
    our_store(tmp / "future.sqlite", sql="PRAGMA user_version=3;")
    corrupted = our_store(tmp / "corrupted.sqlite", rows=400)
    data = bytearray(corrupted.read_bytes())
    page = int.from_bytes(data[16:18], "big")
    data[3 * page: 4 * page] = np.random.default_rng(1).bytes(page)  # header intact
    corrupted.write_bytes(bytes(data))
    os.mkfifo(tmp / "fifo.sqlite")


_SWEEP = ("sweep", "friction", "--runs", "1", "--frictions", "0.01", "--methods", "diva")
_HILL = ("hill-car", "--episodes", "1", "--mss-length", "200")

CASES = (
    # Output paths, checked before the run.
    Case("output path", (*_HILL, "--rrd", "{tmp}"), "is a folder"),
    Case("output path", (*_HILL, "--rrd", "{tmp}/file.txt/run.rrd"), "is a file, not a folder"),
    Case("output path", (*_HILL, "--rrd", f"{{tmp}}/{LONG_NAME}.rrd"), "longer than 255"),
    Case("output path", (*_HILL, "--rrd", ""), "must be a file path"),
    Case("output path", (*_HILL, "--rrd", "{tmp}/fifo"), "not a regular file"),
    Case("output path", (*_HILL, "--rrd", "{tmp}/read-only.rrd"), "not writable"),
    Case("output path", (*_HILL, "--rrd", "{tmp}/" + LONG_PATH + "run.rrd"),
         "more than the 4,095 allowed"),
    Case("output path", ("report", "--no-sweep", "--out", "{tmp}/" + LONG_PATH),
         "more than the 4,095 allowed"),
    Case("output path", ("demo", "--rrd", ""), "must be a file path"),
    Case("output path", ("bicycle", "--steps", "10", "--rrd", "{tmp}"), "is a folder"),
    Case("output path", ("suite", "pendulum", "swingup", "--episodes", "1", "--rrd",
                         "{tmp}/file.txt/x.rrd"), "is a file, not a folder"),
    Case("output path", ("report", "--no-sweep", "--out", "{tmp}/file.txt"),
         "is a file, not a folder"),
    Case("output path", ("report", "--no-sweep", "--out", "{tmp}/file.txt/sub"),
         "is a file, not a folder"),
    Case("output path", ("reproduce", "--quick", "--out", "{tmp}/file.txt"),
         "is a file, not a folder"),
    # Databases.
    Case("database", (*_SWEEP, "--db", "{tmp}/random.sqlite"), "not an SQLite database"),
    Case("database", (*_SWEEP, "--db", "{tmp}/truncated.sqlite"), "truncated"),
    Case("database", (*_SWEEP, "--db", "{tmp}"), "is a folder"),
    Case("database", (*_SWEEP, "--db", ""), "must be a file path"),
    Case("database", (*_SWEEP, "--db", "{tmp}/file.txt/runs.sqlite"), "is a file, not a folder"),
    Case("database", (*_SWEEP, "--db", "{tmp}/foreign_runs.sqlite"),
         "not a diva-rl results database"),
    Case("database", (*_SWEEP, "--db", "{tmp}/foreign_other.sqlite"),
         "not a diva-rl results database"),
    Case("database", ("report", "--db", "{tmp}/foreign_other.sqlite", "--out", "{tmp}/r"),
         "not a diva-rl results database"),
    Case("database", ("report", "--db", "{tmp}/random.sqlite", "--out", "{tmp}/r"),
         "not an SQLite database"),
    Case("database", ("reproduce", "--quick", "--out", "{tmp}/o", "--db",
                      "{tmp}/random.sqlite"), "not an SQLite database"),
    Case("database", (*_SWEEP, "--db", ":memory:"), "in-memory"),
    Case("database", ("report", "--db", "{tmp}/missing.sqlite", "--out", "{tmp}/r"),
         "no results database"),
    Case("database", (*_SWEEP, "--db", "{tmp}/stray/good.sqlite"),
         "not a diva-rl results database"),
    Case("database", ("report", "--db", "{tmp}/stray/good.sqlite", "--out", "{tmp}/r"),
         "not a diva-rl results database"),
    Case("database", ("report", "--db", "{tmp}/empty.sqlite", "--out", "{tmp}/r"),
         "empty file"),
    Case("database", ("report", "--db", "{tmp}/view.sqlite", "--out", "{tmp}/r"),
         "not a diva-rl results database"),
    Case("database", (*_SWEEP, "--db", "{tmp}/view.sqlite"), "not a diva-rl results database"),
    Case("database", ("report", "--db", "{tmp}/text_metrics.sqlite", "--out", "{tmp}/r"),
         "run row 1 has metrics that are not JSON"),
    Case("database", ("report", "--db", "{tmp}/text_config.sqlite", "--out", "{tmp}/r"),
         "run row 1 has config that are not JSON"),
    Case("database", ("report", "--db", "{tmp}/text_steps.sqlite", "--out", "{tmp}/r"),
         "run row 1 has steps 'many'"),
    Case("database", ("report", "--db", "{tmp}/null_metrics.sqlite", "--out", "{tmp}/r"),
         "not a JSON object"),
    Case("database", ("report", "--db", "{tmp}/empty_metrics.sqlite", "--out", "{tmp}/r"),
         "disagree"),
    Case("database", (*_SWEEP, "--db", "{tmp}/trigger.sqlite"), "schema differs from ours"),
    Case("database", (*_SWEEP, "--db", "{tmp}/text_metrics.sqlite"),
         "run row 1 has metrics that are not JSON"),
    Case("database", (*_SWEEP, "--db", "{tmp}/bad_oracle.sqlite"), "oracle row 1"),
    Case("database", ("reproduce", "--quick", "--out", "{tmp}/o", "--db",
                      "{tmp}/text_steps.sqlite"), "run row 1 has steps 'many'"),
    Case("database", ("report", "--oracle", "--db", "{tmp}/bad_oracle.sqlite", "--out",
                      "{tmp}/r"), "oracle row 1 has seed 0, steps -1"),
    Case("database", ("report", "--oracle", "--db", "{tmp}/zero_oracle.sqlite", "--out",
                      "{tmp}/r"), "oracle row 1 has seed 0, steps 0, success 1"),
    Case("database", ("report", "--oracle", "--db", "{tmp}/friction_05.sqlite", "--out",
                      "{tmp}/r"), "friction 0.5, outside the hill car's"),
    Case("database", ("report", "--db", "{tmp}/friction_1e300.sqlite", "--out", "{tmp}/r"),
         "friction 1e+300, outside the hill car's"),
    Case("database", ("report", "--db", "{tmp}/steps_5000.sqlite", "--out", "{tmp}/r"),
         "5,000 steps, more than an episode's 1,000"),
    Case("database", ("report", "--oracle", "--db", "{tmp}/huge_oracle.sqlite", "--out",
                      "{tmp}/r"), f"steps {2**62}"),
    Case("database", ("report", "--oracle", "--db", "{tmp}/huge_seed.sqlite", "--out",
                      "{tmp}/r"), "seed 2,000,000,000"),
    Case("database", (*_SWEEP, "--db", "{tmp}/future.sqlite"), "schema version 3"),
    Case("database", ("report", "--db", "{tmp}/corrupted.sqlite", "--out", "{tmp}/r"),
         "integrity check"),
    Case("database", (*_SWEEP, "--db", "{tmp}/corrupted.sqlite"), "integrity check"),
    Case("database", ("reproduce", "--quick", "--out", "{tmp}/o", "--db",
                      "{tmp}/corrupted.sqlite"), "integrity check"),
    Case("database", (*_SWEEP, "--db", "{tmp}/fifo.sqlite"), "not a regular file"),
    Case("database", ("reproduce", "--quick", "--out", "{tmp}/o", "--db",
                      "{tmp}/fifo.sqlite"), "not a regular file"),
    Case("database", ("report", "--db", "{tmp}/fifo.sqlite", "--out", "{tmp}/r"),
         "not a regular file"),
    Case("database", (*_SWEEP, "--db", "{tmp}/new/"), "ends with"),
    # Sizes, refused before allocating.
    Case("size", ("sweep", "friction", "--frictions", "0:0.05:1e-9", "--db", "{tmp}/s.sqlite"),
         "more than the 10,000 allowed"),
    Case("size", ("sweep", "friction", "--frictions", "0:inf:0.01", "--db", "{tmp}/s.sqlite"),
         "frictions must be"),
    Case("size", ("sweep", "friction", "--runs", "10000000", "--db", "{tmp}/s.sqlite"),
         "expected an integer in [1, 100,000]"),
    Case("size", ("bicycle", "--depth", "12"), "more than the 100,000 allowed"),
    Case("size", ("bicycle", "--actions", "9", "--depth", "6"), "9^6 action sequences"),
    Case("size", ("bicycle", "--depth", "5", "--hold", "2000"), "physics steps per decision"),
    Case("value", ("bicycle", "--speed", "0"), "speed (m/s) must be"),
    Case("value", ("bicycle", "--speed", "50"), "speed (m/s) must be"),
    Case("value", ("bicycle", "--model", "randlov", "--speed", "3"), "ride at their own"),
    Case("value", ("bicycle", "--rider-noise", "-0.1"), "rider_noise (m) must be"),
    Case("size", ("suite", "humanoid", "stand", "--method", "random", "--episodes", "1"),
         "21 actuators make a table of 3^21"),
    Case("size", ("suite", "cartpole", "balance", "--horizon", "2000000", "--samples", "1",
                  "--episodes", "1"), "longer than cartpole/balance's episode"),
    Case("value", (*_HILL, "--behaviour", "None"), "argument --behaviour: invalid choice"),
    *(Case("user code", ("suite", "--env", env, "--episodes", "1", "--json"), message,
           in_tmp=True) for env, message in (
        ("diva_case_factories:raises", "raised RuntimeError: boom"),
        ("diva_case_factories:no_random", "takes no `random` argument"),
        ("diva_case_factories:exits", "raised SystemExit: 0"),
        ("diva_case_factories:prints", "returned int, not a dm_control"),
        ("diva_case_factories:not_callable", "success is not callable"),
        ("diva_case_factories:raising", "success(physics) raised KeyError"),
        ("diva_case_factories:no_actuators", "has no actuators"),
        ("diva_case_syntax:make_env", "raised SyntaxError"),
        ("diva_case_raiser:make_env", "raised ValueError: at import"),
        ("os:getcwd", "takes no `random` argument"),
        ("../diva_case_factories:raises", "not a file path"),
        ("./diva_case_factories.py:raises", "not a file path"),
        # a colorsys.py in the working folder is not imported in place of the standard one
        ("colorsys:hls_to_rgb", "takes no `random` argument"))),
    Case("value", (*_HILL, "--start", "upside-down"), "argument --start: invalid choice"),
    Case("size", ("bicycle", "--hold", "1000000000000"), "argument --hold"),
    Case("size", ("hill-car", "--mss-length", "100000", "--constraints", "all"),
         "ranking constraints"),
    Case("size", ("hill-car", "--depth", "40"), "more than the 100,000 allowed"),
    Case("size", ("oracle", "--grid", "100000x100000"), "cells"),
    Case("size", ("suite", "pendulum", "swingup", "--recipe", "falls", "--depth", "20"),
         "allowed"),
    Case("value", ("suite", "pendulum", "swingup", "--depth", "2"),
         "--depth not read by recipe 'goal', planner 'sampling'"),
    Case("value", ("suite", "pendulum", "swingup", "--method", "random", "--gamma", "3"),
         "--gamma not read by method 'random'"),
    # Divergence and nonsense.
    Case("nonsense", ("bicycle", "--start-rate", "1e12"), "start_rate"),
    Case("nonsense", ("bicycle", "--model", "randlov", "--start-rate", "1e300"), "start_rate"),
    Case("nonsense", ("bicycle", "--start-angle", "0.5"), "start_angle"),
    Case("nonsense", ("suite", "cartpole", "swingupp"), "unknown suite task cartpole/swingupp"),
    Case("nonsense", ("oracle", "--seed", "-1"), "expected an integer"),
    Case("nonsense", ("sweep", "friction", "--address", "127.0.0.1:1", "--backend", "ray",
                      "--db", "{tmp}/s.sqlite"), "no Ray cluster answers"),
    Case("nonsense", ("sweep", "friction", "--address", "127.0.0.1:1", "--db",
                      "{tmp}/s.sqlite"), "--address needs --backend ray"),
    Case("nonsense", (*_SWEEP, "--jobs", "0", "--db", "{tmp}/s.sqlite"), "argument --jobs"),
    Case("nonsense", ("reproduce", "--quick", "--jobs", "0", "--out", "{tmp}/o"),
         "argument --jobs"),
    Case("nonsense", ("reproduce", "--quick", "--address", "127.0.0.1:1", "--out", "{tmp}/o"),
         "--address needs --backend ray"),
    Case("output path", ("reproduce", "--quick", "--out", ""), "must be a folder path"),
    Case("output path", ("reproduce", "--quick", "--out", "{tmp}/o", "--db", "{tmp}/new/"),
         "ends with"),
    Case("database", ("reproduce", "--quick", "--out", "{tmp}/o", "--db",
                      "{tmp}/stray/good.sqlite"), "not a diva-rl results database"),
    # Values at the edge of their checks.
    Case("value", ("bicycle", "--start-rate", "-1e-300"), "start_rate"),
    Case("value", ("hill-car", "--gamma", "-inf"), "argument --gamma: expected a finite"),
    Case("value", ("oracle", "--grid", "-5x10"), "grid positions must be"),
    Case("value", ("suite", "pendulum", "swingup", "--perturbation", "1e300"),
         "perturbation must be"),
    Case("value", ("suite", "walker", "stand", "--features", "rootz,rootq"),
         "unknown feature(s) ['rootq']"),
    Case("value", ("suite", "pendulum", "swingup", "--recipe", "falls", "--until", "length"),
         "--until not read by recipe 'falls'"),
    Case("value", (*_SWEEP, "--backend", "ray", "--address", "auto", "--db", "{tmp}/s.sqlite"),
         "host:port"),
    Case("value", (*_SWEEP, "--backend", "ray", "--address", "localhost:abc", "--db",
                   "{tmp}/s.sqlite"), "host:port"),
    Case("value", (*_SWEEP, "--backend", "ray", "--address", "not an address", "--db",
                   "{tmp}/s.sqlite"), "host:port"),
    Case("value", ("reproduce", "--quick", "--backend", "ray", "--address", "auto", "--out",
                   "{tmp}/o"), "host:port"),
    Case("value", (*_SWEEP, "--backend", "ray", "--address", "{http}", "--db",
                   "{tmp}/s.sqlite"), "not a Ray (gRPC) server"),
    Case("value", ("bicycle", "--behaviour", "7"), "behaviour"),
    Case("value", ("bicycle", "--model", "randlov", "--recipe", "model-free", "--q-rider"),
         "--q-rider is the MuJoCo bicycle's"),
    Case("value", ("bicycle", "--recipe", "model-free", "--q-box", "5"),
         "--q-box 5: the Qutility's start box"),
    Case("value", ("bicycle", "--model", "randlov", "--method", "drex"),
         "runs on the MuJoCo bicycle"),
    Case("value", ("hill-car", "--method", "hand", "--rrd", "{tmp}/hand.rrd"),
         "--rrd records DIVA's runs"),
    Case("value", ("suite", "pendulum", "swingup", "--method", "drex", "--rrd",
                   "{tmp}/drex.rrd"), "not method 'drex'"),
    Case("value", ("suite", "pendulum", "swingup", "--method", "random", "--drex-pairs",
                   "10"), "--drex-pairs not read by method 'random'"),
    Case("value", ("hill-car", "--method", "drex", "--drex-gamma", "0"), "drex_gamma"),
    Case("size", ("hill-car", "--method", "drex", "--drex-pairs", "1000000", "--drex-snippet",
                  "100"), "snippet states, more than the 20,000,000 allowed"),
    # Sizes that multiply: checked as products.
    Case("size", ("bicycle", "--stride", "1000000000000"), "control steps, more than"),
    Case("size", ("bicycle", "--depth", "7", "--hold", "100000"), "physics steps per decision"),
    Case("size", ("suite", "pendulum", "swingup", "--recipe", "falls", "--depth", "10",
                  "--hold", "100000"), "physics steps per decision"),
    Case("size", ("suite", "pendulum", "swingup", "--horizon", "2000000", "--samples",
                  "100"), "physics steps per decision"),
    Case("size", ("hill-car", "--method", "diva-mf", "--transitions", "1000000000"),
         "argument --transitions"),
    Case("size", ("oracle", "--episodes", "10000000"), "argument --episodes"),
    Case("size", ("hill-car", "--method", "diva-mf", "--pairs", "600000"),
         "pairs that 1,000 transitions make"),
    Case("size", ("hill-car", "--method", "diva-mf", "--pairs", "7000"), "6,000"),
    Case("size", ("bicycle", "--method", "diva-mf", "--transitions", "10", "--pairs", "46"),
         "pairs that 10 transitions make"),
    Case("size", ("bicycle", "--recipe", "model-free", "--transitions", "100", "--pairs",
                  "201"), "--q-pairs same-state: 100 transitions make 20 states"),
    Case("size", ("bicycle", "--iterations", "100", "--iteration-steps", "10000000"),
         "control steps, more than the 1,000,000,000"),
    Case("size", ("suite", "pendulum", "swingup", "--iteration-steps", "1000000000000"),
         "argument --iteration-steps"),
    # Normalised, not refused: -0 and 0 are one friction.
    Case("normalised", ("sweep", "friction", "--frictions=-0,0", "--runs", "1", "--methods",
                        "diva", "--db", "{tmp}/zero.sqlite", "--json"), "", refused=False),
    # ... and a method named twice is one method.
    Case("normalised", ("sweep", "friction", "--frictions", "0.01", "--runs", "1", "--methods",
                        "diva,diva", "--db", "{tmp}/twice.sqlite", "--json"), "", refused=False),
)


@contextlib.contextmanager
def http_server():
    """A plain HTTP server on a loopback port (where a Ray address might point), yielding
    its ``host:port``."""
    class Quiet(http.server.BaseHTTPRequestHandler):
        def log_message(self, *args):  # its log would be taken for the command's stderr
            pass

    server = http.server.HTTPServer(("127.0.0.1", 0), Quiet)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"127.0.0.1:{server.server_port}"
    finally:
        server.shutdown()
        server.server_close()


def arguments(case: Case, tmp: str, http_address: str) -> list[str]:
    """The case's `diva` arguments with its placeholders filled in."""
    return [a.replace("{tmp}", tmp).replace("{http}", http_address) for a in case.args]


def _npz(path: Path, **arrays) -> Path:
    np.savez(path, **arrays)
    return path


def saved_arrays(ranker, path: Path) -> dict[str, np.ndarray]:
    """`ranker` fitted on one seeded 20-state sequence, saved to `path`; its arrays."""
    ranker.fit([np.random.default_rng(0).normal(size=(20, 2))]).save(path)
    with np.load(path) as data:
        return {k: data[k] for k in data.files}


def utility_files(tmp: Path) -> dict[str, Path]:
    """Crafted saved-utility files, each malformed in one way (a good one included)."""
    import diva

    good = tmp / "good.npz"
    arrays = saved_arrays(diva.RankSVM(gamma=1.0, C=10.0, n_pairs=50), good)
    params = json.loads(str(arrays["params"]))
    files = {"good": good}
    for name, change in (
            ("gamma 'abc'", {"params": np.array(json.dumps({**params, "gamma": "abc"}))}),
            ("gamma NaN", {"params": np.array(json.dumps({**params, "gamma": float("nan")}))}),
            ("gamma -1", {"params": np.array(json.dumps({**params, "gamma": -1.0}))}),
            ("params not JSON", {"params": np.array("{gamma: 1")}),
            ("unknown parameter", {"params": np.array(json.dumps({**params, "kernel": "x"}))}),
            ("NaN support vectors", {"support_vectors": np.full_like(
                arrays["support_vectors"], np.nan)}),
            ("inf weights", {"dual_coef": np.full_like(arrays["dual_coef"], np.inf)}),
            ("mismatched weights", {"dual_coef": arrays["dual_coef"][:-1]}),
            ("3-D support vectors", {"support_vectors": arrays["support_vectors"][None]}),
            ("text weights", {"dual_coef": np.array(["a"] * len(arrays["dual_coef"]))}),
            # finite arrays whose scores are not: they overflow, or inf - inf
            ("weights of 1e308", {"dual_coef": np.full_like(arrays["dual_coef"], 1e308)}),
            ("scale factor 1e300", {"scale_factor": np.full_like(arrays["scale_factor"],
                                                                 1e300),
                                    "scale_offset": np.full_like(arrays["scale_offset"],
                                                                 1e10)})):
        files[name] = _npz(tmp / f"{len(files)}.npz", **{**arrays, **change})
    nested = "[" * 100_000 + "]" * 100_000
    huge = tmp / "huge_header.npz"  # support_vectors declares (10^12, 2): 14.6 TiB
    with zipfile.ZipFile(huge, "w") as archive:
        for name, array in arrays.items():
            with archive.open(f"{name}.npy", "w") as member:
                if name == "support_vectors":
                    header = np.lib.format.header_data_from_array_1_0(array)
                    header["shape"] = (10**12, 2)
                    np.lib.format.write_array_header_1_0(member, header)
                    member.write(array.tobytes())
                else:
                    np.lib.format.write_array(member, array)
    files["npy header shape (10^12, 2)"] = huge
    for name, change in (
            ("params nested 100,000 deep", {"params": np.array(nested)}),
            ("symmetry [7, 'x']", {"params": np.array(json.dumps({**params,
                                                                 "symmetry": [7, "x"]}))}),
            ("zero support vectors", {"support_vectors": arrays["support_vectors"][:0],
                                      "dual_coef": arrays["dual_coef"][:0]}),
            ("scale_factor 0", {"scale_factor": np.zeros_like(arrays["scale_factor"])}),
            ("n_constraints -5", {"n_constraints": np.array(-5)}),
            ("n_constraints 2^62", {"n_constraints": np.array(2**62)})):
        files[name] = _npz(tmp / f"{len(files)}.npz", **{**arrays, **change})
    for name, offsets, value in (("encrypted flag", (6, 8), 1), ("compression method 99",
                                                               (8, 10), 99)):
        files[name] = _patched_zip(tmp / f"{len(files)}.npz", arrays, *offsets, value)
    missing = dict(arrays)
    missing.pop("dual_coef")
    files["member missing"] = _npz(tmp / "missing.npz", **missing)
    files["extra member"] = _npz(tmp / "extra.npz", **arrays, extra=np.zeros(3))
    (tmp / "text.npz").write_text("not a zip")
    files["not a zip"] = tmp / "text.npz"
    files["missing file"] = tmp / "nowhere.npz"
    return files


def _patched_zip(path: Path, arrays: dict, local: int, central: int, value: int) -> Path:
    """An uncompressed .npz of `arrays` whose every member has the 2-byte field at offset
    `local` of its local header and `central` of its central-directory entry set to
    `value` (the general-purpose flags, or the compression method)."""
    np.savez(path, **arrays)
    data = bytearray(path.read_bytes())
    for signature, offset in ((b"PK\x03\x04", local), (b"PK\x01\x02", central)):
        start = data.find(signature)
        while start != -1:
            data[start + offset: start + offset + 2] = value.to_bytes(2, "little")
            start = data.find(signature, start + 4)
    path.write_bytes(bytes(data))
    return path


def fast_utility_files(tmp: Path) -> dict[str, Path]:
    """Saved FastRankSVM files malformed in one way each."""
    import diva

    arrays = saved_arrays(diva.FastRankSVM(n_pairs=50, n_components=10),
                          tmp / "fast_good.npz")
    files = {}
    for name, change in (
            ("zero components", {"components": arrays["components"][:0],
                                 "normalization": arrays["normalization"][:0, :0],
                                 "component_indices": arrays["component_indices"][:0],
                                 "coef": arrays["coef"][:0]}),
            ("negative Nystroem indices", {"component_indices": -arrays["component_indices"]
                                           - 1})):
        files[name] = _npz(tmp / f"fast_{len(files)}.npz", **{**arrays, **change})
    return files


def zip_bomb(path: Path, megabytes: int) -> Path:
    """An .npz whose support_vectors member inflates to `megabytes` of zeros."""
    header = np.lib.format.header_data_from_array_1_0(np.zeros((1, 2)))
    rows = megabytes * 2**20 // 16
    header["shape"] = (rows, 2)
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        with archive.open("support_vectors.npy", "w", force_zip64=True) as member:
            np.lib.format.write_array_header_1_0(member, header)
            chunk = bytes(2**20)
            for _ in range(megabytes):
                member.write(chunk)
        for name in ("params", "dual_coef", "scale_offset", "scale_factor", "n_constraints"):
            archive.writestr(f"{name}.npy", b"")
    return path


def api_cases(tmp: Path) -> list[tuple[str, str, Callable]]:
    """(kind, input, call) for the Python API: each call must raise InvalidInputError."""
    import diva
    from diva import tasks

    cases = [("nonsense", "tasks.load('hill_car', 'reach_top', {'time_limit': nan})",
              lambda: tasks.load("hill_car", "reach_top", {"time_limit": float("nan")})),
             ("nonsense", "tasks.load('bicycle', 'balance', {'time_limit': -1})",
              lambda: tasks.load("bicycle", "balance", {"time_limit": -1.0}))]
    for name, path in utility_files(tmp).items():
        if name != "good":
            cases.append(("saved utility", f"RankSVM.load({name})",
                          lambda path=path: diva.RankSVM.load(path)))
    for name, path in fast_utility_files(tmp).items():
        cases.append(("saved utility", f"FastRankSVM.load({name})",
                      lambda path=path: diva.FastRankSVM.load(path)))
    try:
        import gymnasium

        import diva.gym
    except ImportError:  # the gym extra is not installed: nothing of it to try
        gymnasium = None
    if gymnasium is not None:
        for kwargs in ({"noise": float("nan")}, {"noise": -1.0}, {"noise": 1e300},
                       {"max_steps": float("inf")}, {"max_steps": "many"}, {"max_steps": -5}):
            text = ", ".join(f"{k}={v!r}" for k, v in kwargs.items())
            cases.append(("gymnasium", f"gymnasium.make('diva/RandlovBicycle-v0', {text})",
                          lambda kwargs=kwargs: gymnasium.make("diva/RandlovBicycle-v0",
                                                               **kwargs)))
        cases.append(("gymnasium", "gymnasium.make('diva/HillCar-v0', friction=nan)",
                      lambda: gymnasium.make("diva/HillCar-v0", friction=float("nan"))))
    good = diva.RankSVM.load(utility_files(tmp)["good"])
    cases.append(("saved utility", "RankSVM.decision_function([[nan, 0]])",
                  lambda: good.decision_function([[float("nan"), 0.0]])))
    return cases


def _first_error_line(stderr: str) -> str:
    lines = [line for line in stderr.splitlines() if line.startswith("diva: error")]
    return lines[0] if lines else (stderr.strip().splitlines() or [""])[-1]


def _fingerprint(tmp: Path) -> dict[Path, str]:
    """SHA-256 of every regular file under `tmp` (FIFOs are not read: that would block)."""
    return {path: hashlib.sha256(path.read_bytes()).hexdigest()
            for path in sorted(tmp.rglob("*")) if path.is_file()}


def _changed(before: dict[Path, str], tmp: Path, refused: bool) -> bool:
    """Whether a prepared input changed or vanished, or (for a refusal, which must touch
    nothing) any file appeared."""
    after = _fingerprint(tmp)
    if any(after.get(path) != digest for path, digest in before.items()):
        return True
    return refused and set(after) != set(before)


HANG_S = 60  # a command still running after this long counts as a hang


def main() -> None:
    import diva

    rows = []  # (class, input, exit, message, traceback, hang, changed, wall)
    with tempfile.TemporaryDirectory() as name, http_server() as http_address:
        tmp = Path(name)
        prepare(tmp)
        env = {**os.environ, "PYTHONWARNINGS": "ignore"}
        for case in CASES:
            args = arguments(case, name, http_address)
            before = _fingerprint(tmp)
            start = time.perf_counter()
            try:
                done = subprocess.run([sys.executable, "-m", "diva.cli", *args],
                                      capture_output=True, text=True, timeout=HANG_S, env=env,
                                      cwd=name if case.in_tmp else None)
                code, stderr, hang = done.returncode, done.stderr, False
            except subprocess.TimeoutExpired:
                code, stderr, hang, done = "killed", "", True, None
            wall = time.perf_counter() - start
            shown = " ".join(a.replace(name, "TMP").replace(LONG_NAME, "<300 x>")
                             .replace(LONG_PATH, "<2,100 x a/>") if a else '""'
                             for a in args).replace(http_address, "HTTP-SERVER")
            if hang:
                line = f"still running after {HANG_S} s"
            elif case.refused:
                line = _first_error_line(stderr).replace(name, "TMP").replace(
                    http_address, "HTTP-SERVER")
            else:
                summary = json.loads(done.stdout)
                line = f"accepted: {summary['jobs']} job (one friction), {summary['ran']} ran"
            rows.append((case.kind, f"`diva {shown}`", code, line, "Traceback" in stderr, hang,
                         _changed(before, tmp, case.refused), wall))
        cases = api_cases(tmp)
        before = _fingerprint(tmp)
        for kind, text, call in cases:
            start = time.perf_counter()
            try:
                call()
                code, line = 0, "accepted"
            except diva.InvalidInputError as error:
                code, line = "InvalidInputError", str(error).replace(name, "TMP")
            rows.append((kind, f"`{text}`", code, line, False, False,
                         _changed(before, tmp, True), time.perf_counter() - start))
        bomb = zip_bomb(tmp / "bomb.npz", 1024)
        before = _fingerprint(tmp)
        start = time.perf_counter()
        try:
            diva.RankSVM.load(bomb)
            code, line = 0, "accepted"
        except diva.InvalidInputError as error:
            code, line = "InvalidInputError", str(error).replace(name, "TMP")
        rows.append(("saved utility", f"`RankSVM.load(zip bomb: {bomb.stat().st_size:,} bytes "
                     "inflating to 1 GiB)`", code, line, False, False,
                     _changed(before, tmp, True), time.perf_counter() - start))
    tracebacks, hangs, changed = (sum(r[i] for r in rows) for i in (4, 5, 6))
    refused = sum(r[2] in (2, "InvalidInputError") for r in rows)
    print("# Reliability: bad input gets one line, before any work\n")
    print("Made by `python tests/bad_inputs.py > docs/reliability.md` (each command in a "
          "fresh process; `tests/test_reliability.py` asserts the same cases). Exit 2 = "
          "refused with one line on stderr; API rows name the exception. Wall time includes "
          "the ~2 s import of MuJoCo and dm_control: every refusal comes before any work. "
          f"A command still running after {HANG_S} s counts as a hang; *inputs changed* "
          "compares the SHA-256 of every prepared file before and after each case (and, for "
          "a refusal, that no file appeared, such as a `-shm` or a report folder).\n")
    print(f"{len(rows)} inputs: {refused} refused with one line, {len(rows) - refused} "
          f"handled (accepted as the same input normalised), {tracebacks} tracebacks, "
          f"{hangs} hangs, {changed} changed inputs.\n")
    kinds = list(dict.fromkeys(r[0] for r in rows))
    print("| class | inputs | refused | tracebacks | hangs | inputs changed |\n"
          "|---|---|---|---|---|---|")
    for kind in kinds:
        mine = [r for r in rows if r[0] == kind]
        print(f"| {kind} | {len(mine)} | {sum(r[2] in (2, 'InvalidInputError') for r in mine)}"
              f" | {sum(r[4] for r in mine)} | {sum(r[5] for r in mine)} | "
              f"{sum(r[6] for r in mine)} |")
    for kind in kinds:
        print(f"\n## {kind}\n")
        print("| input | exit | message | traceback | inputs changed | wall s |\n"
              "|---|---|---|---|---|---|")
        for _, text, code, line, traceback, _hang, touched, wall in (r for r in rows
                                                                     if r[0] == kind):
            message = line.replace("|", "\\|")
            print(f"| {text} | {code} | {message} | {'yes' if traceback else 'no'} | "
                  f"{'yes' if touched else 'no'} | {wall:.1f} |")
    print("\n## Not in the table\n\nTested in `tests/test_sweep.py`, "
          "`tests/test_reliability.py` and `tests/test_properties.py`: "
          "SIGKILL at random moments after rows were written loses and duplicates no row, and "
          "a store whose rows a killed writer left in its `-wal` is read back whole (from a "
          "private copy: the files stay byte-identical); SIGTERM and Ctrl-C stop a sweep's "
          "workers at once. A stray `-wal` (another database's) beside a good store is "
          "refused and the store, the `-wal` and the folder stay byte-identical. Two sweeps on "
          "one database both run every unfinished job (the second insert of a run is "
          "ignored, so results stay correct, but the work is done twice): give concurrent "
          "sweeps disjoint jobs. A read-only folder or database is refused the same way "
          "before any run (a test; as root it drops the capability that lets root write "
          "read-only files, with setpriv). A local Ray instance started by `--backend ray` "
          "without `--address` listens on loopback only and starts no dashboard (a test "
          "reads every listening socket of the sweep's process tree from `/proc`). A "
          "property-based test (hypothesis, derandomized) draws values of every type for "
          "every config field, every hill-car flag and every member of a saved utility: "
          "each gives a result or one `InvalidInputError`, within 5 s, its file unchanged.")


if __name__ == "__main__":
    main()
