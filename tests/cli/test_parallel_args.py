"""--workers / --scheduler (cli._common.add_parallel_args): a bad value is one line, exit 2, nothing written,
checked before any computing, on every command that has them."""

from __future__ import annotations

from pathlib import Path

import pytest

from spr3pin.cli import main

ROOT = Path(__file__).resolve().parents[2]
ROBOT = str(ROOT / "machines" / "hybrid5")
DATA = str(ROOT / "docs" / "identify_example" / "measurements.csv")


@pytest.mark.parametrize("argv", [
    ["map", "--robot", ROBOT, "--grid", "2", "--order", "1", "--no-figures"],
    ["map", "--grid", "3", "--order", "1", "--orders", "1", "--symmetry-order", "1", "--no-figures"],
    ["map", "--model", "completed", "--grid", "3", "--order", "1", "--orders", "1", "--symmetry-order", "1", "--no-figures"],
    ["modes", "--map", "--grid", "2", "--order", "1", "--no-figures"],
    ["uncertainty"],
    ["identify", "--data", DATA, "--model", "pinocchio"],
    ["identify", "--design", "3", "--model", "pinocchio"],
    ["sweep", "--param", "mass.m_P=100:150:3"],
])
@pytest.mark.parametrize("bad", [["--scheduler", "not an address"], ["--scheduler", "tcp://127.0.0.1:0"], ["--workers", "0"],
                                 ["--scheduler", "tcp://127.0.0.1:1"]])  # the last one well formed, nothing listening
def test_a_bad_executor_is_one_line_and_exit_2(argv, bad, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    out = ["--out", str(tmp_path / "out")] if argv[0] != "uncertainty" else []
    assert main([*argv, *out, *bad]) == 2
    o, e = capsys.readouterr()
    assert o == "" and len(e.splitlines()) == 1 and e.startswith(f"spr3pin {argv[0]}: error: "), e
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("argv", [["modes", "--pose", "0", "-0.2", "1.42", "--workers", "2"],
                                  ["identify", "--robot", ROBOT, "--design", "3", "--out", "plan.csv", "--workers", "2"],
                                  ["identify", "--robot", ROBOT, "--design", "3", "--out", "plan.csv", "--scheduler",
                                   "tcp://127.0.0.1:8786"]])
def test_the_options_are_refused_where_nothing_is_spread(argv, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main([*argv, "--out", str(tmp_path / "out")] if argv[0] == "map" else argv) == 2
    o, e = capsys.readouterr()
    assert o == "" and len(e.splitlines()) == 1 and "--workers and --scheduler spread" in e, e
    assert list(tmp_path.iterdir()) == []
