"""README.md stays true: its two set-up commands, its test command in .ci/run, its generated tables, and its
Python examples and those of docs/ run from any directory."""

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _commands() -> list[str]:
    readme = (ROOT / "README.md").read_text()
    return re.findall(r"```sh\n(.+?)\n```", readme)[:2]


def test_readme_starts_with_the_two_commands():
    main, tests = _commands()
    assert main.startswith("python3 -m venv .venv") and main.endswith("spr3pin paper")
    assert "pytest" in tests


def test_ci_runs_exactly_the_readme_test_command():
    ci = (ROOT / ".ci" / "run").read_text().strip().splitlines()
    assert ci[-1] == _commands()[1]


def test_readme_table7_is_what_the_script_prints():
    p = subprocess.run([sys.executable, str(ROOT / "scripts" / "table7.py"), "--check"], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr


def _python_blocks() -> list[tuple[str, int, str]]:
    out = []
    for doc in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]:
        for n, code in enumerate(re.findall(r"```python\n(.*?)```", doc.read_text(encoding="utf-8"), flags=re.S)):
            out.append((doc.relative_to(ROOT).as_posix(), n, code))
    return out


BLOCKS = _python_blocks()


def test_the_docs_have_python_examples():
    assert {d for d, _, _ in BLOCKS} >= {"README.md", "docs/urdf.md"} and len(BLOCKS) >= 8


@pytest.mark.parametrize("doc, n, code", BLOCKS, ids=[f"{d}#{n}" for d, n, _ in BLOCKS])
def test_python_example_runs_from_any_directory(tmp_path, doc, n, code):
    """Each Python block of the README and docs/*.md, extracted and run from an empty temporary directory
    (the package on the path as if installed)."""
    script = tmp_path / "example.py"
    script.write_text(code, encoding="utf-8")
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    res = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True, env=env, timeout=300)
    assert res.returncode == 0, f"{doc} block {n}:\n{res.stderr[-3000:]}"
