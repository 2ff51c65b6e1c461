import re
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


def _run_python_blocks(name: str) -> int:
    # A newcomer copies a page's blocks in order (later ones use the first one's `env`).
    blocks = re.findall(r"```python\n(.*?)```", (ROOT / name).read_text(), re.S)
    namespace = {}
    for block in blocks:
        exec(compile(block, name, "exec"), namespace)
    return len(blocks)


def test_the_readme_python_example_runs_as_written(capsys):
    assert _run_python_blocks("README.md") == 1
    assert "'success_rate': 1.0" in capsys.readouterr().out


def test_the_usage_page_python_examples_run_as_written(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # where its recording goes
    assert _run_python_blocks("docs/usage.md") >= 3
    assert (tmp_path / "bicycle.rrd").stat().st_size > 10_000
    printed = capsys.readouterr().out
    assert "'success_rate': 1.0" in printed and "'steps': 2000" in printed


def test_the_readme_is_a_front_page_whose_links_resolve():
    readme = (ROOT / "README.md").read_text()
    assert len(readme.splitlines()) <= 150
    links = re.findall(r"\]\(([^)]+)\)", readme)
    assert "docs/index.md" in links
    assert all((ROOT / link).is_file() for link in links), links
