"""README.md stays true: its two set-up commands, its test command in .ci/run, its generated tables."""

import re
import subprocess
import sys
from pathlib import Path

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
