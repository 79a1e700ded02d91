"""``spr3pin --help``, ``--version`` and every ``spr3pin SUB --help`` import no heavy module (Pinocchio, SciPy,
Matplotlib, ...): the subcommands are listed from ``COMMAND_HELP``, which must say what each module's
``add_parser`` says; a subcommand's parser is built on its own, from light modules (the heavy ones are imported
by the run functions). (The time itself is measured by scripts/bench_startup.py, never asserted here.)"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

import pytest

from spr3pin import cli

ROOT = Path(__file__).resolve().parents[2]
HEAVY = ("pinocchio", "scipy", "matplotlib", "meshcat", "tqdm", "yaml")


def test_command_help_is_what_the_modules_say():
    parser = cli.build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    assert {a.dest: a.help for a in sub._choices_actions} == cli.COMMAND_HELP
    assert tuple(cli.COMMAND_HELP) == cli.COMMANDS


@pytest.mark.parametrize("argv", [["--help"], ["--version"], []])
def test_help_and_version_import_nothing_heavy(argv):
    code = ("import sys\nfrom spr3pin.cli import main\n"
            f"try:\n    status = main({argv!r})\nexcept SystemExit as e:\n    status = e.code\n"
            f"print(status, [m for m in {HEAVY!r} if m in sys.modules])")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                         env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"})
    status, heavy = res.stdout.strip().splitlines()[-1].split(" ", 1)
    assert heavy == "[]", res.stdout
    assert status == ("2" if not argv else "0")
    if argv == ["--help"]:
        for name, text in cli.COMMAND_HELP.items():
            assert name in res.stdout and text.split()[0] in res.stdout
    if argv == ["--version"]:
        assert res.stdout.startswith("spr3pin ")


def test_a_subcommands_help_imports_nothing_heavy():
    """``spr3pin SUB --help`` for every SUB, each in turn in one fresh interpreter: the heavy modules present
    after each (none may be; the first SUB that brings one in is named)."""
    code = ("import contextlib, io, sys\nfrom spr3pin.cli import COMMANDS, main\n"
            "for name in COMMANDS:\n"
            "    out = io.StringIO()\n"
            "    with contextlib.redirect_stdout(out):\n"
            "        try:\n            status = main([name, '--help'])\n"
            "        except SystemExit as e:\n            status = e.code\n"
            f"    print(name, status, 'usage: spr3pin ' + name in out.getvalue(), [m for m in {HEAVY!r} if m in sys.modules])\n")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300,
                         env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"})
    assert res.returncode == 0, res.stderr
    rows = [line.split(" ", 3) for line in res.stdout.strip().splitlines()]
    assert [r[0] for r in rows] == list(cli.COMMANDS)
    for name, status, usage, heavy in rows:
        assert (status, usage, heavy) == ("0", "True", "[]"), f"spr3pin {name} --help: exit {status}, imported {heavy}"


def test_a_subcommand_and_its_help_still_work(capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main(["deflect", "--help"])
    assert exc.value.code == 0 and "--pose" in capsys.readouterr().out
    assert cli.main(["nope"]) == 2
    assert "invalid choice: 'nope'" in capsys.readouterr().err
    assert cli.main(["paper"]) == 0


def test_third_party_deprecations_are_not_reprinted(monkeypatch, capsys):
    """A DeprecationWarning raised in another package (pyzmq's on viz) is not printed as spr3pin's; a warning
    raised in spr3pin, or a RuntimeWarning from anywhere, still is."""
    import warnings

    from spr3pin.cli import paper

    real = paper.run

    def run(args):
        warnings.warn_explicit("zmq.eventloop.ioloop is deprecated", DeprecationWarning, "/site-packages/zmq/x.py", 1)
        warnings.warn_explicit("overflow in matmul", RuntimeWarning, "/site-packages/numpy/x.py", 1)
        warnings.warn_explicit("old key", DeprecationWarning, str(Path(cli.__file__)), 1)
        return real(args)

    monkeypatch.setattr(paper, "run", run)
    assert cli.main(["paper"]) == 0
    err = capsys.readouterr().err
    assert "zmq" not in err
    assert "spr3pin paper: warning: overflow in matmul" in err and "spr3pin paper: warning: old key" in err
