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


def _design_module_rows() -> str:
    text = (ROOT / "docs" / "design.md").read_text(encoding="utf-8")
    start = text.index("| module | job |")
    return "\n".join(ln for ln in text[start:].splitlines() if ln.startswith("| `"))


def test_design_module_table_names_every_module_once():
    """docs/design.md's module table has a row for every module of the package (a ``studies.*`` or
    ``spr3.routes.*`` row names its modules bare; ``cli`` has one module per subcommand, its helpers named)."""
    rows = _design_module_rows().splitlines()
    first = {ln.split("|")[1] for ln in rows}
    missing, twice = [], []
    for f in sorted((ROOT / "spr3pin").rglob("*.py")):
        rel = f.relative_to(ROOT / "spr3pin").with_suffix("")
        parts = rel.parts
        if parts[-1] in ("__init__", "__main__") or (parts[0] == "cli" and not parts[-1].endswith("_args")):
            continue
        dotted = ".".join(parts)
        group = {"studies": " `studies.*` ", "cli": " `cli` "}.get(parts[0], " `spr3.routes.*` " if parts[:2] == ("spr3", "routes") else "")
        if group:
            row = next((ln for ln in rows if ln.split("|")[1] == group), "")
            n = int(f"`{parts[-1]}`" in row)
        else:
            n = sum(f"`{dotted}`" in c for c in first)
        if n == 0:
            missing.append(dotted)
        elif n > 1:
            twice.append(dotted)
    assert not missing and not twice, (missing, twice)


def test_readme_use_block_has_every_command():
    from spr3pin import cli

    text = (ROOT / "README.md").read_text(encoding="utf-8")
    use = text[text.index("## Use"):text.index("\n## ", text.index("## Use") + 1)]
    assert [c for c in cli.COMMANDS if not re.search(rf"spr3pin (?:[a-z|]*\|)?{c}\b", use)] == []


def test_readme_robot_lines_name_the_commands_that_take_robot():
    """The Use block's ``--robot`` lines name exactly the commands whose parser has ``--robot``."""
    import argparse

    from spr3pin import cli

    sub = next(a for a in cli.build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    takes = {name for name, p in sub.choices.items() if any("--robot" in a.option_strings for a in p._actions)}
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    use = text[text.index("## Use"):text.index("\n## ", text.index("## Use") + 1)]
    listed = set()
    for line in use.splitlines():
        m = re.match(r"spr3pin ([a-z|]+) .*--robot", line)
        if m:
            listed |= set(m.group(1).split("|"))
    assert listed == takes
