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
