"""Bad input gets one line and exit 2 before any work (the cases of tests/bad_inputs.py),
malformed saved utilities one error type, and interrupted sweeps lose nothing."""

import json
import os
import shutil
import signal
import sqlite3
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
from bad_inputs import (
    CASES,
    api_cases,
    arguments,
    http_server,
    our_store,
    prepare,
    saved_arrays,
    stray_wal,
    utility_files,
    zip_bomb,
)

import diva
import diva.saved


@pytest.fixture(scope="module")
def scratch(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("bad")
    prepare(tmp)
    return tmp


@pytest.fixture(scope="module")
def http_address():
    with http_server() as address:
        yield address


@pytest.mark.parametrize("case", CASES, ids=[" ".join(c.args)[:60] for c in CASES])
def test_cli_case(case, scratch, http_address, cli_error, capsys, monkeypatch):
    args = arguments(case, str(scratch), http_address)
    if case.in_tmp:  # the user's modules are found in the working folder
        monkeypatch.chdir(scratch)
        monkeypatch.setattr(sys, "path", list(sys.path))
    start = time.perf_counter()
    code, err = cli_error(args)
    if not case.refused:
        assert code == 0, err
        return
    lines = [line for line in err.splitlines() if line.startswith("diva: error")]
    assert code == 2 and len(lines) == 1 and case.message in lines[0], err
    # No start line before the refusal: nothing began (a user's module may print: its
    # lines go to stderr, never into the --json result on stdout).
    assert (err.strip().splitlines()[-1] if case.in_tmp else err.strip()) == lines[0]
    assert "Traceback" not in err
    assert time.perf_counter() - start < 5.0  # refused before any work


def test_refused_database_inputs_are_left_untouched(scratch, cli_error):
    for name in ("foreign_other.sqlite", "random.sqlite"):
        before = (scratch / name).read_bytes()
        cli_error(["sweep", "friction", "--db", str(scratch / name)])
        cli_error(["report", "--db", str(scratch / name), "--out", str(scratch / "r")])
        assert (scratch / name).read_bytes() == before
        assert not Path(f"{scratch / name}-wal").exists()


@pytest.mark.parametrize("command", ("sweep", "report"))
def test_a_stray_wal_beside_a_good_store_is_refused_and_nothing_changes(tmp_path, cli_error,
                                                                        command):
    store = stray_wal(tmp_path / "stray")
    files = sorted(tmp_path.rglob("*"))
    before = {path: path.read_bytes() for path in files if path.is_file()}
    args = (["sweep", "friction", "--runs", "1", "--frictions", "0.01", "--methods", "diva"]
            if command == "sweep" else ["report", "--out", str(tmp_path / "r")])
    code, err = cli_error([*args, "--db", str(store)])
    assert code == 2 and "tables" not in err and "table z" in err, err
    assert sorted(tmp_path.rglob("*")) == files  # no -shm, no report folder
    assert {path: path.read_bytes() for path in before} == before


def test_a_store_and_its_wal_left_by_a_killed_writer_are_recovered(tmp_path):
    from diva.study.runs.store import ResultStore

    db = our_store(tmp_path / "runs.sqlite", rows=2)
    writer = sqlite3.connect(db)  # a writer that dies with its rows only in the -wal
    writer.execute("PRAGMA wal_autocheckpoint=0")
    with writer:
        writer.execute("UPDATE runs SET seed = 7 WHERE rowid = 1")
    wal = Path(f"{db}-wal")
    saved = wal.read_bytes(), db.read_bytes()
    writer.close()  # (closing checkpoints: put the killed writer's files back)
    db.write_bytes(saved[1])
    wal.write_bytes(saved[0])
    store = ResultStore(db, readonly=True)
    assert sorted(row["seed"] for row in store.rows()) == [0, 7]
    store.close()
    assert (wal.read_bytes(), db.read_bytes()) == saved  # read from a private copy
    store = ResultStore(db)
    assert sorted(seed for _, seed in store.finished()) == [0, 7]
    store.close()


def test_report_reads_a_committed_database_without_leaving_files(tmp_path):
    db = Path(__file__).parent.parent / "docs" / "results.sqlite"
    before = db.read_bytes()
    from diva.study.runs.store import ResultStore

    store = ResultStore(db, readonly=True)
    assert len(store.rows()) > 0
    store.close()
    assert db.read_bytes() == before
    assert not Path(f"{db}-wal").exists() and not Path(f"{db}-shm").exists()


def test_our_database_is_marked(tmp_path):
    from diva.study.runs.store import APPLICATION_ID, ResultStore

    store = ResultStore(tmp_path / "runs.sqlite")
    assert store.connection.execute("PRAGMA application_id").fetchone()[0] == APPLICATION_ID
    store.close()


def test_every_malformed_utility_file_raises_one_error_type(tmp_path):
    for _kind, _text, call in api_cases(tmp_path):
        with pytest.raises(diva.InvalidInputError):
            call()
    good = utility_files(tmp_path)["good"]
    assert np.isfinite(diva.RankSVM.load(good).decision_function(np.zeros((1, 2)))).all()


def test_a_zip_bomb_is_refused_by_its_declared_size(tmp_path, monkeypatch):
    monkeypatch.setattr(diva.saved, "MAX_BYTES", 2 * 2**20)
    bomb = zip_bomb(tmp_path / "bomb.npz", 4)
    assert bomb.stat().st_size < 100_000
    with pytest.raises(diva.saved.SavedUtilityError, match="would decompress"):
        diva.RankSVM.load(bomb)


def test_fast_ranker_file_is_validated(tmp_path):
    arrays = saved_arrays(diva.FastRankSVM(n_pairs=50, n_components=10),
                          tmp_path / "fast.npz")
    np.savez(tmp_path / "bad.npz", **{**arrays, "coef": arrays["coef"][:-1]})
    with pytest.raises(diva.saved.SavedUtilityError, match="coef has shape"):
        diva.FastRankSVM.load(tmp_path / "bad.npz")


_SLOW_SWEEP = textwrap.dedent("""
    import sys, time
    import diva.study.runs.jobs as jobs
    import diva.study.runs.sweep as sweep
    def slow(seed, method, friction, **config):
        time.sleep(0.05)
        return {"steps": 100 + seed, "success": True, "transitions": 1, "learn_s": 0.0,
                "evaluate_s": 0.0, "wall_s": 0.0}
    jobs.sweep_run = slow
    todo = jobs.friction_jobs([0.0, 0.01], ["diva", "sarsa"], 15)
    sweep.run_sweep(todo, db=sys.argv[1], n_jobs=1)
""")


def _rows(db) -> tuple[int, int]:
    import sqlite3

    connection = sqlite3.connect(db)
    try:
        return connection.execute(
            "SELECT COUNT(*), COUNT(DISTINCT config_hash || ':' || seed) FROM runs").fetchone()
    except sqlite3.OperationalError:  # the sweep has not created its table yet
        return (0, 0)
    finally:
        connection.close()


def test_sigkill_after_rows_were_written_loses_and_duplicates_nothing(tmp_path):
    db = tmp_path / "runs.sqlite"
    rng = np.random.default_rng(0)
    for _ in range(3):
        process = subprocess.Popen([sys.executable, "-c", _SLOW_SWEEP, str(db)],
                                   stderr=subprocess.DEVNULL)
        before = _rows(db)[0] if db.exists() else 0
        deadline = time.time() + 60
        while time.time() < deadline and (not db.exists() or _rows(db)[0] < before + 2):
            time.sleep(0.02)
        time.sleep(rng.uniform(0.0, 0.2))  # land anywhere, rows already written
        process.send_signal(signal.SIGKILL)
        process.wait()
        total, distinct = _rows(db)
        assert total == distinct and total >= before + 2
    subprocess.run([sys.executable, "-c", _SLOW_SWEEP, str(db)], check=True,
                   stderr=subprocess.DEVNULL)
    assert _rows(db) == (60, 60)


def _workers(parent: int) -> list[int]:
    done = subprocess.run(["pgrep", "-P", str(parent), "-f", "popen_loky_posix"],
                          capture_output=True, text=True)
    return [int(pid) for pid in done.stdout.split()]


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


@pytest.mark.skipif(os.cpu_count() < 2, reason="needs worker processes")
def test_sigterm_stops_the_sweep_and_its_workers(tmp_path):
    db = tmp_path / "runs.sqlite"
    process = subprocess.Popen(
        [sys.executable, "-m", "diva.cli", "sweep", "friction", "--runs", "4", "--frictions",
         "0.01", "--methods", "diva,sarsa", "--db", str(db), "--jobs", "2"],
        stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    workers = []
    while time.time() < deadline and len(workers) < 2:
        workers = _workers(process.pid)
        time.sleep(0.1)
    assert len(workers) == 2
    time.sleep(2.0)
    process.send_signal(signal.SIGTERM)
    _, err = process.communicate(timeout=30)
    assert process.returncode == 143 and "terminated" in err
    time.sleep(1.0)
    assert not any(_alive(pid) for pid in workers)


def _without_root_override() -> list[str]:
    # Root writes read-only files anyway; dropping these capabilities makes it honour them.
    if os.geteuid() != 0:
        return []
    if shutil.which("setpriv") is None:
        pytest.skip("running as root without setpriv: read-only files stay writable")
    return ["setpriv", "--bounding-set", "-dac_override,-dac_read_search,-fowner"]


def test_read_only_folder_and_database_are_refused_before_work(tmp_path):
    folder = tmp_path / "ro"
    folder.mkdir()
    from diva.study.runs.store import ResultStore

    ResultStore(folder / "runs.sqlite").close()
    ResultStore(folder / "unreadable.sqlite").close()
    (folder / "runs.sqlite").chmod(0o444)
    (folder / "unreadable.sqlite").chmod(0o000)
    folder.chmod(0o555)
    prefix = _without_root_override()
    try:
        for args, message in ((["hill-car", "--rrd", str(folder / "x.rrd")], "cannot write"),
                              (["sweep", "friction", "--db", str(folder / "runs.sqlite")],
                               "not writable"),
                              (["report", "--db", str(folder / "unreadable.sqlite"), "--out",
                                str(tmp_path / "r")], "cannot be read")):
            start = time.perf_counter()
            done = subprocess.run([*prefix, sys.executable, "-m", "diva.cli", *args],
                                  capture_output=True, text=True, timeout=120)
            assert done.returncode == 2 and message in done.stderr, done.stderr
            assert "Traceback" not in done.stderr
            assert time.perf_counter() - start < 20.0  # refused before any run
    finally:
        folder.chmod(0o755)


_RAY_SWEEP = textwrap.dedent("""
    import json, os, sys, time
    import diva.study.runs.backends as backends

    class Slow:  # defined here, so that Ray ships it by value to its workers
        def __init__(self, seed):
            self.seed = seed
        def run(self):
            time.sleep(0.2)
            return {"seed": self.seed}

    def listening(root):
        children = {}
        for entry in os.listdir("/proc"):
            try:
                with open(f"/proc/{entry}/stat") as file:
                    parent = int(file.read().rsplit(")", 1)[1].split()[1])
                children.setdefault(parent, []).append(int(entry))
            except (OSError, ValueError, IndexError):
                pass
        pids, todo = set(), [root]
        while todo:
            pid = todo.pop()
            pids.add(pid)
            todo.extend(children.get(pid, []))
        inodes = set()
        for pid in pids:
            try:
                for fd in os.listdir(f"/proc/{pid}/fd"):
                    link = os.readlink(f"/proc/{pid}/fd/{fd}")
                    if link.startswith("socket:["):
                        inodes.add(link[8:-1])
            except OSError:
                pass
        found = []
        for table in ("/proc/net/tcp", "/proc/net/tcp6"):
            with open(table) as file:
                for line in file.readlines()[1:]:
                    fields = line.split()
                    if fields[3] == "0A" and fields[9] in inodes:  # LISTEN
                        found.append(fields[1].rsplit(":", 1)[0])
        return found

    stream = backends._ray([Slow(0), Slow(1)], None, 1)
    next(stream)  # one job done: the instance is up, its workers started
    import ray
    gcs = ray.get_runtime_context().gcs_address
    backends.check_reachable(gcs)  # a live GCS passes the address check
    print(json.dumps(listening(os.getpid())))
    list(stream)
""")
_LOOPBACK = {"0100007F", "00000000000000000000000001000000",  # 127.0.0.1, ::1
             "0000000000000000FFFF00000100007F"}  # ::ffff:127.0.0.1


@pytest.mark.skipif(not Path("/proc/net/tcp").exists(), reason="reads Linux's /proc")
@pytest.mark.xdist_group("ray")  # one local Ray instance at a time
def test_a_local_ray_sweep_listens_on_loopback_only():
    pytest.importorskip("ray")
    done = subprocess.run([sys.executable, "-c", _RAY_SWEEP], capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    addresses = json.loads(done.stdout.strip().splitlines()[-1])
    assert len(addresses) >= 3  # the GCS, the raylet, the workers...
    assert set(addresses) <= _LOOPBACK, addresses


def test_an_address_where_no_ray_server_answers_is_refused_quickly():
    from diva.study.runs.backends import check_reachable

    with http_server() as address:
        start = time.perf_counter()
        with pytest.raises(diva.InvalidInputError, match="not a Ray"):
            check_reachable(address)
        assert time.perf_counter() - start < 6.0
    for address in ("auto", "localhost:abc", "not an address", "127.0.0.1:0", ":80",
                    "ray://host:99999"):
        with pytest.raises(diva.InvalidInputError, match="host:port"):
            check_reachable(address)
