import json
import subprocess
import sys

import pytest


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "diva.cli", *args], capture_output=True,
                          text=True, timeout=300)


def test_json_output_is_exactly_one_object():
    done = run_cli("hill-car", "--friction", "0.01", "--episodes", "2", "--mss-length", "300",
                   "--rank-pairs", "300", "--json", "--seed", "4")
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout)  # raises if anything else is on stdout
    assert result["config"]["friction"] == 0.01 and result["config"]["seed"] == 4
    assert [e["seed"] for e in result["episodes"]] == [4, 5]
    assert {"success_rate", "median_steps"} <= set(result["summary"])


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["hill-car", "--friction", "0.2"], "friction must be in [0, 0.05]"),
        (["hill-car", "--friction", "nan"], "finite number"),
        (["hill-car", "--friction", "abc"], "expected a number"),
        (["hill-car", "--episodes", "0"], "in [1, 100,000]"),
        (["hill-car", "--mss-length", "1"], "--mss-length"),
        (["hill-car", "--gamma", "-1"], "gamma"),
        (["hill-car", "--iterations", "1", "--method", "diva-mf"], "needs method 'diva'"),
        (["hill-car", "--iterations", "101"], "in [0, 100]"),
        (["bicycle", "--iterations", "1", "--method", "diva-mf"], "needs method 'diva'"),
        (["suite", "cartpole", "balance", "--iterations", "1", "--method", "hand"],
         "--iterations not read by method 'hand'"),
        (["suite", "lqr", "lqr_2_1", "--method", "random"], "has no time limit"),
        (["suite", "cartpole", "balance", "--hold", "5"],
         "--hold not read by recipe 'goal', planner 'sampling'"),
        (["suite", "cartpole", "balance", "--recipe", "falls", "--horizon", "5"],
         "--horizon not read by recipe 'falls', planner 'greedy'"),
        (["fly"], "invalid choice"),
    ],
)
def test_bad_input_exits_nonzero_with_one_line(args, message, cli_error):
    code, err = cli_error(args)
    assert code == 2
    lines = [line for line in err.splitlines() if line.startswith("diva: error")]
    assert len(lines) == 1 and message in lines[0], err
    assert "Traceback" not in err


def test_help_lists_the_commands():
    done = run_cli("--help")
    assert done.returncode == 0
    assert "demo" in done.stdout and "hill-car" in done.stdout


def test_every_option_has_help_and_shows_its_default():
    import argparse

    from diva.cli import build_parser

    parser = build_parser()
    commands = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    for name, sub in commands.choices.items():
        formatter = sub._get_formatter()
        for action in sub._actions:
            if not action.option_strings or action.nargs == 0 or action.dest == "help":
                continue  # positionals, flags and --help have no default to show
            text = formatter._get_help_string(action)
            assert action.help, (name, action.option_strings)
            assert "default" in text, (name, action.option_strings, text)


def test_report_json_names_the_files(tmp_path, capsys):
    from diva import cli

    db = "docs/results.sqlite"
    assert cli.main(["report", "--db", db, "--out", str(tmp_path), "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["runs"] > 0 and result["figure"].endswith("fig2_friction.png")


@pytest.mark.parametrize("args, progress", [
    (["hill-car", "--episodes", "2", "--mss-length", "50"], "episodes:"),
    (["bicycle", "--model", "randlov", "--steps", "20", "--runs", "2", "--jobs", "1"],
     "bicycle runs:"),
    (["oracle", "--grid", "21x21", "--episodes", "1"], "value iteration (friction 0.01)"),
    (["sweep", "friction", "--runs", "1", "--frictions", "0.01", "--methods", "diva",
      "--jobs", "1", "--db", "{tmp}/s.sqlite"], "sweep friction:"),
], ids=["hill-car", "bicycle", "oracle", "sweep"])
def test_long_commands_show_progress_on_stderr_under_json(args, progress, tmp_path, capsys):
    from diva import cli

    code = cli.main([a.replace("{tmp}", str(tmp_path)) for a in args] + ["--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    json.loads(out)  # stdout: exactly one JSON object
    assert progress in err and "/" in err.split(progress, 1)[1]  # a bar: done/total


@pytest.mark.parametrize("error", ["worker", "memory"])
def test_a_killed_worker_or_no_memory_is_one_line_and_no_result(error, monkeypatch, capsys):
    from joblib.externals.loky.process_executor import TerminatedWorkerError

    from diva import cli

    def run_out(args):
        raise TerminatedWorkerError("SIGKILL(-9)") if error == "worker" else MemoryError()

    monkeypatch.setitem(cli.COMMANDS, "bicycle", run_out)
    assert cli.main(["bicycle", "--runs", "1"]) == 1
    captured = capsys.readouterr()
    assert captured.out == "" and len(captured.err.splitlines()) == 1
    assert "no result recorded" in captured.err and "Traceback" not in captured.err


def test_a_reader_that_closes_stdout_early_gets_no_traceback():
    # `diva ... --json | head`: the pipe closes before the result is written.
    process = subprocess.Popen([sys.executable, "-m", "diva.cli", "reproduce", "--list",
                                "--json"], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    process.stdout.close()  # long before the interpreter has imported diva
    stderr = process.communicate(timeout=60)[1].decode()
    assert process.returncode == 1 and "Traceback" not in stderr, stderr
