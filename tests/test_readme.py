from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_ci_runs_exactly_the_readme_test_command():
    readme = (ROOT / "README.md").read_text()
    ci_lines = (ROOT / ".ci" / "run").read_text().splitlines()
    marker = ci_lines.index("# The README's test command, exactly (tests/test_readme.py "
                            "checks that they agree):")
    command = ci_lines[marker + 1]
    assert "pytest" in command
    assert f"```bash\n{command}\n```" in readme


def test_readme_names_the_demo_command():
    assert "diva demo" in (ROOT / "README.md").read_text()


def test_the_readme_python_examples_run_as_written(capsys):
    # A newcomer copies these blocks in order (later ones use the first one's `env`).
    import re

    blocks = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), re.S)
    assert len(blocks) >= 3
    namespace = {}
    for block in blocks:
        exec(compile(block, "README.md", "exec"), namespace)
    printed = capsys.readouterr().out
    assert "'success_rate': 1.0" in printed and "'steps': 2000" in printed
